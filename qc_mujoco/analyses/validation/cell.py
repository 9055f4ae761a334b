"""One graded terrain run of the agreement map reduced to its numbers (:class:`CellRun`),
and what a cell costs in progress units: shared by the pothole grid (:mod:`.agreement`)
and the cells with bump and rebound stops (:mod:`.stops`), which both build on it.
"""

from __future__ import annotations

from dataclasses import dataclass

from qc_mujoco.grading import compare
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses.validation.runs import COST_TERRAIN_STEP, steps

DISPLACEMENTS = compare.DISPLACEMENTS


@dataclass(frozen=True)
class CellRun:
    """One graded terrain run reduced to its numbers (from runner.RunResult.comparison).

    Attributes:
      nrmse: the engine's largest displacement NRMSE against the exact reference [-].
      integration_nrmse: the largest integration share of the error budget [-].
      worst_channel: the displacement of nrmse.
      verdict: 'pass' or 'fail' (compare.VERDICTS); verdict_reason: why, in words.
      lift_off: the engine's tyre rose more than compare.LIFT_OFF_GAP_M above the road.
      reference_lift_off: so did the exact reference's (a flight above the same gap).
      min_tyre_force_n: the engine's smallest contact force [N].
      linear_min_tyre_force_n: the linear model's smallest total tyre force [N] (negative:
        it pulls on the road).
      linear_model_nrmse: the linear model's largest displacement NRMSE against the exact
        reference [-]; linear_model_valid: it is within the tolerance.
      reference_flights: the exact reference's flights (any length); missed_flights:
        those of flights.MIN_FLIGHT_S or more the engine never left the road in;
        spurious_flights: engine flights of that length the reference does not have.
      lift_off_time_error_s, landing_time_error_s: largest |engine - reference| over
        matched flights [s] (nan if none); flight_time_tolerance_s: their bound [s].
    """

    nrmse: float
    integration_nrmse: float
    worst_channel: str
    verdict: str
    verdict_reason: str
    lift_off: bool
    reference_lift_off: bool
    min_tyre_force_n: float
    linear_min_tyre_force_n: float
    linear_model_nrmse: float
    linear_model_valid: bool
    reference_flights: int
    missed_flights: int
    spurious_flights: int
    lift_off_time_error_s: float
    landing_time_error_s: float
    flight_time_tolerance_s: float
    timestep_s: float = float("nan")  # the run's MuJoCo step [s] (the scenario's default on the map)


def measure(res: runner.RunResult) -> CellRun:
    """The CellRun of a terrain run (its reference the exact contact one)."""
    c = res.comparison
    if c.reference_model != "contact" or c.flights is None:
        raise ValueError(f"measure: a terrain run graded against the contact reference, got {c.reference_model!r}")
    f, lin = c.flights, c.linear_model
    return CellRun(
        nrmse=max(c.channels[n].nrmse for n in DISPLACEMENTS),
        integration_nrmse=max(c.budget[n].integration for n in DISPLACEMENTS) if c.budget else float("nan"),
        worst_channel=c.worst_displacement, verdict=c.verdict, verdict_reason=c.verdict_reason,
        lift_off=c.contact.lift_off,
        reference_lift_off=any(r.max_gap_m > compare.LIFT_OFF_GAP_M for r in f.reference_flights),
        min_tyre_force_n=c.contact.min_tyre_force_n, linear_min_tyre_force_n=lin.min_tyre_force_n,
        linear_model_nrmse=max(lin.channels[n] for n in DISPLACEMENTS), linear_model_valid=lin.valid,
        reference_flights=len(f.reference_flights), missed_flights=len(f.missed_flights),
        spurious_flights=len(f.spurious_flights), lift_off_time_error_s=float(f.lift_off_time_error_s),
        landing_time_error_s=float(f.landing_time_error_s), flight_time_tolerance_s=f.time_tolerance_s,
        timestep_s=float(res.timestep))


def cell_work(sc: scenarios.Scenario) -> int:
    """Progress units of one cell run of ``sc`` (qc_mujoco.analyses.validation.runs)."""
    return COST_TERRAIN_STEP * steps(sc.duration, sc.timestep)
