"""MuJoCo C (``mujoco.rollout``), the testbed's reference engine: sim.engine.run_batch. float64."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from qc_mujoco import arguments
from qc_mujoco.sim import engine, library


@dataclass(frozen=True)
class MujocoC:
    name: str = "mujoco"
    precisions: tuple = ("float64",)
    requires: str = "mujoco"

    def version(self) -> str:
        return library.version()

    def device(self) -> str:
        return "cpu"

    def available(self) -> bool:
        return True

    def run_batch(self, runs: Sequence[engine.EngineRun], *, precision: str = "float64",
                  nthread: int | None = None) -> list[engine.EngineResult]:
        """sim.engine.run_batch on ``nthread`` threads (default one per CPU)."""
        arguments.name("precision for engine 'mujoco'", precision, self.precisions)
        return engine.run_batch(runs, nthread=nthread)


ENGINE = MujocoC()
