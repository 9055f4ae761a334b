"""Engines under test (issue 18): MuJoCo's physics run on the same compiled quarter car, returning
sim.engine's EngineResult on the same grid, graded alike. What each changes in (a copy of) the
model: models/ENGINES.md."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, Sequence

from qc_mujoco import arguments
from qc_mujoco.errors import QcError
from qc_mujoco.sim import engine, library
from qc_mujoco.sim.engine import EngineResult, EngineRun
from qc_mujoco.sim.engines import mjx, warp

__all__ = ["DEFAULT", "ENGINES", "PRECISIONS", "Engine", "MujocoC", "get", "provenance", "resolve"]

PRECISIONS = ("float64", "float32")
DEFAULT = "mujoco"


class Engine(Protocol):
    """``run_batch``: an EngineResult per EngineRun in order; ``precisions``: the first the default."""

    name: str
    precisions: tuple
    requires: str

    def version(self) -> str: ...
    def device(self) -> str: ...
    def available(self) -> bool: ...
    def run_batch(self, runs: Sequence[EngineRun], *, precision: str,
                  nthread: int | None = None) -> list[EngineResult]: ...


@dataclass(frozen=True)
class MujocoC:
    """MuJoCo C (``mujoco.rollout``), the testbed's reference engine."""

    name: str = "mujoco"
    precisions: tuple = ("float64",)
    requires: str = "mujoco"

    def version(self) -> str:
        return library.version()

    def device(self) -> str:
        return "cpu"

    def available(self) -> bool:
        return True

    def run_batch(self, runs: Sequence[EngineRun], *, precision: str = "float64",
                  nthread: int | None = None) -> list[EngineResult]:
        arguments.name("precision for engine 'mujoco'", precision, self.precisions)
        return engine.run_batch(runs, nthread=nthread)


ENGINES: dict = {"mujoco": MujocoC(), "mjx": mjx.ENGINE, "warp": warp.ENGINE}


def get(name: str, precision: str | None = None) -> Engine:
    """The engine ``name``; QcError if unknown, not installed or not at ``precision``."""
    impl = ENGINES[arguments.name("engine", name, ENGINES)]
    if precision is not None:
        arguments.name("precision", precision, PRECISIONS)
        arguments.name(f"precision for engine {name!r}", precision, impl.precisions)
    if not impl.available():
        raise QcError(f"engine {name!r} needs {impl.requires}: install with pip install -e '.[{name}]'")
    return impl


def resolve(name: str, precision: str | None = None) -> tuple[Engine, str]:
    """:func:`get`, and ``precision`` or the engine's default."""
    impl = get(name, precision)
    return impl, impl.precisions[0] if precision is None else precision


def provenance(name: str, precision: str | None = None) -> dict:
    """What a result's provenance says of its engine: name, version, device, precision."""
    impl, precision = resolve(name, precision)
    return {"engine": name, "engine_version": impl.version(), "device": impl.device(),
            "precision": precision}
