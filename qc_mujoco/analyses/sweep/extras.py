"""Extra metric sets a spec can ask for (``extras = ["ride"]``), computed on the worker from
the graded RunResult, for the engine and for the reference alike.

``ride``: qc_mujoco.grading.ride.columns, over that module's window (on an iso_road from where the
wheel is past the roughness' fade-in; else the whole run):
  ride_a_w: ISO 2631-1 Wk-weighted RMS seat acceleration [m/s^2];
  ride_dlc: dynamic tyre load coefficient, RMS dynamic tyre force / static load [-];
  ride_sws_rms, ride_sws_peak: RMS and peak |suspension deflection| (working space) [m];
  each also as ref_<name> from the reference the run is graded against, on the same road.
"""

from __future__ import annotations

from qc_mujoco.grading import ride

__all__ = ["EXTRAS"]

EXTRAS = {"ride": ride.columns}
