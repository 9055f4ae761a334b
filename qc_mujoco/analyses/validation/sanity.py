"""Sanity checks: static equilibrium on a flat road, the static tyre deflection, and
determinism (the same run gives the same numbers, bit for bit, alone and in a batch)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qc_mujoco.sim import engine, model
from qc_mujoco.sim.model import SETTLE_STEPS, static_tyre_deflection
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import defaults, scenarios, terrain
from qc_mujoco.analyses.validation.config import (COST_TERRAIN_STEP, INTEGRATORS, Config, RunLog, run_batch,
                                                   steps)

STATIC_SECONDS = 1.0  # s on a flat road for the static-equilibrium check
STATIC_TIMESTEP = 1e-3  # s
ROADS = ("contact", "kinematic")  # the static runs: on a flat terrain, and on the kinematic road


@dataclass(frozen=True)
class StaticDrift:
    """One static run (road: one of ROADS): the largest displacement of any mass (and of the tread
    on contact) from equilibrium in STATIC_SECONDS [m] (nan if the run blew up)."""

    vehicle: str
    road: str
    integrator: str
    drift_m: float


@dataclass(frozen=True)
class TyreDeflection:
    """The hub's sink as the car settles on a flat road [m], against weight / k_tyre [m]."""

    vehicle: str
    measured_m: float
    expected_m: float

    @property
    def rel_error(self) -> float:
        return self.measured_m / self.expected_m - 1.0


@dataclass(frozen=True)
class Sanity:
    """A StaticDrift per car, road and integrator; a TyreDeflection per car; whether repeated and
    threaded runs are equal bit for bit, and what was compared or differed."""

    static_drift: tuple
    tyre_deflection: tuple
    deterministic: bool
    determinism_detail: str


def static_drift(config: Config, log: RunLog) -> tuple:
    t = np.arange(steps(STATIC_SECONDS, STATIC_TIMESTEP) + 1) * STATIC_TIMESTEP
    flat, inputs = terrain.flat(-5.0, 5.0), scenarios.Inputs(t=t, road=np.zeros(t.size), forces={},
                                                             x=np.full(t.size, np.nan))
    keys = [(v, road, i) for v in config.vehicles for road in ROADS for i in INTEGRATORS]
    runs = [engine.EngineRun(model.build(v, terrain=None if road == "kinematic" else flat, integrator=i,
                                         kinematic=road == "kinematic", timestep=STATIC_TIMESTEP), inputs)
            for v, road, i in keys]
    results = run_batch(runs, [f"static {v} {r} {i}" for v, r, i in keys], log)
    out = []
    for key, res in zip(keys, results):
        moved = [np.nan] if res is None else [np.abs(res.channels[f"{m}_disp"]).max() for m in model.MASSES]
        if res is not None and key[1] == "contact":
            moved.append(np.abs(res.tread_disp).max())
        out.append(StaticDrift(*key, float(max(moved))))
    return tuple(out)


def _same(a: engine.EngineResult, b: engine.EngineResult) -> list[str]:
    return [n for n in a.channels if not np.array_equal(a.channels[n], b.channels[n])]


def determinism(config: Config, log: RunLog) -> tuple[bool, str]:
    """The default pothole twice through the runner and twice in a threaded batch beside
    another run: (every channel equal bit for bit, what was compared or differed)."""
    vehicle = config.vehicles[-1]
    sc = scenarios.make("pothole")
    first, second = runner.run(vehicle, sc), runner.run(vehicle, sc)
    for k, res in enumerate((first, second), start=1):
        log.add(f"determinism {vehicle} pothole ({k})", res.engine.warnings)
    diffs = [f"engine {n}" for n in _same(first.engine, second.engine)]
    diffs += [f"reference {n}" for n in first.reference.keys()
              if not np.array_equal(first.reference[n], second.reference[n])]
    alone = runner.prepare(vehicle, sc)
    other = runner.prepare(vehicle, scenarios.make("pothole", speed=2.0 * sc.speed))
    batch = engine.run_batch([alone, other, alone], nthread=2)
    for j, res in enumerate(batch):
        log.add(f"determinism {vehicle} batch run {j}", res.warnings)
    diffs += [f"threaded batch {n}" for n in _same(first.engine, batch[0]) + _same(first.engine, batch[2])]
    return (not diffs, "differ: " + ", ".join(diffs[:6]) if diffs else
            f"{vehicle.upper()} pothole: two runner runs and two copies in a 2-thread batch, all channels "
            "identical")


def sanity(config: Config, *, log: RunLog | None = None) -> Sanity:
    log = RunLog() if log is None else log
    deflection = tuple(TyreDeflection(v, *static_tyre_deflection(v, integrator=defaults.TERRAIN_INTEGRATOR)[:2])
                       for v in config.vehicles)
    return Sanity(static_drift(config, log), deflection, *determinism(config, log))


def sanity_work(config: Config) -> int:
    """Cost units of :func:`sanity`: static runs, the drops, four pothole runs."""
    pothole = scenarios.make("pothole")
    return (len(config.vehicles) * (len(ROADS) * len(INTEGRATORS) * steps(STATIC_SECONDS, STATIC_TIMESTEP)
                                    + COST_TERRAIN_STEP * SETTLE_STEPS)
            + 4 * COST_TERRAIN_STEP * steps(pothole.duration, pothole.timestep))
