"""Writes a :class:`~qc_mujoco.pipeline.runner.RunResult` to Rerun: a ``.rrd`` file or a live viewer.

One module per concern (entities: paths and colours; scene: the 3D scene; series: one
Scalars entity per channel; panel: the report; layout: the blueprint; stream: the logging
sequence and the content-hash recording id; writer: files; viewer: the live viewer; arrow:
pandas kept out of the command's process);
:func:`stream.log_run` logs the whole content, so :func:`save` and :func:`spawn` record the
same thing, and two identical runs give recordings that ``rerun rrd compare`` finds equal.

The names below are imported on first use (PEP 562): ``writer``'s checks (check_destination,
DEFAULT_OUT_DIR, ...) import no Rerun, so a run that writes no recording never pays for
Rerun's import (~0.3-0.5 s); the modules that log import it.
"""

from __future__ import annotations

import importlib as _importlib

# Public name -> the submodule it comes from.
_PUBLIC = {
    **dict.fromkeys((
        "AIRBORNE", "AIRBORNE_LABEL", "AIRBORNE_PLOT", "AIRBORNE_SERIES", "APPLICATION_ID", "BODY", "CAR",
        "CHANNEL_SERIES", "CONTACT", "ENGINE", "ERROR", "PLOTS", "REFERENCE", "REFERENCE_AIRBORNE",
        "REFERENCE_AIRBORNE_LABEL", "REPORT", "ROAD", "ROAD_FIELD", "ROAD_INPUT", "ROAD_INPUT_SERIES", "SCALARS",
        "SCENE_RATE_HZ", "SEAT", "SPRINGS", "STEP", "TERRAIN", "TIME", "TREAD_FIELD", "TYRE", "TYRE_LOAD",
        "TYRE_LOAD_SERIES", "WORLD", "plot_path"), "entities"),
    **dict.fromkeys(("DEFAULT_OUT_DIR", "check_destination", "check_path", "default_path", "save"), "writer"),
    **dict.fromkeys(("check_viewer", "no_display_reason", "spawn", "viewer_executable"), "viewer"),
    "blueprint": "layout", "report_markdown": "panel", "scene_rows": "scene", "series_columns": "series",
    "log_run": "stream", "recording_id": "stream", "pandas_hidden": "arrow",
}
_MODULES = ("arrow", "entities", "layout", "panel", "scene", "series", "stream", "viewer", "writer")
__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    if name in _MODULES:  # recording.series, ...: importing it makes it an attribute
        return _importlib.import_module(f"{__name__}.{name}")
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'qc_mujoco.recording' has no attribute {name!r}")
    value = getattr(_importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value  # later uses skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC) | set(_MODULES))
