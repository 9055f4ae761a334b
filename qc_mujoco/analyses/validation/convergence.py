"""Integrator convergence: kinematic scenarios with every integrator at a ladder of
timesteps against the exact reference, and the fitted orders. Both sides hold the road
over each step (zero-order hold), so the difference is integration error alone."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import linear_ref
from linear_ref import PRESETS
from qc_mujoco.grading import compare
from qc_mujoco.sim import engine, model
from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses.validation.config import INTEGRATORS, Config
from qc_mujoco.analyses.validation.runs import RunLog, run_batch, steps

# Round-off threshold of the order fit: relative errors at or below this are left out.
# Measured: RK4's error falls as dt^4 down to 7e-13 (road step, 62.5 us) and flattens at
# 2.5e-13 below 31 us, where the engine's and the reference's rounding meet; 1e-11 stays
# 40x above that floor.
ROUNDOFF_FLOOR = 1e-11
MIN_FIT_POINTS = 3  # fewer points above the floor than this: no order is fitted (nan)


@dataclass(frozen=True)
class OrderFit:
    """Least-squares line log10(error) = order log10(dt [s]) + log10_constant over the
    points with error > floor (``used``, (K,) bool); order nan below MIN_FIT_POINTS."""

    order: float
    log10_constant: float
    used: np.ndarray
    floor: float


def fit_order(timesteps, errors, *, floor: float = ROUNDOFF_FLOOR) -> OrderFit:
    """Order of convergence from errors (K,) at timesteps (K,) [s] (see OrderFit)."""
    dt, err = np.asarray(timesteps, dtype=float), np.asarray(errors, dtype=float)
    if dt.shape != err.shape or dt.ndim != 1:
        raise ValueError(f"timesteps and errors must be 1-D of one length, got {dt.shape} and {err.shape}")
    used = np.isfinite(err) & (err > floor) & (dt > 0)
    if used.sum() < MIN_FIT_POINTS:
        return OrderFit(float("nan"), float("nan"), used, floor)
    order, constant = np.polyfit(np.log10(dt[used]), np.log10(err[used]), 1)
    return OrderFit(float(order), float(constant), used, floor)


def relative_error(channels: dict, reference) -> float:
    """Largest |engine - reference| over the displacements, each over its reference peak [-]."""
    refs = {n: np.asarray(reference[n]) for n in compare.DISPLACEMENTS}
    return max(0.0, *(float(np.max(np.abs(channels[n] - r)) / np.max(np.abs(r))) for n, r in refs.items()))


@dataclass(frozen=True)
class ConvergenceCase:
    """One integrator on one car and scenario: relative errors (K,) [-] (nan: diverged)."""

    integrator: str
    vehicle: str
    scenario: str
    errors: np.ndarray
    fit: OrderFit


@dataclass(frozen=True)
class IntegratorOrders:
    """One integrator's lowest and highest fitted order [-] (nan if any case has none) and
    worst error per timestep (K,) [-]."""

    integrator: str
    lowest: float
    highest: float
    worst_error: np.ndarray


@dataclass(frozen=True)
class Convergence:
    """timesteps (K,) [s], every case, and the orders per integrator (INTEGRATORS' order)."""

    timesteps: np.ndarray
    cases: tuple
    orders: tuple

    def case(self, integrator: str, vehicle: str, scenario: str) -> ConvergenceCase:
        key = (integrator, vehicle, scenario)
        return next(c for c in self.cases if (c.integrator, c.vehicle, c.scenario) == key)

    def order(self, integrator: str) -> IntegratorOrders:
        return next(o for o in self.orders if o.integrator == integrator)

    @property
    def smallest_error(self) -> float:
        """The smallest finite error of any case [-] (nan if none)."""
        found = np.concatenate([c.errors[np.isfinite(c.errors)] for c in self.cases])
        return float(found.min()) if found.size else float("nan")


def convergence_points(config: Config) -> list[tuple[str, str, float]]:
    """The (vehicle, scenario name, timestep [s]) of every convergence batch, in order."""
    return [(v, s, float(dt)) for v in config.vehicles for s in config.convergence_scenarios
            for dt in config.convergence_timesteps]


def convergence_errors(vehicle: str, name: str, dt: float, *, log: RunLog) -> tuple:
    """Every integrator on ``vehicle`` and kinematic scenario ``name`` at ``dt`` [s], in one
    batch: the relative error of each [-] (nan: diverged)."""
    params = PRESETS[vehicle]
    sc = scenarios.make(name)
    t = sc.time_grid(dt)
    inputs = sc.inputs(t, params.wheel_radius)
    runs = [engine.EngineRun(model.build(vehicle, params, kinematic=True, integrator=i, timestep=dt), inputs)
            for i in INTEGRATORS]
    results = run_batch(runs, [f"convergence {vehicle} {name} {i} {dt:g} s" for i in INTEGRATORS], log)
    ref = linear_ref.simulate(params, t, road=inputs.road, hold=sc.hold)
    return tuple(float("nan") if res is None else relative_error(res.channels, ref) for res in results)


def point_work(name: str, dt: float) -> int:
    """Progress units of one :func:`convergence_errors` batch."""
    return len(INTEGRATORS) * steps(scenarios.make(name).duration, dt)


def fit_convergence(config: Config, errors: list) -> Convergence:
    """The Convergence of the :func:`convergence_errors` of :func:`convergence_points`, in order."""
    dts = np.asarray(config.convergence_timesteps, dtype=float)
    found = {(i, v, s): np.full(dts.size, np.nan)
             for i in INTEGRATORS for v in config.vehicles for s in config.convergence_scenarios}
    for (vehicle, name, dt), errs in zip(convergence_points(config), errors):
        k = list(config.convergence_timesteps).index(dt)
        for i, e in zip(INTEGRATORS, errs):
            found[(i, vehicle, name)][k] = e
    cases = tuple(ConvergenceCase(i, v, s, err, fit_order(dts, err)) for (i, v, s), err in found.items())
    orders = []
    for i in INTEGRATORS:
        mine = [c for c in cases if c.integrator == i]
        fits = [c.fit.order for c in mine]
        lo, hi = ((float(np.min(fits)), float(np.max(fits))) if np.all(np.isfinite(fits))
                  else (float("nan"), float("nan")))
        orders.append(IntegratorOrders(i, lo, hi, np.nanmax(np.array([c.errors for c in mine]), axis=0)))
    return Convergence(dts, cases, tuple(orders))
