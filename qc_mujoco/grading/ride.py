"""Ride metrics of one record, defined once for the paper's ISO roads, the sweep rows'
``ride`` columns (and so the studies that read them): ISO 2631-1 comfort at the seat, road
holding and suspension working space, all over one window of the record.

The window. An iso_road is flat up to x = 0 and its roughness fades in over
scenarios.ISO_ROAD_TAPER_M (taper) after that. The road input at tread centre x is the path
of the lowest point of a wheel of radius r rolling over the terrain, so it depends on the
profile anywhere in [x - r, x + r]: the wheel meets only the full roughness once
x - r >= taper, that is from the first sample with x >= taper + r. (From x >= taper its rear
half would still rest on the fade-in for r / speed.) Every other scenario is measured over
its whole record: a pothole's, a bump's or a road file's features are the point of the run.
The ISO 2631-1 Wk filter runs over the whole record from rest (the car starts in equilibrium
on a flat lead-in), and the window selects its output.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from qc_mujoco.errors import QcError
from qc_mujoco.scenario.scenarios import ISO_ROAD_TAPER_M
from qc_mujoco.standards import iso2631

__all__ = ["CHANNELS", "COLUMNS", "RideMetrics", "window_start", "linear_pull_time", "ride_metrics", "columns"]

CHANNELS = ("seat_acc", "tyre_force", "susp_defl")  # what a record must hold [m/s^2], [N], [m]
# The sweep rows' ride columns -> RideMetrics' fields; each also as ref_<column> for the reference.
COLUMNS = {"ride_a_w": "a_w", "ride_dlc": "dtl_ratio", "ride_sws_rms": "susp_rms_m", "ride_sws_peak": "susp_peak_m"}


@dataclass(frozen=True)
class RideMetrics:
    """Ride metrics of one record over its window.

    a_w [m/s^2]: Wk-weighted RMS seat acceleration (ISO 2631-1); crest_factor [-];
    vdv [m/s^1.75] (meaningful where vdv_needed: crest factor above
    iso2631.CREST_FACTOR_LIMIT); reaction: Annex C's phrases; dtl_ratio [-]: the dynamic
    load coefficient, RMS dynamic tyre load / static load; lift_off_s [s]: time in the window
    the tyre is off the road, as its caller measures it (ride_metrics); susp_peak_m,
    susp_rms_m [m]: peak |suspension deflection| and its RMS (the working space).
    """

    a_w: float
    crest_factor: float
    vdv: float
    vdv_needed: bool
    reaction: tuple
    dtl_ratio: float
    lift_off_s: float
    susp_peak_m: float
    susp_rms_m: float


def window_start(t, x, radius: float, *, scenario: str = "iso_road") -> float:
    """The window's first time [s] on t (N,) [s] for tread centre x (N,) [m] and wheel
    radius [m] (the module docstring's rule): on an iso_road the first t with
    x >= ISO_ROAD_TAPER_M + radius; on any other ``scenario`` t[0]. QcError if an iso_road
    record ends before that point."""
    if scenario != "iso_road":
        return float(t[0])
    past = np.flatnonzero(np.asarray(x) >= ISO_ROAD_TAPER_M + radius)
    if not past.size:
        raise QcError(f"the iso_road run ends at x = {float(np.nanmax(x)):.3g} m, before the wheel is past the "
                      f"roughness' fade-in (x >= {ISO_ROAD_TAPER_M:g} m + the {radius:g} m radius): ride metrics "
                      f"need a longer duration")
    return float(t[past[0]])


def linear_pull_time(t, tyre_force, static_load: float) -> float:
    """Time [s] during which static_load + tyre_force (N,) < 0 on a uniform t (N,) [s]: where
    the linear model's tyre would have to pull on the road (static_load [N])."""
    dt = float(t[1] - t[0])
    return float(np.count_nonzero(static_load + np.asarray(tyre_force) < 0.0) * dt)


def ride_metrics(t, record: Mapping, *, static_load: float, start: float = 0.0,
                 lift_off_s: float | None = None) -> RideMetrics:
    """RideMetrics of a record on a uniform t (N,) [s] over the window t >= start [s].

    record: any mapping holding CHANNELS, each (N,): seat_acc [m/s^2], tyre_force [N]
    (dynamic, about the static load), susp_defl [m] (a RunResult's engine.channels, its
    reference or linear record, a dict). static_load [N]. lift_off_s: the time off the road
    in the window, measured by the caller (for the engine its flights, for the exact
    reference its own), or None for the linear model's rule, the time its tyre would pull
    (linear_pull_time).
    """
    t = np.asarray(t, dtype=float)
    window = t >= start
    seat, tyre, susp = (np.asarray(record[name], dtype=float) for name in CHANNELS)
    comfort = iso2631.comfort_metrics(seat, 1.0 / float(t[1] - t[0]), window=window)
    tyre, susp = tyre[window], susp[window]
    return RideMetrics(
        a_w=comfort.a_w, crest_factor=comfort.crest_factor, vdv=comfort.vdv, vdv_needed=comfort.vdv_needed,
        reaction=comfort.reaction, dtl_ratio=float(np.sqrt(np.mean(tyre**2)) / static_load),
        lift_off_s=linear_pull_time(t[window], tyre, static_load) if lift_off_s is None else float(lift_off_s),
        susp_peak_m=float(np.abs(susp).max()), susp_rms_m=float(np.sqrt(np.mean(susp**2))))


def columns(result) -> dict:
    """The sweep rows' ride columns (COLUMNS) of a runner.RunResult over its window: the
    engine's, then ref_<column> of the reference it is graded against, on the same road."""
    start = window_start(result.t, result.x, result.params.wheel_radius, scenario=result.scenario.name)
    out = {}
    for prefix, record in (("", result.engine.channels), ("ref_", result.reference)):
        m = ride_metrics(result.t, record, static_load=result.params.static_tyre_load, start=start)
        out.update({prefix + col: float(getattr(m, field)) for col, field in COLUMNS.items()})
    return out
