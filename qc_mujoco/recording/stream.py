"""A recording, logged in one sequence for a file and a viewer, under an id hashed from its
content. Nothing depends on when it was written: ``rerun rrd compare`` finds two runs' equal. Its
default layout (:func:`blueprint`): the 3D scene above the report on the left; on the right tabs of
plot grids, engine vs reference and the errors, each plot one entity and those of its series it needs.
Its report panel (:func:`report_markdown`): ``qc-mujoco run``'s report, then tables from
summary.to_dict, without wall-clock figures (identical runs, identical files)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import uuid

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from linear_ref import FIELD_UNITS
from qc_mujoco.fileio import summary
from qc_mujoco.fileio.formatting import fmt
from qc_mujoco.grading.compare import CHANNEL_UNITS
from qc_mujoco.recording.entities import (AIRBORNE_PLOT, AIRBORNE_SERIES, APPLICATION_ID, BODY, CAMERA_OFFSET,
                                          CAMERA_TARGET_Z, CHANNEL_SERIES, ENGINE, ERROR, REFERENCE, REPORT,
                                          ROAD_FIELD, ROAD_INPUT, ROAD_INPUT_SERIES, SCENE_RATE_HZ, TIME,
                                          TREAD_FIELD, TYRE_LOAD, TYRE_LOAD_SERIES, WORLD, plot_path)
from qc_mujoco.recording.scene import log_scene
from qc_mujoco.recording.series import channels, log_series, reference_flights, series_columns

__all__ = ["AIRBORNE_TITLE", "WALL_CLOCK_KEYS", "blueprint", "log_run", "new_stream", "recording_id",
           "report_markdown", "series_view"]

AIRBORNE_TITLE = "airborne (1: off the road)"
# Keys of summary.to_dict holding wall-clock figures (the settings advice: its rungs' measured costs).
WALL_CLOCK_KEYS = ("timing", "engine_wall_time_s", "settings_advice")


def recording_id(result) -> str:
    """A UUID hashed from the run's configuration, provenance and every recorded series."""
    config = {"vehicle": result.vehicle, "integrator": result.integrator, "timestep": result.timestep,
              "scenario": [result.scenario.name, result.scenario.kind, result.scenario.duration,
                           result.scenario.options, result.scenario.representation],
              "params": result.params.to_dict(), "provenance": result.provenance}
    digest = hashlib.sha256(json.dumps(config, sort_keys=True, default=str).encode())
    for path, fields in series_columns(result).items():
        for field, values in fields.items():
            digest.update(f"{path}:{field}".encode())
            digest.update(np.ascontiguousarray(values).tobytes())
    return str(uuid.UUID(bytes=digest.digest()[:16], version=4))


def new_stream(result) -> rr.RecordingStream:
    """A stream: no default properties (the start time); batcher NEVER: chunks in program order."""
    return rr.RecordingStream(APPLICATION_ID, recording_id=recording_id(result), send_properties=False,
                              batcher_config=rr.ChunkBatcherConfig.NEVER())


def log_run(rec: rr.RecordingStream, result, layout=None) -> None:
    """Log the run; the blueprint last (a view made before the car exists starts its camera wrong).
    ``layout``: the car's parts at rest (scene.layout_of; None: computed here, importing MuJoCo)."""
    rec.send_recording_name(f"{result.vehicle} {result.scenario.name}")
    rec.send_property("run", rr.AnyValues(vehicle=result.vehicle, scenario=result.scenario.name,
                                          integrator=result.integrator, timestep=result.timestep,
                                          verdict=result.comparison.verdict))
    rec.log(REPORT, rr.TextDocument(report_markdown(result), media_type=rr.MediaType.MARKDOWN),
            static=True, strict=True)
    log_scene(rec, result, layout)
    log_series(rec, result)
    rec.send_blueprint(blueprint(result), make_active=True, make_default=True)


def series_view(title: str, entity: str, series, shown: dict[str, str]) -> rrb.TimeSeriesView:
    """A plot of ``entity`` (instances ``series``) showing those in ``shown`` ({series: legend})."""
    lines = rr.SeriesLines(names=[shown.get(n, n) for n in series], visible_series=[n in shown for n in series])
    return rrb.TimeSeriesView(origin=f"/{entity}", contents=[f"/{entity}"], name=title,
                              overrides={entity: lines},
                              plot_legend=rrb.PlotLegend(corner="RightBottom", visible=True))


def blueprint(result) -> rrb.Blueprint:
    names = channels(result)
    plots = [series_view(f"{n} [{CHANNEL_UNITS[n]}]", plot_path(n), CHANNEL_SERIES,
                         {REFERENCE: "reference", ENGINE: "engine"}) for n in names]
    plots.append(series_view("road input, tread [m]", plot_path(ROAD_INPUT), ROAD_INPUT_SERIES,
                             {ROAD_FIELD: "road input (reference)", TREAD_FIELD: "tread (engine)"}))
    if not result.scenario.kinematic:
        plots.append(series_view("tyre load [N]", plot_path(TYRE_LOAD), TYRE_LOAD_SERIES,
                                 {REFERENCE: "static + tyre force (reference)", ENGINE: "contact force (engine)"}))
    if reference_flights(result) is not None:
        plots.append(series_view(AIRBORNE_TITLE, plot_path(AIRBORNE_PLOT), AIRBORNE_SERIES,
                                 {REFERENCE: "reference", ENGINE: "engine"}))
    errors = [series_view(f"error {n} [{CHANNEL_UNITS[n]}]", plot_path(n), CHANNEL_SERIES,
                          {ERROR: "engine - reference"}) for n in names]
    # From the front right, a little above, at the car where it starts; then following the body.
    x0 = float(result.engine.carriage_x[0])
    scene = rrb.Spatial3DView(
        origin=WORLD, name="quarter car", line_grid=rrb.LineGrid3D(visible=False),
        eye_controls=rrb.EyeControls3D(position=(x0 + CAMERA_OFFSET[0], CAMERA_OFFSET[1], CAMERA_OFFSET[2]),
                                       look_target=(x0, 0.0, CAMERA_TARGET_Z), eye_up=(0.0, 0.0, 1.0),
                                       tracking_entity=f"/{BODY}"),
    )
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(scene, rrb.TextDocumentView(origin=REPORT, name="report"), row_shares=[3, 2]),
            rrb.Tabs(rrb.Grid(*plots, grid_columns=3, name="engine vs reference"),
                     rrb.Grid(*errors, grid_columns=3, name="error (engine - reference)"),
                     active_tab=0),
            column_shares=[2, 3],
        ),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIME),
    )


def _fmt(value) -> str:
    """A table cell: yes / no, a number by fmt (MISSING for None and nan), else the text."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if value is None or isinstance(value, (int, float)):
        return fmt(value, "d" if isinstance(value, int) else ".6g")
    return str(value)


def _table(header: list[str], rows) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *["| " + " | ".join(_fmt(v) for v in row) + " |" for row in rows]]


def report_markdown(result) -> str:
    """The panel; the settings advice (measured costs) is left out: it is in --json and the terminal."""
    if getattr(result, "settings_advice", None) is not None:
        result = dataclasses.replace(result, settings_advice=None)
    d = {k: v for k, v in summary.to_dict(result).items() if k not in WALL_CLOCK_KEYS}
    s = result.scenario
    lines = [
        f"# {d['vehicle']} · {d['scenario']} · verdict **{d['verdict']}**",
        "",
        f"{result.t.size} samples over {_fmt(d['duration_s'])} s. Plots: every sample; 3D scene: "
        f"{_fmt(SCENE_RATE_HZ)} Hz and every landing and lift-off.",
        "",
        "```text",
        summary.format_run(result),
        "```",
        "",
        "## Scenario",
        *_table(["option", "value"], [("name", f"{s.name} ({s.kind})"), ("duration", f"{_fmt(d['duration_s'])} s"),
                                      *d["scenario_options"].items()]
                + ([("terrain", f"{s.profile.name} ({s.representation})")] if s.profile is not None else [])),
        "",
        "## Parameters",
        *_table(["parameter", "value", "unit"], [(k, v, FIELD_UNITS.get(k, "")) for k, v in d["params"].items()]),
    ]
    budget = {n: dict(share.__dict__) for n, share in result.comparison.budget.items()}  # {cause: NRMSE}
    if budget:
        causes = list(dict.fromkeys(c for parts in budget.values() for c in parts))
        lines += ["", "## Error budget (NRMSE % by cause)",
                  *_table(["displacement", *causes],
                          [(name, *(100 * parts.get(c, float("nan")) for c in causes)) for name, parts in budget.items()])]
    if d.get("mujoco_warnings"):
        lines += ["", "## MuJoCo warnings", *[f"- {k}: {v}" for k, v in sorted(d["mujoco_warnings"].items())]]
    lines += ["", "## Provenance", "| | |", "|---|---|", *[f"| {k} | `{_fmt(v)}` |" for k, v in d["provenance"].items()]]
    return "\n".join(lines) + "\n"
