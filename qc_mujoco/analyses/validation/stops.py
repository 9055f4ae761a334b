"""Bump and rebound stops in the agreement map: the deep pothole on the presets with stops
switched on (config.map_stops), for every car, through the runner at the scenario's
default settings and graded like every cell against the exact contact reference, which
switches on the stops too. Beside the grade: the stops each side engaged, and how far past
its clearance the suspension travelled in the reference and in the engine.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses.validation.cell import CellRun, cell_work, measure
from qc_mujoco.analyses.validation.config import Config, StopCase
from qc_mujoco.analyses.validation.runs import GradedJob, RunLog, run_graded

STOPS = ("bump", "rebound")


@dataclass(frozen=True)
class StopCell:
    """One car on one StopCase.

    Attributes:
      vehicle: the car; case: the StopCase (pothole, clearances [m], stop rate [N/m]).
      run: the graded run's numbers (CellRun; None if it diverged).
      reference_engagements: ((stop, count), ...) for 'bump' and 'rebound': how often the
        exact reference's suspension passed that clearance.
      reference_max_travel_m, engine_max_travel_m: ((stop, travel [m]), ...): the largest
        travel past each clearance (negative: the clearance was never reached), from the
        reference's stop contacts and from the engine's suspension deflection.
    """

    vehicle: str
    case: StopCase
    run: CellRun | None
    reference_engagements: tuple
    reference_max_travel_m: tuple
    engine_max_travel_m: tuple

    @property
    def engaged(self) -> bool:
        """The exact reference engaged a stop."""
        return any(n > 0 for _, n in self.reference_engagements)

    @property
    def label(self) -> str:
        """The cell in words, with units."""
        c = self.case
        return (f"{self.vehicle.upper()} pothole {100 * c.depth_m:g} cm x {100 * c.length_m:g} cm at "
                f"{c.speed_m_s:g} m/s, stops at -{1e3 * c.bump_clearance_m:g}/+{1e3 * c.rebound_clearance_m:g} mm, "
                f"{c.k_stop_n_m:g} N/m")


def _travel(susp_defl: np.ndarray, params) -> tuple:
    """Largest travel past each clearance of params (QuarterCarParams) of a suspension
    deflection (N,) [m] (body - wheel from static: extension positive)."""
    return (("bump", float(np.max(-susp_defl)) - params.bump_clearance),
            ("rebound", float(np.max(susp_defl)) - params.rebound_clearance))


def _reduce(res: runner.RunResult) -> tuple:
    contacts = res.reference.stop_contacts
    counts = tuple((s, sum(1 for c in contacts if c.stop == s)) for s in STOPS)
    ref_travel = _travel(np.asarray(res.reference["susp_defl"]), res.params)
    return measure(res), counts, ref_travel, _travel(np.asarray(res.engine.channels["susp_defl"]), res.params)


def _scenario(case: StopCase) -> scenarios.Scenario:
    return scenarios.make("pothole", speed=case.speed_m_s, depth=case.depth_m, length=case.length_m)


def stop_cells(config: Config, *, log: RunLog | None = None) -> tuple:
    """A StopCell per car of config.vehicles and case of config.map_stops (cases first)."""
    log = RunLog() if log is None else log
    cases = [(case, v) for case in config.map_stops for v in config.vehicles]
    jobs = [GradedJob(v, _scenario(case), f"stops {v} v={case.speed_m_s:g} m/s depth={case.depth_m:g} m "
                      f"length={case.length_m:g} m", runner.resolve_params(v, case.overrides)) for case, v in cases]
    rows = run_graded(jobs, _reduce, log)
    return tuple(StopCell(v, case, None, (), (), ()) if row is None else StopCell(v, case, *row)
                 for (case, v), row in zip(cases, rows))


def stops_work(config: Config) -> int:
    """Progress units of :func:`stop_cells`."""
    return len(config.vehicles) * sum(cell_work(_scenario(case)) for case in config.map_stops)
