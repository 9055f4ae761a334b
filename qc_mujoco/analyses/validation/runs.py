"""What the parts share: the log of engine runs (for the no-warnings check; :class:`Logged`
carries a task's share back from a worker), runs that survive a diverging one, and cost
units (one ~ a cheap integrator's step on the kinematic road, ~1 us of a core)."""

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
    return int(round(duration / timestep))


@dataclass
class RunLog:
    """Runs made, and label -> {MuJoCo warning (or 'diverged'): count} of those that warned."""

    count: int = 0
    warned: dict = field(default_factory=dict)

    def add(self, label: str, result: engine.EngineResult | None, error: str | None = None) -> None:
        self.add_warnings(label, dict(result.warnings) if result is not None else {}, error)

    def add_warnings(self, label: str, warnings: dict, error: str | None = None) -> None:
        self.count += 1
        found = dict(warnings)
        if error:
            found["diverged"] = 1
        if found:
            self.warned[label] = found


@dataclass(frozen=True)
class Logged:
    """What one task returns: its ``value`` and its share of the RunLog, merged in task order."""

    value: object
    runs: int = 0
    warned: dict = field(default_factory=dict)

    @classmethod
    def of(cls, value, log: RunLog) -> "Logged":
        return cls(value, log.count, dict(log.warned))

    def into(self, log: RunLog):
        """Add this task's runs and warnings to ``log``; return the value."""
        log.count += self.runs
        log.warned.update(self.warned)
        return self.value


def run_batch(runs: list, labels: list, log: RunLog) -> list:
    """engine.run_isolated, each run logged under its label: None where one diverged; any
    other error is raised (a bug)."""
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
    """One runner.run at the scenario's defaults (params None: the preset), logged under ``label``."""

    vehicle: str
    scenario: scenarios.Scenario
    label: str
    params: object = None


def run_graded(jobs: list, reduce: Callable, log: RunLog) -> list:
    """``reduce(runner.run(job))`` for every GradedJob, one after another (None: diverged),
    each logged; ``reduce`` keeps only numbers, so one whole run is held at a time."""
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
