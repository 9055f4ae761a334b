"""Inputs through a compiled quarter car in MuJoCo C (``mujoco.rollout``), and the helpers every
engine (sim/engines/) shares. Controls held over each step: the carriage's speed (ctrl), forces
(qfrc_applied), the kinematic road (mocap_pos). Results on t_0 .. t_N: the initial state first
(rollout gives the state after each step), the sensors at t_N from one extra mj_forward.
"""

from __future__ import annotations

import os
import time
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Sequence

import mujoco
import numpy as np
from mujoco import rollout

from linear_ref import GRAVITY
from qc_mujoco.errors import DivergenceError
from qc_mujoco.sim.model import CARRIAGE_START, MASSES, BuiltModel
from qc_mujoco.sim.records import EngineResult  # noqa: F401 (re-exported: defined without MuJoCo)
from qc_mujoco.scenario.scenarios import Inputs

__all__ = ["CONTACT_EPS_N", "CTRL", "MAXVAL", "MOCAP", "QFRC", "STATE", "EngineResult", "EngineRun",
           "Prepared", "bad_values", "batch_key", "controls", "group", "initial_state", "prepare_all",
           "result", "run", "run_batch", "run_grouped", "run_isolated"]

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
CTRL = mujoco.mjtState.mjSTATE_CTRL
QFRC = mujoco.mjtState.mjSTATE_QFRC_APPLIED
MOCAP = mujoco.mjtState.mjSTATE_MOCAP_POS

CONTACT_EPS_N = 1e-6  # N: a contact force below this counts as no contact (solver round-off)
NO_SENSORS = mujoco.mjtDisableBit.mjDSBL_SENSOR  # EngineRun.sensors False
MAXVAL = 1e10  # mjMAXVAL: C's mj_checkPos/Vel/Acc warn on a value beyond it or not finite


@dataclass(frozen=True)
class EngineRun:
    """One engine run, checked: x0 [m] the tread centre's start, speed [m/s] the carriage's.
    ``sensors`` False: MuJoCo C computes no sensor (mjDSBL_SENSOR: no accelerations, no contact
    force), for a check that reads the states alone. The states are the same bit for bit (sensors
    write nothing the step reads), the rollout 0.63x as long for Euler and 0.87x for RK4 (measured:
    the 5 s chirp at 0.125 ms, 0.59 s against 0.37 s, 1.52 s against 1.32 s; the framelinacc sensors
    run mj_rnePostConstraint every step). Other engines compute them anyway."""

    built: BuiltModel
    inputs: Inputs
    x0: float = CARRIAGE_START
    speed: float = 0.0
    sensors: bool = True

    def __post_init__(self):
        if not isinstance(self.built, BuiltModel) or not isinstance(self.inputs, Inputs):
            raise TypeError(f"EngineRun needs a BuiltModel and an Inputs, got {type(self.built).__name__} "
                            f"and {type(self.inputs).__name__}")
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
    model, data = built.model, mujoco.MjData(built.model)
    data.qpos[:] = built.qpos_eq
    data.qpos[built.joint_qpos("carriage_x")] = x0 - CARRIAGE_START
    data.qvel[built.joint_dof("carriage_x")] = speed
    if built.kinematic:
        data.mocap_pos[0] = [x0, 0.0, 0.0]
    state = np.empty(mujoco.mj_stateSize(model, STATE))
    mujoco.mj_getState(model, data, state, STATE)
    return state


def controls(built: BuiltModel, inputs: Inputs, *, speed: float) -> tuple[np.ndarray, int]:
    """Controls (N x ncontrol, columns in mjtState order) and their spec: step k holds row k."""
    model, n, spec = built.model, inputs.t.size, CTRL
    parts = [np.full((n, model.nu), speed)]
    if inputs.forces:
        qfrc = np.zeros((n, model.nv))
        for target, values in inputs.forces.items():
            qfrc[:, built.joint_dof(f"{target}_z")] = np.broadcast_to(values, inputs.t.shape)
        parts.append(qfrc)
        spec |= QFRC
    if built.kinematic:
        mocap = np.zeros((n, 3))
        mocap[:, 0] = CARRIAGE_START
        mocap[:, 2] = inputs.road
        parts.append(mocap)
        spec |= MOCAP
    return np.concatenate(parts, axis=1), spec


def run(built: BuiltModel, inputs: Inputs, *, x0: float = CARRIAGE_START, speed: float = 0.0) -> EngineResult:
    """Simulate ``inputs`` (their grid spacing the model's timestep)."""
    return run_batch([EngineRun(built, inputs, x0, speed)], nthread=1)[0]


def run_batch(runs: "Sequence[EngineRun]", *, nthread: int | None = None) -> list[EngineResult]:
    """One rollout per signature, step count and control layout; results in the order given."""
    prepared = prepare_all(runs)
    groups = group(prepared, lambda p: (p.control.shape, p.spec, p.run.built.model.signature, p.run.sensors))
    results = [None] * len(runs)
    threads = nthread or os.cpu_count() or 1

    def run_group(members, group_threads):
        states, sensors, warnings, wall = _rollout([prepared[i] for i in members], group_threads)
        if warnings and len(members) > 1:  # MuJoCo counts warnings per thread, not per run: whose?
            for i in members:
                run_group([i], 1)
            return
        for j, i in enumerate(members):
            results[i] = _finish(prepared[i], states[j], sensors[j], warnings, wall)

    if len(groups) > 1 and threads > 1:
        # A terrain run and its kinematic twin side by side: rollout releases the GIL.
        share = max(1, threads // len(groups))
        with ThreadPoolExecutor(max_workers=min(len(groups), threads)) as pool:
            for f in [pool.submit(run_group, members, share) for members in groups.values()]:
                f.result()
    else:
        for members in groups.values():
            run_group(members, threads)
    return results


def run_isolated(runs: "Sequence[EngineRun]", *, nthread: int | None = None, batch=None) -> list:
    """``batch(runs)``; if it raises, each run alone, an exception in the place of one that fails."""
    batch = batch or (lambda rs: run_batch(rs, nthread=nthread if len(rs) > 1 else 1))
    try:
        return batch(runs)
    except Exception:  # noqa: BLE001: a run failed; find which, one by one
        out = []
        for r in runs:
            try:
                out.append(batch([r])[0])
            except Exception as exc:  # noqa: BLE001: returned in the run's place
                out.append(exc)
        return out


@dataclass(frozen=True)
class Prepared:
    """An EngineRun as engines feed it: initial state (nstate,), :func:`controls` and spec."""

    run: EngineRun
    state0: np.ndarray
    control: np.ndarray
    spec: int


def prepare_all(runs: "Sequence[EngineRun]") -> list[Prepared]:
    for i, r in enumerate(runs):
        if not isinstance(r, EngineRun):
            raise TypeError(f"run_batch: runs[{i}] must be an EngineRun, got {type(r).__name__}")
    return [Prepared(r, initial_state(r.built, x0=r.x0, speed=r.speed),
                     *controls(r.built, r.inputs, speed=r.speed)) for r in runs]


def batch_key(p: Prepared) -> tuple:
    """What one batch's worlds share: the model as it is now (its MJB hash), step count, control layout."""
    return p.run.built.model_hash, p.control.shape, p.spec


def group(prepared: list[Prepared], key) -> dict:
    out: dict = {}
    for i, p in enumerate(prepared):
        out.setdefault(key(p), []).append(i)
    return out


def run_grouped(prepared: list[Prepared], run_group) -> list[EngineResult]:
    """Each batch_key group through ``run_group(list[Prepared])``; results in the order given."""
    results = [None] * len(prepared)
    for members in group(prepared, batch_key).values():
        for i, result in zip(members, run_group([prepared[i] for i in members])):
            results[i] = result
    return results


def _rollout(group: list[Prepared], nthread: int | None):
    """States and sensors (nbatch x nstep x ...), all runs' warnings together, wall time per run."""
    models = [p.run.built.model for p in group]
    threads = min(len(group), nthread or os.cpu_count() or 1)
    datas = [mujoco.MjData(models[0]) for _ in range(threads)]
    flags = [m.opt.disableflags for m in models]
    start = time.perf_counter()
    try:
        for m, p in zip(models, group):
            if not p.run.sensors:  # for this rollout only: the model is the caller's
                m.opt.disableflags |= NO_SENSORS
        states, sensors = rollout.rollout(
            models if len(group) > 1 else models[0], datas if threads > 1 else datas[0],
            np.stack([p.state0 for p in group]), np.stack([p.control[:-1] for p in group]),
            control_spec=group[0].spec, nstep=group[0].control.shape[0] - 1)
    finally:
        for m, flag in zip(models, flags):
            m.opt.disableflags = flag
    wall = (time.perf_counter() - start) / len(group)
    warnings = sum((Counter(_warnings(d)) for d in datas), Counter())
    return states, sensors, dict(warnings), wall


def _finish(p: Prepared, states: np.ndarray, sensors: np.ndarray, warnings: dict, wall: float):
    if not p.run.sensors:
        return result(p, states, None, warnings, wall)
    # Sensors at the last sample: one forward pass at the final state and sample N's inputs.
    model, data = p.run.built.model, mujoco.MjData(p.run.built.model)
    mujoco.mj_setState(model, data, states[-1], STATE)
    mujoco.mj_setState(model, data, p.control[-1], p.spec)  # the columns are in mjtState order
    mujoco.mj_forward(model, data)
    return result(p, states, np.vstack([sensors, data.sensordata[None]]), warnings, wall)


def _warnings(data: mujoco.MjData) -> dict:
    return {w.name: int(data.warning[w].number) for w in mujoco.mjtWarning.__members__.values()
            if w.name != "mjNWARNING" and data.warning[w].number > 0}


def bad_values(qpos: np.ndarray, qvel: np.ndarray, qacc: np.ndarray) -> dict:
    """Per warning name, the steps whose qpos, qvel or qacc C's mj_checkPos/Vel/Acc would count."""
    counts = {name: int(np.sum(np.any(~np.isfinite(x) | (np.abs(x) > MAXVAL), axis=1)))
              for name, x in zip(("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC"), (qpos, qvel, qacc))}
    return {name: n for name, n in counts.items() if n}


def result(p: Prepared, states: np.ndarray, sensors: np.ndarray | None, warnings: dict,
           wall: float) -> EngineResult:
    """``p``'s EngineResult of ``states`` (N-1 x nstate), ``sensors`` (N x nsensordata; None: not
    computed); DivergenceError."""
    built, inputs = p.run.built, p.run.inputs
    finite = np.all(np.isfinite(states), axis=1)
    if warnings.get("mjWARN_BADQACC", 0) or not finite.all():
        when = "" if finite.all() else f" at t = {float(states[np.argmin(finite), 0]):.4g} s"
        raise DivergenceError(f"MuJoCo diverged{when} (integrator {built.integrator}, timestep "
                              f"{built.timestep:g} s): the timestep is too large for this model")
    states = np.vstack([p.state0[None], states])
    model, params, nq = built.model, built.params, built.model.nq
    qpos, qvel = states[:, 1:1 + nq], states[:, 1 + nq:1 + nq + model.nv]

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
    if sensors is not None:  # framelinacc includes MuJoCo's gravity offset: +g at rest.
        ch.update({f"{m}_acc": sensor(f"{m}_acc")[:, 2] - GRAVITY for m in MASSES})
    if built.kinematic:
        tread, tread_vel, contact = inputs.road.copy(), np.zeros_like(inputs.road), np.zeros_like(inputs.road)
        height, in_contact = tread, np.ones(inputs.road.shape, dtype=bool)
    else:
        tread, tread_vel = disp("tread"), vel("tread")
        height = qpos[:, built.joint_qpos("tread_z")].copy()  # 0: touching the flat road unloaded
        contact = in_contact = None
        if sensors is not None:
            raw = sensor("tyre_contact")  # found, force (x, y, z) exerted by the tread on the terrain
            contact = np.where(raw[:, 0] > 0, -raw[:, 3], 0.0)
            in_contact = contact > CONTACT_EPS_N
    ch["seat_defl"] = ch["seat_disp"] - ch["body_disp"]
    ch["susp_defl"] = ch["body_disp"] - ch["wheel_disp"]
    ch["tyre_defl"] = ch["wheel_disp"] - tread
    # The tyre spring's dynamic force on the wheel, upward (the linear model's tyre_force).
    ch["tyre_force"] = -params.k_tyre * ch["tyre_defl"] - params.c_tyre * (ch["wheel_vel"] - tread_vel)
    cx = built.joint_qpos("carriage_x")
    return EngineResult(
        t=inputs.t.copy(), channels=ch, carriage_x=qpos[:, cx] + CARRIAGE_START,
        carriage_speed=qvel[:, built.joint_dof("carriage_x")].copy(), tread_disp=tread, tread_height=height,
        contact_force=contact, in_contact=in_contact, warnings=warnings, wall_time_s=wall)
