"""The default layout: the 3D scene above the report on the left; on the right tabs of plot grids,
engine vs reference and the errors, each plot one entity and those of its series it needs."""

from __future__ import annotations

import rerun as rr
import rerun.blueprint as rrb

from qc_mujoco.grading.compare import CHANNEL_UNITS
from qc_mujoco.recording.entities import (AIRBORNE_PLOT, AIRBORNE_SERIES, BODY, CAMERA_OFFSET, CAMERA_TARGET_Z,
                                          CHANNEL_SERIES, ENGINE, ERROR, REFERENCE, REPORT, ROAD_FIELD, ROAD_INPUT,
                                          ROAD_INPUT_SERIES, TIME, TREAD_FIELD, TYRE_LOAD, TYRE_LOAD_SERIES, WORLD,
                                          plot_path)
from qc_mujoco.recording.series import channels, reference_flights

__all__ = ["AIRBORNE_TITLE", "blueprint", "series_view"]

AIRBORNE_TITLE = "airborne (1: off the road)"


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
