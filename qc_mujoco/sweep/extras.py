"""Extra metric sets a spec can ask for (``extras = ["ride"]``), computed on the worker from
the graded RunResult, for the engine and for the reference alike.

``ride``: ride comfort, road holding and working space, over the measured window (on an
iso_road, from where its roughness has faded in; else the whole run):
  ride_a_w: ISO 2631-1 Wk-weighted RMS seat acceleration [m/s^2];
  ride_dlc: dynamic tyre load coefficient, RMS dynamic tyre force / static load [-];
  ride_sws_rms, ride_sws_peak: RMS and peak |suspension deflection| (working space) [m];
  each also as ref_<name> from the linear reference on the same road.
"""

from __future__ import annotations

import numpy as np

from qc_mujoco import scenarios
from qc_mujoco.standards import iso2631

__all__ = ["EXTRAS", "ride", "ride_window_start", "RIDE_METRICS"]

RIDE_METRICS = ("ride_a_w", "ride_dlc", "ride_sws_rms", "ride_sws_peak")


def ride_window_start(scenario, radius: float) -> float:
    """Time [s] from which ride metrics are measured: an iso_road's rough part, after the
    fade-in (its roughness starts at x = 0 and reaches full over ISO_ROAD_TAPER_M); 0 else."""
    if scenario.name != "iso_road":
        return 0.0
    return (scenarios.ISO_ROAD_TAPER_M - scenario.start_x(radius)) / scenario.speed


def _ride_of(t, seat_acc, tyre_force, susp_defl, static_load, window) -> dict:
    fs = 1.0 / float(t[1] - t[0])
    comfort = iso2631.comfort_metrics(np.asarray(seat_acc, dtype=float), fs, window=window)
    tyre = np.asarray(tyre_force, dtype=float)[window]
    susp = np.abs(np.asarray(susp_defl, dtype=float)[window])
    return {"ride_a_w": float(comfort.a_w), "ride_dlc": float(np.sqrt(np.mean(tyre**2)) / static_load),
            "ride_sws_rms": float(np.sqrt(np.mean(susp**2))), "ride_sws_peak": float(susp.max())}


def ride(result) -> dict:
    """The ``ride`` columns of a runner.RunResult (engine, then ref_ for the reference)."""
    t = result.t
    window = t >= ride_window_start(result.scenario, result.params.wheel_radius)
    load = result.params.static_tyre_load
    ch, ref = result.engine.channels, result.reference
    out = _ride_of(t, ch["seat_acc"], ch["tyre_force"], ch["susp_defl"], load, window)
    out.update({f"ref_{k}": v for k, v in
                _ride_of(t, ref["seat_acc"], ref["tyre_force"], ref["susp_defl"], load, window).items()})
    return out


EXTRAS = {"ride": ride}
