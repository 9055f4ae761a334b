"""Bump and rebound stops in the agreement map: config.map_stops on every car, graded like
every cell (the exact contact reference has the stops too), with the stops engaged and the
travel past each clearance in the reference and the engine."""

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
    """One car on one StopCase: run (None: diverged); reference_engagements: ((stop, count),
    ...), how often the reference passed each clearance; *_max_travel_m: ((stop, m), ...),
    the largest travel past each clearance (negative: never reached)."""

    vehicle: str
    case: StopCase
    run: CellRun | None
    reference_engagements: tuple
    reference_max_travel_m: tuple
    engine_max_travel_m: tuple

    @property
    def engaged(self) -> bool:
        return any(n > 0 for _, n in self.reference_engagements)

    @property
    def label(self) -> str:
        c = self.case
        return (f"{self.vehicle.upper()} pothole {100 * c.depth_m:g} cm x {100 * c.length_m:g} cm at "
                f"{c.speed_m_s:g} m/s, stops at -{1e3 * c.bump_clearance_m:g}/+{1e3 * c.rebound_clearance_m:g} mm, "
                f"{c.k_stop_n_m:g} N/m")


def _travel(susp_defl: np.ndarray, params) -> tuple:
    """Largest travel past each clearance of a suspension deflection (N,) [m] (extension positive)."""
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
    """A StopCell per case of config.map_stops and car (cases first)."""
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
