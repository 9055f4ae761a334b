"""The default layout of a recording: the 3D scene above the report on the left; on the
right two tabs, the engine-vs-reference plots (one per channel, the road input and the
tyre load) and the error plots (one per channel), each a grid.

Each plot shows one entity, ``plots/<channel>`` (see series.py), and draws the fields it
needs from that entity's struct with component mappings ("plot any scalar").
"""

from __future__ import annotations

import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.encodings import ComponentSourceKind, VisualizerComponentMapping

from qc_mujoco.compare import CHANNEL_UNITS
from qc_mujoco.recording.entities import (AIRBORNE_PLOT, BODY, CAMERA_OFFSET, CAMERA_TARGET_Z, ENGINE, ENGINE_COLOR,
                                          ENGINE_WIDTH, ERROR, ERROR_COLOR, REFERENCE, REFERENCE_COLOR,
                                          REFERENCE_WIDTH, REPORT, ROAD_FIELD, ROAD_INPUT, SERIES_ARCHETYPE,
                                          SERIES_COMPONENT, TIME, TREAD_FIELD, TYRE_LOAD, WORLD, plot_path)
from qc_mujoco.recording.series import channels, reference_flights

__all__ = ["AIRBORNE_TITLE", "blueprint", "series_view"]

AIRBORNE_TITLE = "airborne (1: off the road)"


def series_view(title: str, entity: str, lines, *, steps: bool = False) -> rrb.TimeSeriesView:
    """A plot of fields of ``entity``'s series struct; ``lines``: (field, legend name,
    colour, width) each, drawn in that order; ``steps``: each value holds until the next
    (rows only where a value changes), and no two rows are averaged into one point."""
    style = dict(interpolation_mode="StepAfter", aggregation_policy="Off") if steps else {}
    visualizers = [
        rr.SeriesLines(names=label, colors=color, widths=width, **style).visualizer(mappings=[VisualizerComponentMapping(
            target="Scalars:scalars", source_kind=ComponentSourceKind.SourceComponent,
            source_component=f"{SERIES_ARCHETYPE}:{SERIES_COMPONENT}", selector=f".{field}")])
        for field, label, color, width in lines
    ]
    return rrb.TimeSeriesView(origin=f"/{entity}", contents=[f"/{entity}"], name=title,
                              overrides={entity: visualizers},
                              plot_legend=rrb.PlotLegend(corner="RightBottom", visible=True))


def _pair(title, entity, ref_field, ref_label, eng_field, eng_label, *, steps=False) -> rrb.TimeSeriesView:
    return series_view(title, entity, [(ref_field, ref_label, REFERENCE_COLOR, REFERENCE_WIDTH),
                                       (eng_field, eng_label, ENGINE_COLOR, ENGINE_WIDTH)], steps=steps)


def blueprint(result) -> rrb.Blueprint:
    """The layout of ``result``'s recording (see the module docstring)."""
    names = channels(result)
    plots = [_pair(f"{n} [{CHANNEL_UNITS[n]}]", plot_path(n), REFERENCE, "reference", ENGINE, "engine") for n in names]
    plots.append(_pair("road input, tread [m]", plot_path(ROAD_INPUT), ROAD_FIELD, "road input (reference)",
                       TREAD_FIELD, "tread (engine)"))
    if not result.scenario.kinematic:
        plots.append(_pair("tyre load [N]", plot_path(TYRE_LOAD), REFERENCE, "static + tyre force (reference)",
                           ENGINE, "contact force (engine)"))
    if reference_flights(result) is not None:
        plots.append(_pair(AIRBORNE_TITLE, plot_path(AIRBORNE_PLOT), REFERENCE, "reference", ENGINE, "engine",
                           steps=True))
    errors = [series_view(f"error {n} [{CHANNEL_UNITS[n]}]", plot_path(n),
                          [(ERROR, "engine - reference", ERROR_COLOR, ENGINE_WIDTH)]) for n in names]
    # From the front right, a little above the body, looking at the car where it starts;
    # the camera then follows the body (the carriage frame has no extent to follow).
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
