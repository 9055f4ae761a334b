"""Contact convergence: MuJoCo over terrain (the tyre free to leave the road) against the
exact contact reference, ``linear_ref.simulate_contact``, at a ladder of timesteps.

Per case (config.contact_cases) and car (config.contact_cars), every timestep is run
through :func:`qc_mujoco.pipeline.runner.prepare` and :func:`qc_mujoco.sim.engine.run_batch` (all cases
and cars at one timestep in one batch), and the exact reference is simulated on the same
enveloped road samples the engine's run gives the linear reference (``inputs.road`` on
``inputs.t``). Out: the displacement NRMSE against it (the largest of seat, body and
wheel), the order fitted to it (:func:`qc_mujoco.analyses.validation.convergence.fit_order`), the
largest timestep that meets each of config.contact_levels, and the engine's flights
against the reference's: read from its massless-tyre gap
(:func:`qc_mujoco.pipeline.runner.massless_gap`) and graded by :func:`qc_mujoco.grading.flights.run_agreement`,
the rule the runner grades every terrain run by (event tolerances included).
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

DISPLACEMENTS = compare.DISPLACEMENTS
MIN_FLIGHT_S = flights.MIN_FLIGHT_S  # s: a reference flight this long or longer must show in the engine
# A step over a heightfield costs about 3x a step over boxes (measured on the ISO road
# against the potholes, both at 0.1 ms).
HEIGHTFIELD_COST = 3


@dataclass(frozen=True)
class ContactSeries:
    """One car on one case at every timestep.

    Attributes:
      case: the ContactCase; vehicle: the car.
      integrator: MuJoCo's integrator.
      timesteps: (K,) [s], largest first.
      nrmse: (K,) largest displacement NRMSE against the exact reference [-] (nan where
        the run diverged).
      worst_channel: (K,) the displacement of that NRMSE.
      fit: order fitted to nrmse over timesteps.
      largest_timestep_for: ((level [-], timestep [s] or None), ...) for each of the
        config's levels: the largest timestep at which it and every smaller timestep run
        meet the level (None if the smallest does not).
      flights: (K,) the run's flights.FlightAgreement at each timestep (None where it
        diverged), as the runner grades the same run.
    """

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
        """(K,) flights of the exact reference (any length; 0 where diverged)."""
        return np.array([len(f.reference_flights) if f is not None else 0 for f in self.flights])

    @property
    def missed_flights(self) -> np.ndarray:
        """(K,) FlightAgreement.missed_flights, counted (0 where diverged)."""
        return np.array([len(f.missed_flights) if f is not None else 0 for f in self.flights])

    @property
    def key(self) -> str:
        """'<vehicle>/<case name>', its key in the JSON."""
        return f"{self.vehicle}/{self.case.name}"


@dataclass(frozen=True)
class ContactConvergence:
    """Every ContactSeries (cases in the config's order, cars within), and the NRMSE
    levels [-] their largest_timestep_for answer."""

    series: tuple
    levels: tuple

    def get(self, vehicle: str, case: str) -> ContactSeries:
        """The series of ``vehicle`` on the case named ``case``."""
        return next(s for s in self.series if (s.vehicle, s.case.name) == (vehicle, case))


def largest_timestep_meeting(timesteps, errors, level: float) -> float | None:
    """The largest timestep [s] at which ``errors`` and the errors at every smaller
    timestep are at most ``level``; None if the smallest timestep misses it."""
    order = np.argsort(np.asarray(timesteps, dtype=float))  # smallest first
    dt, err = np.asarray(timesteps, dtype=float)[order], np.asarray(errors, dtype=float)[order]
    best = None
    for d, e in zip(dt, err):
        if not (np.isfinite(e) and e <= level):
            break
        best = float(d)
    return best


def _flights(sc: scenarios.Scenario, params, eng, exact) -> flights.FlightAgreement:
    """The engine's flights against the exact reference's, by the runner's rule."""
    gap = runner.massless_gap(params, eng, terrain.road_input(sc.profile, eng.carriage_x, params.wheel_radius))
    return flights.run_agreement(exact.t, gap, exact)


def _scenario(case: ContactCase) -> scenarios.Scenario:
    return scenarios.make(case.scenario, **case.options_dict)


def contact_convergence(config: Config, *, log: RunLog | None = None) -> ContactConvergence:
    """Run every case of config.contact_cases for config.contact_cars at its timesteps
    against the exact contact reference (see the module's docstring)."""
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
            errs = {n: compare.channel_metrics(t, eng.channels[n], np.asarray(exact[n])).nrmse for n in DISPLACEMENTS}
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


def _run_work(sc: scenarios.Scenario, dt: float) -> int:
    per_step = COST_TERRAIN_STEP * (HEIGHTFIELD_COST if sc.representation == "heightfield" else 1)
    return per_step * steps(sc.duration, dt)


def contact_work(config: Config) -> int:
    """Progress units of :func:`contact_convergence`."""
    return len(config.contact_cars) * sum(_run_work(_scenario(case), dt)
                                          for case in config.contact_cases for dt in case.timesteps)
