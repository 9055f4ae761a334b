"""qc-mujoco: how far can a MuJoCo quarter-car simulation be trusted?

The public API (``import qc_mujoco as qc``):
  run(vehicle, scenario, ...) -> RunResult   one scenario in MuJoCo and the reference, graded
  find_settings(vehicle, scenario, ...) -> advice.Ladder   settings graded on it, its front
  make_scenario(name, **options) -> Scenario
  RunResult, Scenario, QcError, QuarterCarParams, ICE, EV

The layers, and which may import which, are in the README's Layout section (checked by
tests/test_import_cycles.py).

The public names are imported on first use (PEP 562), so that ``import qc_mujoco.cli`` (the
``qc-mujoco`` command) costs milliseconds: the command line imports MuJoCo, NumPy and SciPy
inside its main function, where Ctrl-C during those imports ends in one line, not a
traceback.

Importing the package changes nothing in the process environment. The reference works on
tiny matrices (6x6 to 18x18), which OpenBLAS's worker threads slow down; its calls limit BLAS
to one thread while they run (linear_ref.blas, through threadpoolctl), whatever was imported
first, and restore the caller's setting afterwards.
"""

import importlib as _importlib

# Public name -> the module it comes from, imported when the name is first used. No module
# of the package needs this one's names: each imports from where they are defined
# (``__version__``: qc_mujoco.version).
_PUBLIC = {
    "EV": "linear_ref", "ICE": "linear_ref", "QuarterCarParams": "linear_ref",
    "find_settings": "qc_mujoco.api", "make_scenario": "qc_mujoco.api", "run": "qc_mujoco.api",
    "RunResult": "qc_mujoco.api",
    "QcError": "qc_mujoco.errors",
    "Scenario": "qc_mujoco.scenario.base",
    "__version__": "qc_mujoco.version",
}

__all__ = ["EV", "ICE", "QcError", "QuarterCarParams", "RunResult", "Scenario", "find_settings", "make_scenario",
           "run", "__version__"]


def __getattr__(name: str):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'qc_mujoco' has no attribute {name!r}")
    value = getattr(_importlib.import_module(module), name)
    globals()[name] = value  # later uses skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))
