"""qc-mujoco: how far can a MuJoCo quarter-car simulation be trusted?

The public API (``import qc_mujoco as qc``):
  run(vehicle, scenario, ...) -> RunResult   one scenario in MuJoCo and the reference, graded
  find_settings(vehicle, scenario, ...) -> advice.Ladder   settings graded on it, its front
  make_scenario(name, **options) -> Scenario
  RunResult, Scenario, QcError, QuarterCarParams, ICE, EV

Names are imported on first use (PEP 562): ``import qc_mujoco.cli`` takes milliseconds."""

import importlib as _importlib

# Public name -> its module, imported on first use (the package's own modules import from there).
_PUBLIC = {
    "EV": "linear_ref", "ICE": "linear_ref", "QuarterCarParams": "linear_ref", "RunResult": "qc_mujoco.api",
    "find_settings": "qc_mujoco.api", "make_scenario": "qc_mujoco.api", "run": "qc_mujoco.api",
    "QcError": "qc_mujoco.errors", "Scenario": "qc_mujoco.scenario.base", "__version__": "qc_mujoco.version",
}

__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'qc_mujoco' has no attribute {name!r}")
    value = getattr(_importlib.import_module(module), name)
    globals()[name] = value  # later uses skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_PUBLIC))
