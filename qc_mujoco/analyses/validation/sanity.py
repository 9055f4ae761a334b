"""Sanity checks: static equilibrium on a flat road, the static tyre deflection, and
determinism (the same run gives the same numbers, bit for bit, alone and in a batch).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from linear_ref import GRAVITY, PRESETS
from qc_mujoco.sim import engine, model
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios, terrain
from qc_mujoco.analyses.validation.config import INTEGRATORS, Config
from qc_mujoco.analyses.validation.runs import COST_TERRAIN_STEP, RunLog, no_progress, run_batch, steps

STATIC_SECONDS = 1.0  # s on a flat road for the static-equilibrium check
STATIC_TIMESTEP = 1e-3  # s
SETTLE_STEPS = 8000  # 8 s at 1 ms: the tyre-deflection drop settles (see static_tyre_deflection)
SETTLE_TIMESTEP = 1e-3  # s
SETTLE_DAMPING = 5000.0  # N s/m on each mass while settling; no effect on the statics
ROADS = ("contact", "kinematic")  # the static runs: on a flat terrain, and on the kinematic road


@dataclass(frozen=True)
class StaticDrift:
    """One static run: vehicle, road ('contact' or 'kinematic'), integrator, and the
    largest displacement of any mass (and of the tread on contact) from equilibrium in
    STATIC_SECONDS on a flat road [m] (nan if the run blew up)."""

    vehicle: str
    road: str
    integrator: str
    drift_m: float


@dataclass(frozen=True)
class TyreDeflection:
    """The hub's sink when the unloaded car settles on a flat road, measured_m [m],
    against weight / k_tyre, expected_m [m]."""

    vehicle: str
    measured_m: float
    expected_m: float

    @property
    def rel_error(self) -> float:
        """measured / expected - 1 [-]."""
        return self.measured_m / self.expected_m - 1.0


@dataclass(frozen=True)
class Sanity:
    """static_drift: a StaticDrift per vehicle, road and integrator; tyre_deflection: a
    TyreDeflection per vehicle; deterministic: repeated and threaded runs equal bit for
    bit; determinism_detail says what was compared or what differed."""

    static_drift: tuple
    tyre_deflection: tuple
    deterministic: bool
    determinism_detail: str

    @property
    def worst_drift(self) -> StaticDrift:
        """The static run that moved most (a run that blew up counts as infinitely far)."""
        return max(self.static_drift, key=lambda d: np.nan_to_num(d.drift_m, nan=np.inf))


def static_drift(config: Config, *, log: RunLog | None = None) -> tuple:
    """A StaticDrift per car of config.vehicles, road of ROADS and integrator."""
    log = RunLog() if log is None else log
    t = np.arange(steps(STATIC_SECONDS, STATIC_TIMESTEP) + 1) * STATIC_TIMESTEP
    flat = terrain.flat(-5.0, 5.0)
    keys, runs = [], []
    for vehicle in config.vehicles:
        for road in ROADS:
            for integ in INTEGRATORS:
                built = model.build(vehicle, terrain=None if road == "kinematic" else flat,
                                    kinematic=road == "kinematic", integrator=integ, timestep=STATIC_TIMESTEP)
                keys.append((vehicle, road, integ))
                runs.append(engine.EngineRun(
                    built, scenarios.Inputs(t=t, road=np.zeros(t.size), forces={}, x=np.full(t.size, np.nan))))
    results = run_batch(runs, [f"static {v} {r} {i}" for v, r, i in keys], log)
    out = []
    for key, res in zip(keys, results):
        if res is None:
            out.append(StaticDrift(*key, float("nan")))
            continue
        moved = [np.abs(res.channels[f"{m}_disp"]).max() for m in model.MASSES]
        if key[1] == "contact":
            moved.append(np.abs(res.tread_disp).max())
        out.append(StaticDrift(*key, float(max(moved))))
    return tuple(out)


def static_tyre_deflection(vehicle: str) -> tuple[float, float, float]:
    """Unload every spring (rest length = geometric length), drop the car onto a flat road
    and let it settle with extra damping on the masses: the hub sinks by weight / k_tyre
    if the contact adds no compliance of its own. Returns (sink, weight / k_tyre) [m] and
    the vertical force the road then carries [N]."""
    p = PRESETS[vehicle]
    spec = model.load_spec(vehicle)
    model.apply_params(spec, p)
    model.set_terrain(spec, terrain.flat(-5.0, 5.0))
    model.set_integrator(spec, runner.DEFAULT_INTEGRATOR, SETTLE_TIMESTEP)
    for name, (a, b) in {"seat_spring": ("seat_bottom", "body_top"), "suspension": ("body_bottom", "wheel_hub"),
                         "tyre": ("wheel_hub", "tread_patch")}.items():
        free = spec.site(a).pos[2] - spec.site(b).pos[2]
        spec.tendon(name).springlength = [free, free]
    m = spec.compile()
    for mass in model.MASSES:
        m.dof_damping[m.jnt_dofadr[m.joint(f"{mass}_z").id]] = SETTLE_DAMPING
    d = mujoco.MjData(m)
    for _ in range(SETTLE_STEPS):
        mujoco.mj_step(m, d)
    sink = -float(d.qpos[m.jnt_qposadr[m.joint("wheel_z").id]])
    force, road = np.zeros(6), 0.0
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, force)
        road += abs(force[0] * d.contact[i].frame[2])  # normal force, its vertical share
    return sink, p.total_mass * GRAVITY / p.k_tyre, road


def _same(a: engine.EngineResult, b: engine.EngineResult) -> list[str]:
    return [n for n in a.channels if not np.array_equal(a.channels[n], b.channels[n])]


def determinism(config: Config, *, log: RunLog | None = None) -> tuple[bool, str]:
    """The default pothole twice through the runner, and inside a threaded batch beside
    other runs: every channel equal bit for bit. Returns (equal, what was compared or
    what differed)."""
    log = RunLog() if log is None else log
    vehicle = config.vehicles[-1]
    sc = scenarios.make("pothole")
    first, second = runner.run(vehicle, sc), runner.run(vehicle, sc)
    log.add(f"determinism {vehicle} pothole (1)", first.engine)
    log.add(f"determinism {vehicle} pothole (2)", second.engine)
    diffs = [f"engine {n}" for n in _same(first.engine, second.engine)]
    diffs += [f"reference {n}" for n in first.reference.keys()
              if not np.array_equal(first.reference[n], second.reference[n])]
    # The same run inside a threaded batch, between two other runs.
    threads = 2
    alone = runner.prepare(vehicle, sc)
    other = runner.prepare(vehicle, scenarios.make("pothole", speed=2.0 * sc.speed))
    batch = engine.run_batch([alone, other, alone], nthread=threads)
    for j, res in enumerate(batch):
        log.add(f"determinism {vehicle} batch run {j}", res)
    diffs += [f"threaded batch {n}" for n in _same(first.engine, batch[0]) + _same(first.engine, batch[2])]
    if diffs:
        return False, "differ: " + ", ".join(diffs[:6])
    return True, (f"{vehicle.upper()} pothole: two runner runs and two copies in a {threads}-thread batch, "
                  f"all channels identical")


def sanity(config: Config, *, progress=no_progress, log: RunLog | None = None) -> Sanity:
    """The three sanity checks for config.vehicles."""
    log = RunLog() if log is None else log
    parts = _parts(config)
    drift = static_drift(config, log=log)
    progress("static equilibrium", parts[0])
    deflection = tuple(TyreDeflection(v, *static_tyre_deflection(v)[:2]) for v in config.vehicles)
    progress("static tyre deflection", parts[1])
    ok, detail = determinism(config, log=log)
    progress("determinism", parts[2])
    return Sanity(drift, deflection, ok, detail)


def _parts(config: Config) -> tuple[int, int, int]:
    n = len(config.vehicles)
    pothole = scenarios.make("pothole")
    return (n * len(ROADS) * len(INTEGRATORS) * steps(STATIC_SECONDS, STATIC_TIMESTEP),
            n * COST_TERRAIN_STEP * SETTLE_STEPS,
            4 * COST_TERRAIN_STEP * steps(pothole.duration, pothole.timestep))


def sanity_work(config: Config) -> int:
    """Progress units of :func:`sanity`."""
    return sum(_parts(config))
