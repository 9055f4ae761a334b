"""The public Python API: one scenario, end to end, in a single call.

    >>> import qc_mujoco as qc
    >>> result = qc.run("ev", "pothole", speed=2.0)
    >>> result.verdict, result.comparison.channels["body_disp"].nrmse

Names match the command line's (``qc-mujoco run --vehicle ev --scenario pothole --speed 2``):
``run`` builds the scenario with :func:`make_scenario`, resolves the parameters, runs MuJoCo
and the reference on the same input and time grid, and grades one against the other.
"""

from __future__ import annotations

from collections.abc import Mapping

from linear_ref import QuarterCarParams
from qc_mujoco import model, runner, scenarios
from qc_mujoco.errors import QcError, UnknownNameError

__all__ = ["make_scenario", "run"]


def make_scenario(name: str, **options) -> scenarios.Scenario:
    """The scenario ``name`` (see ``qc_mujoco.scenarios.SCENARIOS``) with its options, in
    SI units as the command line's (``speed`` [m/s], ``depth`` [m], ``duration`` [s],
    ``tolerance`` [NRMSE fraction], ...). Unknown names and options that do not apply
    raise :class:`qc_mujoco.QcError` naming what is allowed."""
    return scenarios.make(name, **options)


def run(vehicle: str = "ev", scenario: str | scenarios.Scenario = "pothole", *,
        params: QuarterCarParams | Mapping[str, float] | None = None, integrator: str | None = None,
        timestep: float | None = None, duration: float | None = None, tolerance: float | None = None,
        threads: int = 1, **scenario_options) -> runner.RunResult:
    """Run one scenario in MuJoCo and in the reference, and compare them.

    Args:
      vehicle: 'ice' or 'ev' (the paper's Table 2 parameter sets).
      scenario: a scenario name, or a :class:`Scenario` from :func:`make_scenario` (then
        ``duration``, ``tolerance`` and ``scenario_options`` must not be given).
      params: a QuarterCarParams to simulate instead of the vehicle's preset, or a mapping of
        field -> value overriding some of the preset's fields (what ``--set`` does).
      integrator: MuJoCo integrator name (default RK4, see ``qc_mujoco.model.INTEGRATORS``).
      timestep: MuJoCo timestep [s] (default: the scenario's).
      duration: simulated time [s] (default: the scenario's).
      tolerance: displacement NRMSE bound for a pass (default: the scenario's).
      threads: CPU threads for MuJoCo (default 1, at most 2 used). With 2, a terrain run's
        kinematic twin (the error budget's integration share) rolls out beside it; the
        results are the same. Keep 1 when running many at once (a process pool).
      **scenario_options: the scenario's own options (speed, depth, length, height, ...).

    Returns:
      RunResult: ``.verdict``, ``.comparison``, ``.to_dict()`` (what ``--json`` prints),
      ``.summary()`` (the table) and ``.save_recording(path)`` (a Rerun file).
    """
    if vehicle not in model.VEHICLES:
        raise UnknownNameError("vehicle", vehicle, model.VEHICLES)
    if isinstance(scenario, scenarios.Scenario):
        given = dict(scenario_options, duration=duration, tolerance=tolerance)
        extra = sorted(k for k, v in given.items() if v is not None)
        if extra:
            raise QcError(f"options {', '.join(extra)} apply to a scenario name, not to a built Scenario "
                          f"(pass them to make_scenario instead)")
        sc = scenario
    else:
        sc = make_scenario(scenario, duration=duration, tolerance=tolerance, **scenario_options)
    return runner.run(vehicle, sc, params=_params(vehicle, params),
                      integrator=runner.DEFAULT_INTEGRATOR if integrator is None else integrator,
                      timestep=timestep, threads=threads)


def _params(vehicle: str, params) -> QuarterCarParams:
    if params is None or isinstance(params, QuarterCarParams):
        return runner.resolve_params(vehicle) if params is None else params
    if isinstance(params, Mapping):
        return runner.resolve_params(vehicle, dict(params))
    raise QcError(f"params must be a QuarterCarParams or a mapping of field -> value, got {type(params).__name__}")
