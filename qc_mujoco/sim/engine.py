"""Runs a scenario's inputs through a compiled quarter car in MuJoCo.

MuJoCo steps the whole run itself (``mujoco.rollout``): no Python loop over steps. The
inputs enter as per-step controls: the carriage servo's set speed (ctrl), the applied
forces (qfrc_applied) and the kinematic road's height (mocap_pos), each held over its step.

Sample alignment: rollout returns the state *after* each step (t_1 .. t_N) and the sensor
values computed *during* each step, i.e. at its start (t_0 .. t_N-1). The result puts both
on the grid t_0 .. t_N: positions and velocities are prefixed with the initial state, and
the sensors at t_N come from one extra mj_forward.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Sequence

import mujoco
import numpy as np
from mujoco import rollout

from linear_ref import GRAVITY
from qc_mujoco.errors import DivergenceError
from qc_mujoco.sim.model import CARRIAGE_START, MASSES, BuiltModel
from qc_mujoco.scenario.scenarios import Inputs

_STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
_CTRL = mujoco.mjtState.mjSTATE_CTRL
_QFRC = mujoco.mjtState.mjSTATE_QFRC_APPLIED
_MOCAP = mujoco.mjtState.mjSTATE_MOCAP_POS

CONTACT_EPS_N = 1e-6  # N: a contact force below this counts as no contact (solver round-off)


@dataclass(frozen=True)
class EngineResult:
    """What MuJoCo computed, on the time grid t (N,) [s].

    Attributes:
      t: (N,) time [s].
      channels: engine values by reference output name (seat_disp ... tyre_force), each (N,),
        displacements from the static equilibrium, SI units.
      carriage_x: (N,) tread-centre position along the road [m].
      carriage_speed: (N,) forward speed [m/s].
      tread_disp: (N,) tread height from its equilibrium [m] (the kinematic road's height
        for kinematic runs).
      tread_height: (N,) height of the tread's lowest point above the flat road level [m]:
        tread_disp less the contact's static penetration (what a gap is measured from).
      contact_force: (N,) upward force of the terrain on the tread [N] (zeros when kinematic).
      in_contact: (N,) bool, a contact force above CONTACT_EPS_N (all True when kinematic).
      warnings: MuJoCo warning name -> count over the run.
      wall_time_s: seconds spent in rollout.
    """

    t: np.ndarray
    channels: dict
    carriage_x: np.ndarray
    carriage_speed: np.ndarray
    tread_disp: np.ndarray
    tread_height: np.ndarray
    contact_force: np.ndarray
    in_contact: np.ndarray
    warnings: dict = field(default_factory=dict)
    wall_time_s: float = 0.0


@dataclass(frozen=True)
class EngineRun:
    """One engine run, checked when made: a compiled model, its inputs, where the tread
    centre starts and how fast the carriage moves.

    Attributes:
      built: the compiled quarter car (model.build).
      inputs: the scenario's inputs on their time grid, whose spacing is the model's timestep.
      x0: tread-centre position along the road at t = 0 [m].
      speed: forward speed of the carriage [m/s] (0 for kinematic and force runs).
    """

    built: BuiltModel
    inputs: Inputs
    x0: float = CARRIAGE_START
    speed: float = 0.0

    def __post_init__(self):
        if not isinstance(self.built, BuiltModel):
            raise TypeError(f"EngineRun.built must be a BuiltModel, got {type(self.built).__name__}")
        if not isinstance(self.inputs, Inputs):
            raise TypeError(f"EngineRun.inputs must be an Inputs, got {type(self.inputs).__name__}")
        t = np.asarray(self.inputs.t)
        if t.ndim != 1 or t.size < 2:
            raise ValueError(f"EngineRun inputs need a 1-D time grid of at least 2 samples, got shape {t.shape}")
        dt = float(t[1] - t[0])
        timestep = self.built.model.opt.timestep
        if abs(dt - timestep) > 1e-12 * dt:
            raise ValueError(f"input grid spacing {dt} s differs from the model's timestep {timestep} s")
        for name in ("x0", "speed"):
            value = float(getattr(self, name))
            if not np.isfinite(value):
                raise ValueError(f"EngineRun.{name} must be finite, got {value}")
            object.__setattr__(self, name, value)


def initial_state(built: BuiltModel, *, x0: float, speed: float) -> np.ndarray:
    """Full physics state (nstate,) at static equilibrium, tread centre at x0, moving at speed."""
    model = built.model
    data = mujoco.MjData(model)
    data.qpos[:] = built.qpos_eq
    data.qpos[built.joint_qpos("carriage_x")] = x0 - CARRIAGE_START
    data.qvel[built.joint_dof("carriage_x")] = speed
    if built.kinematic:
        data.mocap_pos[0] = [x0, 0.0, 0.0]
    state = np.empty(mujoco.mj_stateSize(model, _STATE))
    mujoco.mj_getState(model, data, state, _STATE)
    return state


def controls(built: BuiltModel, inputs: Inputs, *, speed: float) -> tuple[np.ndarray, int]:
    """Controls, one row per sample (N, ncontrol), and their mjtState spec.

    Step k holds row k, as the reference's zero-order hold does; the last row (sample N)
    drives no step, only the sensors evaluated at the final sample.
    """
    model = built.model
    n = inputs.t.size
    parts = [np.full((n, model.nu), speed)]
    spec = _CTRL
    if inputs.forces:
        qfrc = np.zeros((n, model.nv))
        for target, values in inputs.forces.items():
            qfrc[:, built.joint_dof(f"{target}_z")] = np.broadcast_to(values, inputs.t.shape)
        parts.append(qfrc)
        spec |= _QFRC
    if built.kinematic:
        mocap = np.zeros((n, 3))
        mocap[:, 0] = CARRIAGE_START
        mocap[:, 2] = inputs.road
        parts.append(mocap)
        spec |= _MOCAP
    return np.concatenate(parts, axis=1), spec  # columns in mjtState bit order: ctrl, qfrc, mocap


def run(built: BuiltModel, inputs: Inputs, *, x0: float = CARRIAGE_START, speed: float = 0.0) -> EngineResult:
    """Simulate ``inputs`` (on their time grid, whose spacing must be the model's timestep)."""
    return run_batch([EngineRun(built, inputs, x0, speed)], nthread=1)[0]


def run_batch(runs: "Sequence[EngineRun]", *, nthread: int | None = None) -> list[EngineResult]:
    """Simulate several runs in one rollout call, ``nthread`` threads (default: one per CPU,
    at most one per run). Models may differ (terrain, parameters), but runs are batched per
    common number of steps and control layout. Returns the results in the order given.
    """
    for i, r in enumerate(runs):
        if not isinstance(r, EngineRun):
            raise TypeError(f"run_batch: runs[{i}] must be an EngineRun, got {type(r).__name__}")
    prepared = [_prepare(r) for r in runs]
    groups: dict = {}
    for i, p in enumerate(prepared):
        # rollout batches models of one size signature (same terrain geom count and so on).
        groups.setdefault((p["control"].shape, p["spec"], p["built"].model.signature), []).append(i)
    results = [None] * len(runs)
    threads = nthread or os.cpu_count() or 1

    def run_group(key, members, group_threads):
        (shape, spec, _) = key
        states, sensors, warnings, wall = _rollout([prepared[i] for i in members], spec, shape[0] - 1, group_threads)
        if warnings and len(members) > 1:
            # MuJoCo counts warnings per thread, not per run: find out whose they are.
            for i in members:
                st, se, w, t = _rollout([prepared[i]], spec, shape[0] - 1, 1)
                results[i] = _finish(prepared[i], st[0], se[0], w, t)
            return
        for j, i in enumerate(members):
            results[i] = _finish(prepared[i], states[j], sensors[j], warnings, wall)

    if len(groups) > 1 and threads > 1:
        # Groups of different model signatures (a terrain run and its kinematic twin) side by
        # side: rollout releases the GIL, so each group gets its share of the threads.
        share = max(1, threads // len(groups))
        with ThreadPoolExecutor(max_workers=min(len(groups), threads)) as pool:
            for f in [pool.submit(run_group, key, members, share) for key, members in groups.items()]:
                f.result()
    else:
        for key, members in groups.items():
            run_group(key, members, threads)
    return results


def run_isolated(runs: "Sequence[EngineRun]", *, nthread: int | None = None) -> list:
    """:func:`run_batch`, but if the batch raises, every run is simulated again alone (one
    thread), and a run that raises alone gives its exception in its place. Which failures a
    caller accepts is its own: validation only a DivergenceError, a sweep any."""
    try:
        return run_batch(runs, nthread=nthread)
    except Exception:  # noqa: BLE001: a run failed; find which, one by one
        out = []
        for r in runs:
            try:
                out.append(run_batch([r], nthread=1)[0])
            except Exception as exc:  # noqa: BLE001: returned in the run's place
                out.append(exc)
        return out


def _rollout(group: list[dict], spec: int, nstep: int, nthread: int | None):
    """One rollout call over runs of one model signature: states and sensors (nbatch x
    nstep x ...), the warnings of all of them together, and the wall time per run."""
    models = [p["built"].model for p in group]
    threads = min(len(group), nthread or os.cpu_count() or 1)
    datas = [mujoco.MjData(models[0]) for _ in range(threads)]
    start = time.perf_counter()
    states, sensors = rollout.rollout(
        models if len(group) > 1 else models[0], datas if threads > 1 else datas[0],
        np.stack([p["state0"] for p in group]), np.stack([p["control"][:-1] for p in group]),
        control_spec=spec, nstep=nstep)
    wall = (time.perf_counter() - start) / len(group)
    warnings: dict = {}
    for d in datas:
        for name, n in _warnings(d).items():
            warnings[name] = warnings.get(name, 0) + n
    return states, sensors, warnings, wall


def _prepare(r: EngineRun) -> dict:
    control, spec = controls(r.built, r.inputs, speed=r.speed)
    return {"built": r.built, "inputs": r.inputs, "state0": initial_state(r.built, x0=r.x0, speed=r.speed),
            "control": control, "spec": spec}


def _finish(p: dict, states: np.ndarray, sensors: np.ndarray, warnings: dict, wall: float) -> EngineResult:
    built, model = p["built"], p["built"].model
    _check_divergence(built, states, warnings)
    # Sensors at the last sample: one forward pass at the final state and sample N's inputs.
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, states[-1], _STATE)
    _set_controls(built, data, p["control"][-1], p["spec"])
    mujoco.mj_forward(model, data)
    sensors = np.vstack([sensors, data.sensordata[None]])
    states = np.vstack([p["state0"][None], states])
    return _channels(built, p["inputs"], states, sensors, warnings, wall)


def _set_controls(built: BuiltModel, data: mujoco.MjData, row: np.ndarray, spec: int) -> None:
    model = built.model
    data.ctrl[:] = row[:model.nu]
    at = model.nu
    if spec & _QFRC:
        data.qfrc_applied[:] = row[at:at + model.nv]
        at += model.nv
    if spec & _MOCAP:
        data.mocap_pos[0] = row[at:at + 3]


def _warnings(data: mujoco.MjData) -> dict:
    return {w.name: int(data.warning[w].number) for w in mujoco.mjtWarning.__members__.values()
            if w.name != "mjNWARNING" and data.warning[w].number > 0}


def _check_divergence(built: BuiltModel, states: np.ndarray, warnings: dict) -> None:
    bad = warnings.get("mjWARN_BADQACC", 0) > 0 or not np.all(np.isfinite(states))
    if not bad:
        return
    finite = np.all(np.isfinite(states), axis=1)
    t_bad = float(states[np.argmin(finite), 0]) if not finite.all() else float("nan")
    when = f" at t = {t_bad:.4g} s" if np.isfinite(t_bad) else ""
    raise DivergenceError(
        f"MuJoCo diverged{when} (integrator {built.integrator}, timestep {built.timestep:g} s): "
        f"the timestep is too large for this model"
    )


def _channels(built, inputs, states, sensors, warnings, wall) -> EngineResult:
    model, p = built.model, built.params
    nq = model.nq
    qpos = states[:, 1:1 + nq]
    qvel = states[:, 1 + nq:1 + nq + model.nv]

    def disp(name):
        adr = built.joint_qpos(f"{name}_z")
        return qpos[:, adr] - built.qpos_eq[adr]

    def vel(name):
        return qvel[:, built.joint_dof(f"{name}_z")]

    def sensor(name):
        sid = model.sensor(name).id
        adr, dim = model.sensor_adr[sid], model.sensor_dim[sid]
        return sensors[:, adr:adr + dim]

    ch = {f"{m}_disp": disp(m) for m in MASSES}
    ch.update({f"{m}_vel": vel(m) for m in MASSES})
    # framelinacc includes MuJoCo's gravity offset: +g at rest.
    ch.update({f"{m}_acc": sensor(f"{m}_acc")[:, 2] - GRAVITY for m in MASSES})
    if built.kinematic:
        tread, tread_vel = inputs.road.copy(), np.zeros_like(inputs.road)
        height = tread
        contact = np.zeros_like(inputs.road)
        in_contact = np.ones(inputs.road.shape, dtype=bool)
    else:
        tread, tread_vel = disp("tread"), vel("tread")
        height = qpos[:, built.joint_qpos("tread_z")].copy()  # 0: touching the flat road unloaded
        raw = sensor("tyre_contact")  # found, force (x, y, z) exerted by the tread on the terrain
        contact = np.where(raw[:, 0] > 0, -raw[:, 3], 0.0)
        in_contact = contact > CONTACT_EPS_N
    ch["seat_defl"] = ch["seat_disp"] - ch["body_disp"]
    ch["susp_defl"] = ch["body_disp"] - ch["wheel_disp"]
    ch["tyre_defl"] = ch["wheel_disp"] - tread
    # Dynamic force of the tyre spring on the wheel, upward: what the linear model's
    # tyre_force is (the static preload taken out).
    ch["tyre_force"] = -p.k_tyre * ch["tyre_defl"] - p.c_tyre * (ch["wheel_vel"] - tread_vel)
    cx = built.joint_qpos("carriage_x")
    return EngineResult(
        t=inputs.t.copy(), channels=ch, carriage_x=qpos[:, cx] + CARRIAGE_START,
        carriage_speed=qvel[:, built.joint_dof("carriage_x")].copy(), tread_disp=tread, tread_height=height,
        contact_force=contact,
        in_contact=in_contact, warnings=warnings, wall_time_s=wall,
    )
