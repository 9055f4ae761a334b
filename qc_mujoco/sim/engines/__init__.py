"""Engines under test: implementations of MuJoCo's physics that run the same compiled
quarter car and return :class:`qc_mujoco.sim.engine.EngineResult` on the same grid, so that
every engine is graded by the same code against the same exact reference (issue 18).

An engine is a frozen dataclass with:
  name: its registry key ('mujoco', 'mjx').
  precisions: the floating-point precisions it runs ('float64', 'float32').
  version(): the version of the library that implements it (a run's provenance).
  device(): where it runs, e.g. 'cpu' or 'gpu (NVIDIA H100)' (a run's provenance).
  available(): whether its optional dependency is installed.
  run_batch(runs, *, precision): one EngineResult per EngineRun, in the order given, with
    divergence raised as sim.engine does (DivergenceError) and warnings by MuJoCo's names.

What each engine changes in the model to run it (always on the compiled MjModel the runner
built, never a second copy of the MJCF) is listed in models/ENGINES.md.
"""

from __future__ import annotations

from typing import Protocol, Sequence

from qc_mujoco import arguments
from qc_mujoco.errors import QcError
from qc_mujoco.sim.engine import EngineResult, EngineRun
from qc_mujoco.sim.engines import mjx, mujoco_c

__all__ = ["ENGINES", "PRECISIONS", "Engine", "get"]

PRECISIONS = ("float64", "float32")


class Engine(Protocol):
    """What the runner needs of an engine (see the module docstring)."""

    name: str
    precisions: tuple

    def version(self) -> str: ...

    def device(self) -> str: ...

    def available(self) -> bool: ...

    def run_batch(self, runs: Sequence[EngineRun], *, precision: str = "float64") -> list[EngineResult]: ...


ENGINES: dict = {"mujoco": mujoco_c.ENGINE, "mjx": mjx.ENGINE}


def get(name: str, precision: str | None = None) -> Engine:
    """The engine called ``name``: an UnknownNameError (a one-line QcError) listing the
    engines if there is none, a QcError saying what to install if its optional dependency
    is missing, and, when ``precision`` is given, one listing the precisions it runs."""
    engine = ENGINES[arguments.name("engine", name, ENGINES)]
    if not engine.available():
        raise QcError(f"engine {name!r} needs {engine.requires}: install with pip install -e '.[{name}]'")
    if precision is not None:
        arguments.name(f"precision for engine {name!r}", precision, engine.precisions)
    return engine
