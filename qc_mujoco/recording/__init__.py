"""Writes a :class:`~qc_mujoco.runner.RunResult` to Rerun: a ``.rrd`` file or a live viewer.

One module per concern; :func:`stream.log_run` logs the whole content, so :func:`save`
and :func:`spawn` record the same thing:

- ``entities``: application id, timelines, entity paths, colours and drawing sizes;
- ``scene``: the 3D scene (terrain or road plate, carriage, seat, body, hub, tyre,
  springs, contact force, airborne labels);
- ``series``: the time series, one entity per channel (``plots/<channel>``: Rerun's
  ``Scalars`` in float64, the named series reference, engine and their difference), on
  the ``sim_time`` (duration) timeline;
- ``panel``: the report panel, the run's report as the command line prints it;
- ``layout``: the default blueprint (the layout of the viewer);
- ``stream``: the logging sequence and the content-hash recording id;
- ``writer``: recording files (default names, checks before any work, atomic writes);
- ``viewer``: the live viewer (display check, the wheel's binary, spawn).

Trajectories go in as columns (``send_columns``), never one ``log`` call per step.
Nothing in the file depends on when or where it was written (see ``stream``), so two
identical runs give recordings that ``rerun rrd compare`` finds equal.
"""

from __future__ import annotations

from qc_mujoco.recording.layout import blueprint
from qc_mujoco.recording.entities import (
    AIRBORNE, AIRBORNE_LABEL, AIRBORNE_PLOT, AIRBORNE_SERIES, APPLICATION_ID, BODY, CAR, CHANNEL_SERIES, CONTACT,
    ENGINE, ERROR, PLOTS, REFERENCE, REFERENCE_AIRBORNE, REFERENCE_AIRBORNE_LABEL, REPORT, ROAD, ROAD_FIELD,
    ROAD_INPUT, ROAD_INPUT_SERIES, SCALARS, SCENE_RATE_HZ, SEAT, SPRINGS, STEP, TERRAIN, TIME,
    TREAD_FIELD, TYRE, TYRE_LOAD, TYRE_LOAD_SERIES, WORLD, plot_path)
from qc_mujoco.recording.panel import report_markdown
from qc_mujoco.recording.scene import scene_rows
from qc_mujoco.recording.series import series_columns
from qc_mujoco.recording.stream import log_run, recording_id
from qc_mujoco.recording.viewer import check_viewer, no_display_reason, spawn, viewer_executable
from qc_mujoco.recording.writer import DEFAULT_OUT_DIR, check_destination, check_path, default_path, save

__all__ = [
    "AIRBORNE", "AIRBORNE_LABEL", "AIRBORNE_PLOT", "AIRBORNE_SERIES", "APPLICATION_ID", "BODY", "CAR",
    "CHANNEL_SERIES", "CONTACT", "DEFAULT_OUT_DIR", "ENGINE", "ERROR", "PLOTS", "REFERENCE", "REFERENCE_AIRBORNE",
    "REFERENCE_AIRBORNE_LABEL", "REPORT", "ROAD", "ROAD_FIELD", "ROAD_INPUT", "ROAD_INPUT_SERIES", "SCALARS",
    "SCENE_RATE_HZ", "SEAT", "SPRINGS", "STEP", "TERRAIN", "TIME", "TREAD_FIELD", "TYRE", "TYRE_LOAD",
    "TYRE_LOAD_SERIES", "WORLD",
    "blueprint", "check_destination", "check_path", "check_viewer", "default_path", "log_run", "no_display_reason",
    "plot_path", "recording_id", "report_markdown", "save", "scene_rows", "series_columns", "spawn",
    "viewer_executable",
]
