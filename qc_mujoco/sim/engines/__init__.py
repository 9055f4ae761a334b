"""Engines under test (issue 18): implementations of MuJoCo's physics that run the same compiled
quarter car and return sim.engine's EngineResult on the same grid, graded by the same code
against the same exact reference. An :class:`Engine` runs ``run_batch(runs, *, precision)``:
one EngineResult per EngineRun in order, divergence raised as sim.engine does. What each
changes in the model (on a copy of the compiled MjModel) is listed in models/ENGINES.md.
"""

from __future__ import annotations

from typing import Protocol, Sequence

from qc_mujoco import arguments
from qc_mujoco.errors import QcError
from qc_mujoco.sim.engine import EngineResult, EngineRun
from qc_mujoco.sim.engines import mjx, mujoco_c, warp

__all__ = ["DEFAULT", "ENGINES", "PRECISIONS", "Engine", "get", "provenance", "resolve"]

PRECISIONS = ("float64", "float32")
DEFAULT = "mujoco"


class Engine(Protocol):
    """``precisions``: the first is the default; ``requires``: what to install; ``version()``
    and ``device()``: what a run's provenance names."""

    name: str
    precisions: tuple
    requires: str

    def version(self) -> str: ...

    def device(self) -> str: ...

    def available(self) -> bool: ...

    def run_batch(self, runs: Sequence[EngineRun], *, precision: str,
                  nthread: int | None = None) -> list[EngineResult]: ...


ENGINES: dict = {"mujoco": mujoco_c.ENGINE, "mjx": mjx.ENGINE, "warp": warp.ENGINE}


def get(name: str, precision: str | None = None) -> Engine:
    """The engine ``name``; one-line QcErrors: an unknown name (listing the engines), a missing
    optional dependency (what to install), a ``precision`` it does not run (listing those it does)."""
    engine = ENGINES[arguments.name("engine", name, ENGINES)]
    if precision is not None:
        arguments.name("precision", precision, PRECISIONS)
        arguments.name(f"precision for engine {name!r}", precision, engine.precisions)
    if not engine.available():
        raise QcError(f"engine {name!r} needs {engine.requires}: install with pip install -e '.[{name}]'")
    return engine


def resolve(name: str, precision: str | None = None) -> tuple[Engine, str]:
    """:func:`get`, and the precision: ``precision``, or None for the engine's default."""
    engine = get(name, precision)
    return engine, engine.precisions[0] if precision is None else precision


def provenance(name: str, precision: str | None = None) -> dict:
    """What a result's provenance says of its engine: name, version, device, precision."""
    engine, precision = resolve(name, precision)
    return {"engine": name, "engine_version": engine.version(), "device": engine.device(),
            "precision": precision}
