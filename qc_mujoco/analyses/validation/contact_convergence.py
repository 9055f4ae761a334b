"""Contact convergence: MuJoCo over terrain (the tyre free to leave the road) at a ladder
of timesteps against the exact contact reference, ``linear_ref.simulate_contact``, on the
same enveloped road samples: the displacement NRMSE, its fitted order, the largest
timestep meeting each level, and the flights graded by the runner's rule
(:func:`qc_mujoco.grading.flights.run_agreement`). All runs at one timestep go in one batch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import linear_ref
from qc_mujoco.grading import compare, flights
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios, terrain
from qc_mujoco.analyses.validation.config import Config, ContactCase
from qc_mujoco.analyses.validation.convergence import OrderFit, fit_order
from qc_mujoco.analyses.validation.runs import COST_TERRAIN_STEP, RunLog, run_batch, steps

# A step over a heightfield costs about 3x a step over boxes (measured on the ISO road
# against the potholes, both at 0.1 ms).
HEIGHTFIELD_COST = 3


@dataclass(frozen=True)
class ContactSeries:
    """One car on one case: timesteps (K,) [s] largest first; nrmse (K,) the largest
    displacement NRMSE [-] (nan: diverged) and worst_channel (K,) its displacement;
    largest_timestep_for: ((level, timestep [s] or None), ...); flights (K,):
    flights.FlightAgreement (None: diverged)."""

    case: ContactCase
    vehicle: str
    integrator: str
    timesteps: np.ndarray
    nrmse: np.ndarray
    worst_channel: tuple
    fit: OrderFit
    largest_timestep_for: tuple
    flights: tuple

    @property
    def reference_flights(self) -> np.ndarray:
        return np.array([len(f.reference_flights) if f is not None else 0 for f in self.flights])

    @property
    def missed_flights(self) -> np.ndarray:
        return np.array([len(f.missed_flights) if f is not None else 0 for f in self.flights])

    @property
    def key(self) -> str:
        return f"{self.vehicle}/{self.case.name}"


@dataclass(frozen=True)
class ContactConvergence:
    """Every ContactSeries (cases in the config's order, cars within) and the NRMSE levels [-]."""

    series: tuple
    levels: tuple

    def get(self, vehicle: str, case: str) -> ContactSeries:
        return next(s for s in self.series if (s.vehicle, s.case.name) == (vehicle, case))


def largest_timestep_meeting(timesteps, errors, level: float) -> float | None:
    """The largest timestep [s] at which ``errors`` and the errors at every smaller
    timestep are at most ``level``; None if the smallest timestep misses it."""
    order = np.argsort(np.asarray(timesteps, dtype=float))  # smallest first
    best = None
    for d, e in zip(np.asarray(timesteps, dtype=float)[order], np.asarray(errors, dtype=float)[order]):
        if not (np.isfinite(e) and e <= level):
            break
        best = float(d)
    return best


def _flights(sc: scenarios.Scenario, params, eng, exact) -> flights.FlightAgreement:
    gap = runner.massless_gap(params, eng, terrain.road_input(sc.profile, eng.carriage_x, params.wheel_radius))
    return flights.run_agreement(exact.t, gap, exact)


def _scenario(case: ContactCase) -> scenarios.Scenario:
    return scenarios.make(case.scenario, **case.options_dict)


def contact_convergence(config: Config, *, log: RunLog | None = None) -> ContactConvergence:
    """Every case of config.contact_cases for config.contact_cars at its timesteps."""
    log = RunLog() if log is None else log
    cases = [(case, _scenario(case)) for case in config.contact_cases]
    found: dict = {}  # (case name, vehicle, dt) -> (nrmse, worst channel, FlightAgreement)
    all_dts = sorted({dt for case in config.contact_cases for dt in case.timesteps}, reverse=True)
    for dt in all_dts:
        todo = [(case, sc, v) for case, sc in cases if dt in case.timesteps for v in config.contact_cars]
        prepared = [runner.prepare(v, sc, timestep=dt) for _, sc, v in todo]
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
    """Progress units of :func:`contact_convergence`."""
    scs = [(_scenario(case), case.timesteps) for case in config.contact_cases]
    return len(config.contact_cars) * COST_TERRAIN_STEP * sum(
        (HEIGHTFIELD_COST if sc.representation == "heightfield" else 1) * steps(sc.duration, dt)
        for sc, dts in scs for dt in dts)
