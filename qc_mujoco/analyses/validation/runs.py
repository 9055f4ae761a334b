"""What every part of the matrix shares: the log of engine runs (for the no-warnings
check), a batch that survives a diverging run, and cost units (the executor's estimates).

:class:`Logged` carries a task's value and its runs' warnings back from a worker.
One cost unit ~ one step of a cheap integrator on the kinematic road (~1 us of a core).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

from qc_mujoco.sim import engine
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.errors import DivergenceError

# Measured costs relative to one unit: a terrain step through the runner (RK4, contact,
# reference, kinematic twin) ~5 units; a linearisation (build + differences) ~3000.
COST_TERRAIN_STEP = 5
COST_LINEARISATION = 3000


def steps(duration: float, timestep: float) -> int:
    """Number of steps of ``timestep`` [s] in ``duration`` [s]."""
    return int(round(duration / timestep))


@dataclass
class RunLog:
    """Every engine run of the matrix, for the no-warnings check.

    Attributes:
      count: runs made.
      warned: run label -> {MuJoCo warning name (or 'diverged'): count}, for runs that warned.
    """

    count: int = 0
    warned: dict = field(default_factory=dict)

    def add(self, label: str, result: engine.EngineResult | None, error: str | None = None) -> None:
        """Log one run: its result (None if it failed) and, if it failed, why."""
        self.add_warnings(label, dict(result.warnings) if result is not None else {}, error)

    def add_warnings(self, label: str, warnings: dict, error: str | None = None) -> None:
        """Log one run by its warnings (name -> count) and, if it failed, why."""
        self.count += 1
        found = dict(warnings)
        if error:
            found["diverged"] = 1
        if found:
            self.warned[label] = found


@dataclass(frozen=True)
class Logged:
    """What one task of the matrix returns: its ``value`` and its part of the RunLog
    (``runs`` made, ``warned``: label -> {warning: count}), merged in task order."""

    value: object
    runs: int = 0
    warned: dict = field(default_factory=dict)

    @classmethod
    def of(cls, value, log: RunLog) -> "Logged":
        """``value`` with ``log``'s runs and warnings."""
        return cls(value, log.count, dict(log.warned))

    def into(self, log: RunLog):
        """Add this task's runs and warnings to ``log``; returns the value."""
        log.count += self.runs
        log.warned.update(self.warned)
        return self.value


def run_batch(runs: list, labels: list, log: RunLog) -> list:
    """:func:`qc_mujoco.sim.engine.run_isolated`: a run that diverges gives None and the others
    their results; any other error is raised (a bug). Every run is logged under its label."""
    results = engine.run_isolated(runs)
    for res in results:
        if isinstance(res, Exception) and not isinstance(res, DivergenceError):
            raise res
    results = [None if isinstance(res, DivergenceError) else res for res in results]
    for label, res in zip(labels, results):
        log.add(label, res, None if res is not None else "diverged")
    return results


@dataclass(frozen=True)
class GradedJob:
    """One run through :func:`qc_mujoco.pipeline.runner.run` at the scenario's default settings:
    the car, the scenario, parameters (None: the preset) and the run's label in the log."""

    vehicle: str
    scenario: scenarios.Scenario
    label: str
    params: object = None


def run_graded(jobs: list, reduce: Callable, log: RunLog) -> list:
    """``reduce(runner.run(job...))`` for every GradedJob, in order, one after another (None
    where the run diverged; the executor, qc_mujoco.pipeline.executor, runs tasks side by
    side). Each run is logged under its label. ``reduce`` keeps only numbers, so that one
    whole run is held at a time."""
    out = []
    for job in jobs:
        try:
            res = runner.run(job.vehicle, job.scenario, params=job.params)
        except DivergenceError:
            res = None
        value, warnings = (None, {}) if res is None else (reduce(res), dict(res.engine.warnings))
        log.add_warnings(job.label, warnings, None if value is not None else "diverged")
        out.append(value)
    return out
