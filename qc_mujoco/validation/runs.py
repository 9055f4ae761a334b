"""What every part of the matrix shares: the log of engine runs (for the no-warnings
check), a batch that survives a diverging run, progress units and the no-op progress.

Progress is a callback ``progress(what: str, n: int)`` told of n more units done; the
command line passes a progress bar's ``step``, the numerics default to :func:`no_progress`.
One unit ~ one step of a cheap integrator on the kinematic road (~1 us of a core).
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Callable

from qc_mujoco import engine, runner, scenarios
from qc_mujoco.errors import DivergenceError

# Measured costs relative to one unit: a terrain step through the runner (RK4, contact,
# reference, kinematic twin) ~5 units; a linearisation (build + differences) ~3000.
COST_TERRAIN_STEP = 5
COST_LINEARISATION = 3000


def no_progress(what: str, n: int = 1) -> None:
    """The default progress callback: does nothing."""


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


def run_batch(runs: list, labels: list, log: RunLog) -> list:
    """:func:`qc_mujoco.engine.run_isolated`: a run that diverges gives None and the others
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
    """One run through :func:`qc_mujoco.runner.run` at the scenario's default settings:
    the car, the scenario, parameters (None: the preset) and the run's label in the log."""

    vehicle: str
    scenario: scenarios.Scenario
    label: str
    params: object = None


def run_graded(jobs: list, reduce: Callable, log: RunLog, *, progress=no_progress, work: Callable | None = None,
               nthread: int | None = None) -> list:
    """``reduce(runner.run(job...))`` for every GradedJob, in order (None where the run
    diverged), ``nthread`` at a time (default: one per CPU). Each run is logged; progress is
    told ``work(job)`` units after each, by the job's label. ``reduce`` keeps only numbers,
    so that no more than ``nthread`` whole runs are held at once. MuJoCo's rollout and
    numpy's kernels release the GIL, so threads share the cores."""

    def one(job: GradedJob):
        try:
            res = runner.run(job.vehicle, job.scenario, params=job.params)
        except DivergenceError:
            return None, {}
        return reduce(res), dict(res.engine.warnings)

    threads = max(1, min(nthread or os.cpu_count() or 1, len(jobs)))
    out = []
    with ThreadPoolExecutor(max_workers=threads) as pool:
        for job, (value, warnings) in zip(jobs, pool.map(one, jobs)):
            log.add_warnings(job.label, warnings, None if value is not None else "diverged")
            out.append(value)
            progress(job.label, work(job) if work else 1)
    return out
