"""MJX (``impl="jax"``) as an engine under test: the compiled MjModel, changed in a copy only where
MJX lacks a feature (:func:`adapt`; models/ENGINES.md). Each step is ``mjx.forward`` (sensors),
then the integrator; one extra forward at t_N. float64 under ``jax.enable_x64`` (an mjx.forward
before the lax.scan, else the carry's dtypes change). Runs of one compiled model, control layout
and step count go through one jax.vmap, compiled once per process (15-70 s on 2 CPU cores), split
across JAX's CPU devices by ``shard_map`` where there are several (:func:`_compiled`). MJX's line search
is traced as a ``lax.while_loop`` (:func:`_linesearch_while_loop`): the same iterates.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import importlib.metadata
import io
import os
import threading
import time
from dataclasses import dataclass
from typing import Sequence

import mujoco
import numpy as np

from qc_mujoco import arguments
from qc_mujoco.errors import QcError
from qc_mujoco.sim import engine, library

INTEGRATORS = ("Euler", "RK4", "implicitfast")  # those MJX implements (mjx.step); not implicit, discrete
_REDUCE_NONE, _REDUCE_NETFORCE = 0, 3  # sensor_intprm[:, 1] of a contact sensor (MJCF reduce=)
_FOUND_FORCE = 3  # sensor_intprm[:, 0]: data="found force" (bits 0 and 1 of mjtConDataField)


def _import():
    """jax and mujoco.mjx (stdout swallowed: ``--json``); starting JAX, one CPU device per core."""
    with contextlib.redirect_stdout(io.StringIO()):
        import jax
        from mujoco import mjx
    if jax.config.jax_num_cpu_devices < 0 and "host_platform_device_count" not in os.environ.get("XLA_FLAGS", ""):
        with contextlib.suppress(RuntimeError):  # JAX's backends are running: too late
            jax.config.update("jax_num_cpu_devices", _cores())
    return jax, mjx


def _cores() -> int:
    """The cores this process may run on (its affinity, as a container's CPU set limits it), else all."""
    with contextlib.suppress(AttributeError, OSError):
        return max(1, len(os.sched_getaffinity(0)))
    return os.cpu_count() or 1


def _shards(jax, nbatch: int):
    """The CPU devices ``nbatch`` worlds are split across, or None (one world: one device). 64 worlds
    on 2 cores, against C's batch in the same minutes: median 1.3-1.7x on one device, 1.0-1.2x on
    two (:func:`_compiled`; 1.8-2.4x when jit partitioned the batch, slower than one device)."""
    devices = jax.devices()
    if nbatch < 2 or len(devices) < 2 or devices[0].platform != "cpu":
        return None
    return devices[:min(len(devices), nbatch)]


def adapt(model: mujoco.MjModel) -> tuple[mujoco.MjModel, tuple, tuple]:
    """A copy of ``model`` that MJX loads, the contact sensors computed here ((address, geom), ...)
    and the accelerometers ((address, ((joint, dof), ...)), ...). MJX refuses ``reduce="netforce"``:
    unreduced, its value is :func:`_net_force`. Where every joint slides, framelinacc is -gravity plus
    the ancestors' qacc (C's exactly); with no sensor left, MJX's sensor stage (44% of a step) is off.
    Euler: where C integrates explicitly (:func:`_c_euler_is_explicit`), so does MJX (mjDSBL_EULERDAMP)."""
    adapted = copy.deepcopy(model)
    replaced, accels, kept = [], [], 0
    slides = bool(np.all(model.jnt_type == mujoco.mjtJoint.mjJNT_SLIDE))
    for sid in range(model.nsensor):
        kind, adr = model.sensor_type[sid], int(model.sensor_adr[sid])
        if kind == mujoco.mjtSensor.mjSENS_CONTACT and model.sensor_intprm[sid, 1] == _REDUCE_NETFORCE:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SENSOR, sid)
            if (model.sensor_intprm[sid, 0] != _FOUND_FORCE or model.sensor_objtype[sid] != mujoco.mjtObj.mjOBJ_GEOM
                    or model.sensor_reftype[sid] != mujoco.mjtObj.mjOBJ_UNKNOWN):
                raise QcError(f"engine 'mjx': contact sensor {name!r} is adapted only as data=\"found force\" on geom1")
            adapted.sensor_intprm[sid, 1] = _REDUCE_NONE
            replaced.append((adr, int(model.sensor_objid[sid])))
        elif (kind == mujoco.mjtSensor.mjSENS_FRAMELINACC and slides and model.sensor_cutoff[sid] == 0
              and model.sensor_reftype[sid] == mujoco.mjtObj.mjOBJ_UNKNOWN and int(model.sensor_objtype[sid]) in _FRAMES):
            body = _FRAMES[int(model.sensor_objtype[sid])](model, model.sensor_objid[sid])
            accels.append((adr, _ancestor_dofs(model, body)))
        else:
            kept += 1
    if not kept:
        adapted.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR
    if model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER and _c_euler_is_explicit(model):
        adapted.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_EULERDAMP
    return adapted, tuple(replaced), tuple(accels) if not kept else ()


def _c_euler_is_explicit(model: mujoco.MjModel) -> bool:
    """Whether MuJoCo C's mj_Euler advances with the solver's qacc as it is: no dof damping, no
    damping polynomial, no joint actuator (engine_forward.c, mj_EulerSkip). MJX's euler has no such
    test: it always refactors M + h diag(dof_damping) (M itself here) and solves for qacc again,
    the same qacc up to round-off at the cost of a Cholesky and two triangular solves a step."""
    return not (np.any(model.dof_damping > 0) or np.any(model.dof_dampingpoly != 0)
                or np.any(model.jnt_actuatorid != -1))


_FRAMES = {int(mujoco.mjtObj.mjOBJ_BODY): lambda m, i: i, int(mujoco.mjtObj.mjOBJ_XBODY): lambda m, i: i,
           int(mujoco.mjtObj.mjOBJ_SITE): lambda m, i: m.site_bodyid[i],
           int(mujoco.mjtObj.mjOBJ_GEOM): lambda m, i: m.geom_bodyid[i]}  # sensor_objtype -> its body


def _ancestor_dofs(model: mujoco.MjModel, body: int) -> tuple:
    dofs = []
    while body > 0:
        dofs += [(j, int(model.jnt_dofadr[j])) for j in range(model.body_jntadr[body],
                                                               model.body_jntadr[body] + model.body_jntnum[body])]
        body = model.body_parentid[body]
    return tuple(dofs)


@dataclass(frozen=True)
class Mjx:
    name: str = "mjx"
    precisions: tuple = ("float64", "float32")  # the first is the default
    requires: str = "jax and mujoco-mjx"

    def version(self) -> str:
        return importlib.metadata.version("mujoco-mjx")

    def device(self) -> str:
        d = _import()[0].devices()[0]
        return f"{d.platform} ({d.device_kind})"

    def available(self) -> bool:
        return library.installed("jax", "mujoco.mjx")

    def run_batch(self, runs: Sequence[engine.EngineRun], *, precision: str = "float64",
                  nthread: int | None = None) -> list[engine.EngineResult]:
        arguments.name("precision for engine 'mjx'", precision, self.precisions)
        prepared = engine.prepare_all(runs)
        for p in prepared:
            arguments.name("integrator for engine 'mjx'", p.run.built.integrator, INTEGRATORS)
        return engine.run_grouped(prepared, lambda group: _run_group(group, precision))


def _run_group(group: list[engine.Prepared], precision: str) -> list[engine.EngineResult]:
    jax, mjx = _import()
    model = group[0].run.built.model
    nq, nv = model.nq, model.nv
    if mujoco.mj_stateSize(model, engine.STATE) != 1 + nq + nv + model.na:
        raise QcError("engine 'mjx': models with history or plugin state are not supported")
    adapted, contacts, accels = adapt(model)
    spec = group[0].spec
    layout = (model.nu, nv if spec & engine.QFRC else 0, 3 if spec & engine.MOCAP else 0, contacts, accels)
    with jax.enable_x64(precision == "float64"):
        import jax.numpy as jp

        dtype = jp.float64 if precision == "float64" else jp.float32
        m = mjx.put_model(adapted)
        d0, devices = mjx.make_data(m), _shards(jax, len(group))
        worlds = group + group[-1:] * (-len(group) % len(devices) if devices else 0)  # equal shards
        s0 = np.stack([p.state0 for p in worlds])
        batch = [jp.asarray(a, dtype) for a in (s0[:, 1:1 + nq], s0[:, 1 + nq:1 + nq + nv], s0[:, 0],
                                                 np.stack([p.control for p in worlds]))]
        mesh = None
        if devices:
            from jax.sharding import Mesh, NamedSharding, PartitionSpec

            mesh = Mesh(np.array(devices), ("world",))
            m, d0 = jax.device_put((m, d0), NamedSharding(mesh, PartitionSpec()))
            batch = jax.device_put(batch, NamedSharding(mesh, PartitionSpec("world")))
        args = (m, d0, *batch)
        compiled = _compiled(jax, args, layout, mesh)
        start = time.perf_counter()
        out, last = jax.block_until_ready(compiled(*args))
        wall = (time.perf_counter() - start) / len(group)
    t, qpos, qvel, act, qacc, sensors, last = (np.asarray(a, dtype=float) for a in (*out, last))
    return [engine.result(p, np.concatenate([t[j][:, None], qpos[j], qvel[j], act[j]], axis=1),
                          np.vstack([sensors[j], last[j][None]]),
                          engine.bad_values(qpos[j], qvel[j], qacc[j]), wall) for j, p in enumerate(group)]


_TRACING = threading.Lock()  # the line search's loop is swapped while one function is traced


@contextlib.contextmanager
def _linesearch_while_loop():
    """While tracing, MJX's line search (solver._linesearch) as a ``lax.while_loop`` bounded by
    ls_iterations instead of its ``lax.scan`` of ls_iterations ``lax.cond`` (written so for
    reverse-mode autodiff, not used here): the same iterates, the same stopping test, so the
    same results to the bit; only the iterations after convergence are no longer run. Under
    ``jax.vmap`` a ``lax.cond`` is a select that runs its body for every world, so the scan cost
    all ls_iterations (50) line-search steps a solver iteration; the loop runs until the last
    world's line search stops. Left as it is where MJX has no such function."""
    jax = _import()[0]
    from mujoco.mjx._src import solver

    original = getattr(solver, "_while_loop_scan", None)

    def while_loop(cond_fun, body_fun, init_val, max_iter):
        def cond(carry):
            val, i = carry
            return (i < max_iter) & cond_fun(val)

        def body(carry):
            val, i = carry
            return body_fun(val), i + 1

        return jax.lax.while_loop(cond, body, (init_val, 0))[0]

    with _TRACING:
        if original is not None:
            solver._while_loop_scan = while_loop
        try:
            yield
        finally:
            if original is not None:
                solver._while_loop_scan = original


_CACHE: dict = {}  # (pytree structure, shapes and dtypes, layout) -> compiled function
_CACHE_SIZE = 8  # distinct layouts kept per process (a compile is 15-70 s; an entry some MB)


def _compiled(jax, args, layout, mesh=None):
    """``_simulate`` compiled for ``args``; with a ``mesh``, one independent program per device on
    its share of the worlds (``shard_map``). Partitioned by ``jit`` instead, every iteration of the
    vmapped solver's and line search's while loops ended in an all-reduce of the stopping test
    across devices: the devices waited on each other thousands of times a step (and on a loaded
    machine on a descheduled thread); each shard now stops when its own worlds have converged.
    The same results to the bit: a vmapped while loop keeps a converged world's carry as it is."""
    leaves, tree = jax.tree_util.tree_flatten(args)
    devices = None if mesh is None else tuple(d.id for d in mesh.devices.flat)
    key = (tree, tuple((x.shape, str(x.dtype)) for x in leaves), layout, devices)
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        fn = functools.partial(_simulate, layout=layout)
        if mesh is not None:
            from jax.sharding import PartitionSpec as P

            # check_vma off: MJX's scan carries mix the replicated model's values with the worlds'
            # (a type error under the check); every output is per world, split as the inputs are.
            fn = jax.shard_map(fn, mesh=mesh, in_specs=(P(), P()) + (P("world"),) * 4, out_specs=P("world"),
                               check_vma=False)
        with _linesearch_while_loop():
            lowered = jax.jit(fn).lower(*args)
        _CACHE[key] = lowered.compile()
    return _CACHE[key]


def _simulate(m, d0, qpos, qvel, time0, rows, *, layout):
    """Traced, of qpos (nbatch x nq), qvel, time (nbatch,), rows (nbatch x N+1 x ncontrol): time,
    qpos, qvel, act after each step, qacc and sensors at each step's start; the sensors at t_N.
    Under shard_map ``nbatch`` is one device's share of the worlds."""
    jax, mjx = _import()
    import jax.numpy as jp

    nu, nqfrc, nmocap, contacts, accels = layout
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
        for adr, dofs in accels:  # adapt: the sensor stage is off, these are exact from qacc
            acc = -m.opt.gravity.astype(d.qpos.dtype)
            for joint, dof in dofs:
                acc = acc + d.xaxis[joint] * d.qacc[dof]
            sensors = sensors.at[adr:adr + 3].set(acc)
        for adr, geom in contacts:
            sensors = sensors.at[adr:adr + 4].set(_net_force(jp, mjx, m, d, geom))
        return sensors

    def step(d, row):
        d = mjx.forward(m, with_inputs(d, row))
        qacc, sensors = d.qacc, observed(d)
        d = integrate(m, d)
        return d, (d.time, d.qpos, d.qvel, d.act, qacc, sensors)

    def one(q, v, t, inputs):
        d = mjx.forward(m, d0.replace(qpos=q, qvel=v, time=t))  # fixes the carry's dtypes
        d, out = jax.lax.scan(step, d, inputs[:-1])
        return out, observed(mjx.forward(m, with_inputs(d, inputs[-1])))

    if qpos.shape[0] == 1:  # one world (or a shard of one) unbatched: vmap's batched solver loop was 5x slower
        # on a CPU; round-off apart from the same world in a vmap (1.4e-14 m measured)
        return jax.tree_util.tree_map(lambda y: y[None], one(qpos[0], qvel[0], time0[0], rows[0]))
    return jax.vmap(one)(qpos, qvel, time0, rows)


def _net_force(jp, mjx, m, d, geom: int):
    """(4,) [found, fx, fy, fz] of a netforce contact sensor on ``geom`` [N, world frame]."""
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
