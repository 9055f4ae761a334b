"""What the parts share: the log of engine runs (for the no-warnings check; :class:`Logged`
carries a task's share back from a worker), batches that survive a diverging run, and cost
units (one ~ a cheap integrator's step on the kinematic road, ~1 us of a core), in which each
part's ``*_work`` gives its progress."""

from __future__ import annotations

from dataclasses import dataclass, field

from qc_mujoco.sim import engine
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

    def add(self, label: str, warnings, diverged: bool = False) -> None:
        """Count one run with its ``warnings`` ({name: count} or its items)."""
        self.count += 1
        found = {**dict(warnings), **({"diverged": 1} if diverged else {})}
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
    results = [None if isinstance(res, DivergenceError) else res for res in engine.run_isolated(runs)]
    for label, res in zip(labels, results):
        if isinstance(res, Exception):
            raise res
        log.add(label, {} if res is None else res.warnings, diverged=res is None)
    return results
