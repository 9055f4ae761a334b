"""Extra metric sets a spec can ask for (``extras = ["ride"]``), computed on the worker from
the graded RunResult. ``ride``: qc_mujoco.grading.ride.columns (ride_a_w [m/s^2], ride_dlc [-],
ride_sws_rms and ride_sws_peak [m], each also as ref_<name> from the reference), over that
module's window."""

from __future__ import annotations

from qc_mujoco.grading import ride

__all__ = ["EXTRAS"]

EXTRAS = {"ride": ride.columns}
