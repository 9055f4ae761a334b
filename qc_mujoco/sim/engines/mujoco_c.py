"""MuJoCo C (``mujoco.rollout``), the engine the testbed has always run: today's
:func:`qc_mujoco.sim.engine.run_batch` behind the engine interface. float64 only."""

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
        """:func:`qc_mujoco.sim.engine.run_batch` (``nthread`` threads, default one per CPU)."""
        arguments.name("precision for engine 'mujoco'", precision, self.precisions)
        return engine.run_batch(runs, nthread=nthread)


ENGINE = MujocoC()
