"""Convergence in the timestep against the exact references, and the fitted orders. Integrator
convergence: kinematic scenarios, every integrator, both sides holding the road over each step,
so the difference is integration error alone. Contact convergence: MuJoCo over terrain against
``linear_ref.simulate_contact`` on the same enveloped road samples: the displacement NRMSE, the
largest timestep meeting each level, the flights by the runner's rule, a batch per timestep."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

import linear_ref
from linear_ref import PRESETS
from qc_mujoco.grading import compare, flights
from qc_mujoco.pipeline import runner
from qc_mujoco.sim import engine, model
from qc_mujoco.scenario import scenarios, terrain
from qc_mujoco.analyses.validation.config import (COST_TERRAIN_STEP, INTEGRATORS, Config, ContactCase, RunLog,
                                                   run_batch, steps)

# Round-off threshold of the order fit: relative errors at or below this are left out.
# Measured (3 s road step): RK4's error falls as dt^4 down to 7e-13 at 62.5 us and flattens
# at 2.5e-13 below 31 us, where the engine's and the reference's rounding meet; 1e-11 stays
# 40x above that floor. On the 1 s road step RK4 is under it at 62.5 us (ICE), 125 us (EV).
ROUNDOFF_FLOOR = 1e-11
MIN_FIT_POINTS = 3  # fewer points above the floor than this: no order is fitted (nan)
# A step over a heightfield costs about 3x a step over boxes (measured on the ISO road
# against the potholes, both at 0.1 ms).
HEIGHTFIELD_COST = 3


@dataclass(frozen=True)
class OrderFit:
    """The least-squares slope of log10(error) on log10(dt [s]) over the points with error above
    the floor (``used``, (K,) bool); nan below MIN_FIT_POINTS."""

    order: float
    used: np.ndarray


def fit_order(timesteps, errors, *, floor: float = ROUNDOFF_FLOOR) -> OrderFit:
    """Order of convergence from errors (K,) at timesteps (K,) [s] (see OrderFit)."""
    dt, err = np.asarray(timesteps, dtype=float), np.asarray(errors, dtype=float)
    if dt.shape != err.shape or dt.ndim != 1:
        raise ValueError(f"timesteps and errors must be 1-D of one length, got {dt.shape} and {err.shape}")
    used = np.isfinite(err) & (err > floor) & (dt > 0)
    if used.sum() < MIN_FIT_POINTS:
        return OrderFit(float("nan"), used)
    return OrderFit(float(np.polyfit(np.log10(dt[used]), np.log10(err[used]), 1)[0]), used)


@dataclass(frozen=True)
class ConvergenceCase:
    """One integrator on one car and scenario: relative errors (K,) [-] (nan: diverged or not run)."""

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


def convergence_points(config: Config) -> list[tuple[str, str, tuple, float | None]]:
    """The (vehicle, scenario name, timesteps [s], its duration [s] or None) of every convergence task, in order."""
    return [(v, s, tuple(map(float, config.convergence_timesteps)), dict(config.convergence_durations).get(s))
            for v in config.vehicles for s in config.convergence_scenarios]


def convergence_errors(vehicle: str, name: str, timesteps, duration: float | None = None, *, log: RunLog) -> tuple:
    """Every integrator on ``vehicle`` and kinematic scenario ``name`` (over ``duration`` [s], None: its own), a batch
    per timestep [s] (one, or largest first): each one's largest |engine - reference| of a displacement over its
    reference peak [-]; nan: diverged, or not run after an error at or below ROUNDOFF_FLOOR (round-off: unfitted)."""
    params = PRESETS[vehicle]
    sc = scenarios.make(name, duration=duration)
    out = np.full((np.size(timesteps), len(INTEGRATORS)), np.nan)
    for k, dt in enumerate(np.atleast_1d(timesteps).tolist()):
        if not (going := [j for j in range(len(INTEGRATORS)) if not np.any(out[:k, j] <= ROUNDOFF_FLOOR)]):
            break
        inputs = sc.inputs(sc.time_grid(dt), params.wheel_radius)
        # Displacements alone are graded: no sensors (the same states, the rollout 0.6-0.9x as long).
        runs = [engine.EngineRun(model.build(vehicle, params, kinematic=True, integrator=INTEGRATORS[j],
                                             timestep=dt), inputs, sensors=False) for j in going]
        results = run_batch(runs, [f"convergence {vehicle} {name} {INTEGRATORS[j]} {dt:g} s" for j in going], log)
        ref = linear_ref.simulate(params, inputs.t, road=inputs.road, hold=sc.hold)
        for j, res in zip(going, results):
            out[k, j] = np.nan if res is None else max(0.0, *(float(
                np.max(np.abs(res.channels[n] - ref[n])) / np.max(np.abs(ref[n]))) for n in compare.DISPLACEMENTS))
    return tuple(map(tuple, out.tolist()))


def point_work(name: str, timesteps: tuple, duration: float | None) -> int:
    return len(INTEGRATORS) * sum(steps(scenarios.make(name, duration=duration).duration, dt) for dt in timesteps)


def fit_convergence(config: Config, errors: list) -> Convergence:
    """The Convergence of the :func:`convergence_errors` of :func:`convergence_points`, in order."""
    dts = np.asarray(config.convergence_timesteps, dtype=float)
    shape = (len(config.vehicles), len(config.convergence_scenarios), dts.size, len(INTEGRATORS))
    found = np.ascontiguousarray(np.asarray(errors, dtype=float).reshape(shape).transpose(3, 0, 1, 2))
    cases = tuple(ConvergenceCase(i, v, s, found[k, a, b], fit_order(dts, found[k, a, b]))
                  for k, i in enumerate(INTEGRATORS) for a, v in enumerate(config.vehicles)
                  for b, s in enumerate(config.convergence_scenarios))
    orders = []
    for k, i in enumerate(INTEGRATORS):
        fits = [c.fit.order for c in cases if c.integrator == i]
        lo, hi = (min(fits), max(fits)) if np.all(np.isfinite(fits)) else (float("nan"), float("nan"))
        worst = np.fmax.reduce(found[k].reshape(-1, dts.size), axis=0)  # nan where no case ran
        orders.append(IntegratorOrders(i, float(lo), float(hi), worst))
    return Convergence(dts, cases, tuple(orders))


@dataclass(frozen=True)
class ContactSeries:
    """One car on one case: timesteps (K,) [s] largest first; nrmse (K,) the largest displacement
    NRMSE [-] and worst_channel (K,) its displacement; largest_timestep_for ((level, timestep [s] or
    None), ...); flights (K,) flights.FlightAgreement (nan / None: diverged)."""

    case: ContactCase
    vehicle: str
    integrator: str
    timesteps: np.ndarray
    nrmse: np.ndarray
    worst_channel: tuple
    fit: OrderFit
    largest_timestep_for: tuple
    flights: tuple

    def _count(self, what: str) -> np.ndarray:
        return np.array([len(getattr(f, what)) if f is not None else 0 for f in self.flights])

    reference_flights = property(lambda self: self._count("reference_flights"))
    missed_flights = property(lambda self: self._count("missed_flights"))


@dataclass(frozen=True)
class ContactConvergence:
    """Every ContactSeries (cases in the config's order, cars within) and the NRMSE levels [-]."""

    series: tuple
    levels: tuple

    def get(self, vehicle: str, case: str) -> ContactSeries:
        return next(s for s in self.series if (s.vehicle, s.case.name) == (vehicle, case))


def largest_timestep_meeting(timesteps, errors, level: float) -> float | None:
    """The largest timestep [s] at which ``errors`` and the errors at every smaller timestep are
    at most ``level``; None if the smallest timestep misses it."""
    dts, errs = np.asarray(timesteps, dtype=float), np.asarray(errors, dtype=float)
    order = np.argsort(dts)  # smallest first: count the steps meeting the level up to the first miss
    met = int(np.cumprod(errs[order] <= level).sum())  # nan misses
    return float(dts[order][met - 1]) if met else None


def _flights(sc: scenarios.Scenario, params, eng, exact) -> flights.FlightAgreement:
    gap = runner.massless_gap(params, eng, terrain.road_input(sc.profile, eng.carriage_x, params.wheel_radius))
    return flights.run_agreement(exact.t, gap, exact)


def _scenario(case: ContactCase) -> scenarios.Scenario:
    return scenarios.make(case.scenario, **dict(case.options))


def contact_convergence(config: Config, *, log: RunLog | None = None) -> ContactConvergence:
    """Every case of config.contact_cases for config.contact_cars at its timesteps."""
    log = RunLog() if log is None else log
    cases = [(case, _scenario(case)) for case in config.contact_cases]
    found: dict = {}  # (case name, vehicle, dt) -> (nrmse, worst channel, FlightAgreement)
    for dt in sorted({dt for case in config.contact_cases for dt in case.timesteps}, reverse=True):
        todo = [(case, sc, v) for case, sc in cases if dt in case.timesteps for v in config.contact_cars]
        # The displacements and the gap (from the states) alone are graded: no sensors, as above.
        prepared = [replace(runner.prepare(v, sc, timestep=dt), sensors=False) for _, sc, v in todo]
        results = run_batch(prepared, [f"contact {v} {case.name} {dt:g} s" for case, _, v in todo], log)
        for (case, sc, vehicle), run, eng in zip(todo, prepared, results):
            if eng is None:
                found[(case.name, vehicle, dt)] = (float("nan"), "", None)
                continue
            params, t = run.built.params, run.inputs.t
            exact = linear_ref.simulate_contact(params, t, road=run.inputs.road)
            errs = {n: compare.channel_metrics(t, eng.channels[n], np.asarray(exact[n])).nrmse
                    for n in compare.DISPLACEMENTS}
            worst = max(errs, key=lambda n: np.nan_to_num(errs[n], nan=np.inf))
            found[(case.name, vehicle, dt)] = (errs[worst], worst, _flights(sc, params, eng, exact))
    series = []
    for case, sc in cases:
        dts = np.asarray(case.timesteps, dtype=float)
        for vehicle in config.contact_cars:
            rows = [found[(case.name, vehicle, dt)] for dt in case.timesteps]
            err = np.array([r[0] for r in rows])
            series.append(ContactSeries(
                case, vehicle, sc.integrator, dts, err, tuple(r[1] for r in rows), fit_order(dts, err),
                tuple((level, largest_timestep_meeting(dts, err, level)) for level in config.contact_levels),
                tuple(r[2] for r in rows)))
    return ContactConvergence(tuple(series), tuple(config.contact_levels))


def contact_work(config: Config) -> int:
    return len(config.contact_cars) * COST_TERRAIN_STEP * sum(
        (HEIGHTFIELD_COST if sc.representation == "heightfield" else 1) * steps(sc.duration, dt)
        for case in config.contact_cases for sc in [_scenario(case)] for dt in case.timesteps)
