"""One graded terrain run of the agreement map reduced to its numbers (:class:`CellRun`),
shared by the pothole grid (:mod:`.agreement`) and the stops cells (:mod:`.stops`)."""

from __future__ import annotations

from dataclasses import dataclass

from qc_mujoco.grading import compare
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses.validation.runs import COST_TERRAIN_STEP, steps


@dataclass(frozen=True)
class CellRun:
    """One terrain run against the exact contact reference (from RunResult.comparison).

    nrmse, integration_nrmse, linear_model_nrmse: the largest displacement NRMSE of the
    engine, of its integration share, of the linear model [-]; lift_off, reference_lift_off:
    a tyre rose above compare.LIFT_OFF_GAP_M; linear_min_tyre_force_n [N] (negative: it
    pulls on the road); reference_flights (any length), missed_flights and spurious_flights
    (of flights.MIN_FLIGHT_S or more); lift-off/landing time errors: the largest over matched
    flights [s] (nan if none), flight_time_tolerance_s their bound [s].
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
    f, lin, names = c.flights, c.linear_model, compare.DISPLACEMENTS
    return CellRun(
        nrmse=max(c.channels[n].nrmse for n in names),
        integration_nrmse=max(c.budget[n].integration for n in names) if c.budget else float("nan"),
        worst_channel=c.worst_displacement, verdict=c.verdict, verdict_reason=c.verdict_reason,
        lift_off=c.contact.lift_off,
        reference_lift_off=any(r.max_gap_m > compare.LIFT_OFF_GAP_M for r in f.reference_flights),
        min_tyre_force_n=c.contact.min_tyre_force_n, linear_min_tyre_force_n=lin.min_tyre_force_n,
        linear_model_nrmse=max(lin.channels[n] for n in names), linear_model_valid=lin.valid,
        reference_flights=len(f.reference_flights), missed_flights=len(f.missed_flights),
        spurious_flights=len(f.spurious_flights), lift_off_time_error_s=float(f.lift_off_time_error_s),
        landing_time_error_s=float(f.landing_time_error_s), flight_time_tolerance_s=f.time_tolerance_s,
        timestep_s=float(res.timestep))


def cell_work(sc: scenarios.Scenario) -> int:
    """Progress units of one cell run of ``sc`` (runs.py)."""
    return COST_TERRAIN_STEP * steps(sc.duration, sc.timestep)
