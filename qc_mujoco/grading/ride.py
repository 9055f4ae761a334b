"""Ride metrics of one record, defined once for the paper, the sweep rows and the studies:
ISO 2631-1 comfort at the seat, road holding and suspension working space over one window.
An iso_road fades in over ISO_ROAD_TAPER_M after x = 0 and the road input at tread centre x
depends on [x - r, x + r], so its window starts at x >= taper + r; other scenarios are measured
whole (their features are the point). Wk runs over the whole record from rest."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from qc_mujoco.errors import QcError
from qc_mujoco.scenario.scenarios import ISO_ROAD_TAPER_M
from qc_mujoco.standards import iso2631

__all__ = ["CHANNELS", "COLUMNS", "RideMetrics", "window_start", "ride_metrics", "columns"]

CHANNELS = ("seat_acc", "tyre_force", "susp_defl")  # what a record must hold [m/s^2], [N], [m]
# The sweep rows' ride columns -> RideMetrics' fields; each also as ref_<column> for the reference.
COLUMNS = {"ride_a_w": "a_w", "ride_dlc": "dtl_ratio", "ride_sws_rms": "susp_rms_m",
           "ride_sws_peak": "susp_peak_m"}


@dataclass(frozen=True)
class RideMetrics:
    """Ride metrics of one record over its window."""

    a_w: float  # [m/s^2] Wk-weighted RMS seat acceleration (ISO 2631-1)
    crest_factor: float
    vdv: float  # [m/s^1.75], meaningful where vdv_needed
    vdv_needed: bool
    reaction: tuple  # Annex C's phrases
    dtl_ratio: float  # dynamic load coefficient: RMS dynamic tyre load / static load
    lift_off_s: float  # time off the road in the window, as the caller measures it
    susp_peak_m: float  # peak |suspension deflection| (the working space)
    susp_rms_m: float


def window_start(t, x, radius: float, *, scenario: str = "iso_road") -> float:
    """The window's first t [s] for tread centre x (N,) [m], radius [m]; QcError if it is never reached."""
    if scenario != "iso_road":
        return float(t[0])
    past = np.flatnonzero(np.asarray(x) >= ISO_ROAD_TAPER_M + radius)
    if not past.size:
        raise QcError(f"the iso_road run ends at x = {float(np.nanmax(x)):.3g} m, before the wheel is past "
                      f"the roughness' fade-in (x >= {ISO_ROAD_TAPER_M:g} m + the {radius:g} m radius): ride "
                      f"metrics need a longer duration")
    return float(t[past[0]])


def ride_metrics(t, record: Mapping, *, static_load: float, start: float = 0.0,
                 lift_off_s: float | None = None) -> RideMetrics:
    """RideMetrics over t >= start [s] of a mapping of (N,) CHANNELS on a uniform t (N,) [s]
    (tyre_force dynamic, about static_load [N]); lift_off_s: measured by the caller, or None
    for the linear model's rule: the time where static_load + tyre_force < 0 (its tyre pulls)."""
    t = np.asarray(t, dtype=float)
    window = t >= start
    seat, tyre, susp = (np.asarray(record[name], dtype=float) for name in CHANNELS)
    comfort = iso2631.comfort_metrics(seat, 1.0 / float(t[1] - t[0]), window=window)
    tyre, susp, tw = tyre[window], susp[window], t[window]
    if lift_off_s is None:
        lift_off_s = np.count_nonzero(static_load + tyre < 0.0) * float(tw[1] - tw[0])
    return RideMetrics(
        a_w=comfort.a_w, crest_factor=comfort.crest_factor, vdv=comfort.vdv, vdv_needed=comfort.vdv_needed,
        reaction=comfort.reaction, dtl_ratio=float(np.sqrt(np.mean(tyre**2)) / static_load),
        lift_off_s=float(lift_off_s), susp_peak_m=float(np.abs(susp).max()),
        susp_rms_m=float(np.sqrt(np.mean(susp**2))))


def columns(result) -> dict:
    """A RunResult's COLUMNS over its window: the engine's, then ref_<column> of its reference."""
    start = window_start(result.t, result.x, result.params.wheel_radius, scenario=result.scenario.name)
    out = {}
    for prefix, record in (("", result.engine.channels), ("ref_", result.reference)):
        m = ride_metrics(result.t, record, static_load=result.params.static_tyre_load, start=start)
        out.update({prefix + col: float(getattr(m, field)) for col, field in COLUMNS.items()})
    return out
