"""MJX, MuJoCo's physics in JAX (its JAX backend, ``impl="jax"``), as an engine under test.

It runs the compiled MjModel the runner built (EngineRun.built.model, full precision: never
re-read from 6-digit XML), changed in a copy in memory only where MJX lacks a feature (see
:func:`adapt` and models/ENGINES.md), and returns sim.engine's EngineResult on its grid:

- Inputs: the same per-step controls as sim.engine (sim.engine.controls): row k of ctrl,
  qfrc_applied and mocap_pos held over step k.
- Alignment, as rollout's: each step is ``mjx.forward`` at the step's start (sensors and the
  contact force read there, t_0 .. t_N-1), then the integrator (states after each step,
  t_1 .. t_N); the initial state is put first and one extra forward at t_N, with row N's
  inputs, gives the last sensors. The channels then come from sim.engine's own code.
- Precision: float64 under ``jax.enable_x64`` (an mjx.forward before the lax.scan, else the
  carry's dtypes change on the first step); float32 without it (model and data in float32).
- Divergence: MJX keeps no mjData.warning, so the step counts what MuJoCo C's mj_checkPos,
  mj_checkVel and mj_checkAcc count (a non-finite value or one above mjMAXVAL) under the same
  names (mjWARN_BADQPOS, ...), and sim.engine's divergence check raises on them.
- Batch: the runs of one compiled model (same hash), control layout and step count go
  through one jax.vmap; each layout compiles once per process (about 15-70 s on 2 CPU cores).
"""

from __future__ import annotations

import contextlib
import copy
import importlib.metadata
import importlib.util
import io
import time
from dataclasses import dataclass
from functools import partial
from typing import Sequence

import mujoco
import numpy as np

from qc_mujoco import arguments
from qc_mujoco.errors import QcError
from qc_mujoco.sim import engine

INTEGRATORS = ("Euler", "RK4", "implicitfast")  # those MJX implements (mjx.step); not implicit, discrete
MAXVAL = 1e10  # mjMAXVAL: MuJoCo C warns (mjWARN_BADQPOS/QVEL/QACC) on a value beyond it or not finite
_BAD = ("mjWARN_BADQPOS", "mjWARN_BADQVEL", "mjWARN_BADQACC")
_REDUCE_NONE, _REDUCE_NETFORCE = 0, 3  # sensor_intprm[:, 1] of a contact sensor (MJCF reduce=)
_FOUND_FORCE = 3  # sensor_intprm[:, 0]: data="found force" (bits 0 and 1 of mjtConDataField)


def _import():
    """jax and mujoco.mjx; mjx prints to stdout when MuJoCo Warp is absent (which would
    corrupt ``--json`` output): that is swallowed."""
    with contextlib.redirect_stdout(io.StringIO()):
        import jax
        from mujoco import mjx
    return jax, mjx


def adapt(model: mujoco.MjModel) -> tuple[mujoco.MjModel, tuple]:
    """A copy of ``model`` that MJX loads, and the contact sensors whose values the engine
    computes itself, as ((sensordata address, geom id), ...).

    MJX's JAX backend refuses a contact sensor with ``reduce="netforce"`` (the tread's
    ``tyre_contact``). In the copy that sensor is made unreduced (reduce="none", one slot of
    "found force"), which MJX implements and which keeps its dimension and address, so the
    sensordata layout is the original's; its value is then replaced at every sample by the
    net force summed over the constraint forces of all the geom's contacts (:func:`_net_force`),
    which is what netforce reports. The compiled numbers are otherwise untouched."""
    adapted = copy.deepcopy(model)
    replaced = []
    for sid in np.flatnonzero(model.sensor_type == mujoco.mjtSensor.mjSENS_CONTACT):
        if model.sensor_intprm[sid, 1] != _REDUCE_NETFORCE:
            continue
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, sid)
        if (model.sensor_intprm[sid, 0] != _FOUND_FORCE or model.sensor_objtype[sid] != mujoco.mjtObj.mjOBJ_GEOM
                or model.sensor_reftype[sid] != mujoco.mjtObj.mjOBJ_UNKNOWN):
            raise QcError(f"engine 'mjx': contact sensor {name!r} is adapted only as data=\"found force\" on geom1")
        adapted.sensor_intprm[sid, 1] = _REDUCE_NONE
        replaced.append((int(model.sensor_adr[sid]), int(model.sensor_objid[sid])))
    return adapted, tuple(replaced)


@dataclass(frozen=True)
class Mjx:
    name: str = "mjx"
    precisions: tuple = ("float64", "float32")
    requires: str = "jax and mujoco-mjx"

    def version(self) -> str:
        return importlib.metadata.version("mujoco-mjx")

    def device(self) -> str:
        """JAX's default device, e.g. 'cpu (cpu)' or 'gpu (NVIDIA H100 80GB HBM3)'."""
        jax, _ = _import()
        d = jax.devices()[0]
        return f"{d.platform} ({d.device_kind})"

    def available(self) -> bool:
        return all(importlib.util.find_spec(m) is not None for m in ("jax", "mujoco.mjx"))

    def run_batch(self, runs: Sequence[engine.EngineRun], *, precision: str = "float64") -> list[engine.EngineResult]:
        """Simulate ``runs`` in MJX at ``precision``; results in the order given."""
        arguments.name("precision for engine 'mjx'", precision, self.precisions)
        for i, r in enumerate(runs):
            if not isinstance(r, engine.EngineRun):
                raise TypeError(f"run_batch: runs[{i}] must be an EngineRun, got {type(r).__name__}")
            arguments.name("integrator for engine 'mjx'", r.built.integrator, INTEGRATORS)
        prepared = [engine._prepare(r) for r in runs]
        groups: dict = {}
        for i, p in enumerate(prepared):
            groups.setdefault((p["built"].model_hash, p["control"].shape, p["spec"]), []).append(i)
        results = [None] * len(runs)
        for members in groups.values():
            for i, result in zip(members, _run_group([prepared[i] for i in members], precision)):
                results[i] = result
        return results


def _run_group(group: list[dict], precision: str) -> list[engine.EngineResult]:
    """One vmapped scan over runs of one compiled model, control layout and step count."""
    jax, mjx = _import()
    built = group[0]["built"]
    model = built.model
    nstate = mujoco.mj_stateSize(model, engine._STATE)
    if nstate != 1 + model.nq + model.nv + model.na:
        raise QcError("engine 'mjx': models with history or plugin state are not supported")
    adapted, contacts = adapt(model)
    spec = group[0]["spec"]
    layout = (model.nu, model.nv if spec & engine._QFRC else 0, 3 if spec & engine._MOCAP else 0, contacts)
    with jax.enable_x64(precision == "float64"):
        import jax.numpy as jp

        dtype = jp.float64 if precision == "float64" else jp.float32
        m = mjx.put_model(adapted)
        d0 = mjx.make_data(m)
        states0 = np.stack([p["state0"] for p in group])
        args = (m, d0, *(jp.asarray(a, dtype) for a in (
            states0[:, 1:1 + model.nq], states0[:, 1 + model.nq:1 + model.nq + model.nv], states0[:, 0],
            np.stack([p["control"] for p in group]))))
        compiled = _compiled(jax, args, layout)
        start = time.perf_counter()
        (t, qpos, qvel, act, sensors, bad), last_sensors = jax.block_until_ready(compiled(*args))
        wall = (time.perf_counter() - start) / len(group)
    t, qpos, qvel, act, sensors, bad, last_sensors = (
        np.asarray(a, dtype=float) for a in (t, qpos, qvel, act, sensors, bad, last_sensors))
    out = []
    for j, p in enumerate(group):
        states = np.concatenate([t[j][:, None], qpos[j], qvel[j], act[j]], axis=1)
        warnings = {name: int(n) for name, n in zip(_BAD, bad[j].sum(axis=0)) if n > 0}
        engine._check_divergence(built, states, warnings)
        out.append(engine._channels(built, p["inputs"], np.vstack([p["state0"][None], states]),
                                    np.vstack([sensors[j], last_sensors[j][None]]), warnings, wall))
    return out


_CACHE: dict = {}  # (pytree structure, shapes and dtypes, layout) -> compiled function
_CACHE_SIZE = 8  # distinct layouts kept per process (a compile is 15-70 s; an entry some MB)


def _compiled(jax, args, layout):
    """The compiled batch simulation for ``args``' structure and shapes (compiled once)."""
    leaves, tree = jax.tree_util.tree_flatten(args)
    key = (tree, tuple((x.shape, str(x.dtype)) for x in leaves), layout)
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = jax.jit(partial(_simulate, layout=layout)).lower(*args).compile()
    return _CACHE[key]


def _simulate(m, d0, qpos, qvel, time0, rows, *, layout):
    """Traced: runs (nbatch x nq), (nbatch x nv), (nbatch,) from inputs rows (nbatch x N+1 x
    ncontrol): per run, time, qpos, qvel, act after each step (N x ...), sensors at each
    step's start (N x nsensordata), the divergence checks (N x 3), and the sensors at t_N."""
    jax, mjx = _import()
    import jax.numpy as jp

    nu, nqfrc, nmocap, contacts = layout
    integrate = {mjx.IntegratorType.EULER: mjx.euler, mjx.IntegratorType.RK4: mjx.rungekutta4,
                 mjx.IntegratorType.IMPLICITFAST: mjx.implicit}[m.opt.integrator]

    def with_inputs(d, row):
        d = d.replace(ctrl=row[:nu])
        if nqfrc:
            d = d.replace(qfrc_applied=row[nu:nu + nqfrc])
        if nmocap:
            d = d.replace(mocap_pos=d.mocap_pos.at[0].set(row[nu + nqfrc:nu + nqfrc + 3]))
        return d

    def observed(d):
        sensors = d.sensordata
        for adr, geom in contacts:
            sensors = sensors.at[adr:adr + 4].set(_net_force(jp, mjx, m, d, geom))
        bad = jp.stack([jp.any(~jp.isfinite(x) | (jp.abs(x) > MAXVAL)) for x in (d.qpos, d.qvel, d.qacc)])
        return sensors, bad

    def step(d, row):
        d = mjx.forward(m, with_inputs(d, row))
        sensors, bad = observed(d)
        d = integrate(m, d)
        return d, (d.time, d.qpos, d.qvel, d.act, sensors, bad)

    def one(q, v, t, inputs):
        d = mjx.forward(m, d0.replace(qpos=q, qvel=v, time=t))  # fixes the carry's dtypes
        d, out = jax.lax.scan(step, d, inputs[:-1])
        return out, observed(mjx.forward(m, with_inputs(d, inputs[-1])))[0]

    return jax.vmap(one)(qpos, qvel, time0, rows)


def _net_force(jp, mjx, m, d, geom: int):
    """(4,) [found, fx, fy, fz]: what a contact sensor data="found force" reduce="netforce"
    on ``geom`` reports: how many of its contacts are active, and the net force [N, world
    frame] it exerts on what it touches, summed from the constraint forces (efc_force)."""
    from mujoco.mjx._src import support

    c = d._impl.contact
    touches = (c.geom[:, 0] == geom) | (c.geom[:, 1] == geom)
    found = jp.sum(touches & (c.dist - c.includemargin < 0))
    net = jp.zeros(3, dtype=d.qpos.dtype)
    for dim in sorted(set(np.asarray(c.dim).tolist())):  # contact dimensions are static in MJX
        force, ids = support.contact_force_dim(m, d, dim)  # (k x 6) in each contact's frame
        world = jp.einsum("ki,kij->kj", force[:, :3], c.frame[ids])  # on geom2, by geom1
        sign = jp.where(c.geom[ids, 0] == geom, 1.0, jp.where(c.geom[ids, 1] == geom, -1.0, 0.0))
        net = net + jp.sum(sign[:, None] * world, axis=0)
    return jp.concatenate([found[None].astype(net.dtype), net])


ENGINE = Mjx()
