"""MuJoCo Warp (``mujoco_warp``) as an engine under test: float32, on the first CUDA GPU, else the
CPU; the compiled MjModel with one flag cleared (:func:`adapt`; models/ENGINES.md). Per step the
controls copied in, then ``mjw.step`` (sensors at its start); one extra forward at t_N. Runs of
one compiled model, control layout and step count are one batch's worlds. On CPU it is
launch-bound (~63 s of kernel compilation once, then 54 ms per step whatever the batch).
"""

from __future__ import annotations

import copy
import importlib.metadata
import time
from dataclasses import dataclass
from typing import Sequence

import mujoco
import numpy as np

from qc_mujoco import arguments
from qc_mujoco.errors import QcError
from qc_mujoco.sim import engine, library


def _import():
    import mujoco_warp as mjw
    import warp as wp

    wp.config.log_level = wp.LOG_WARNING  # its module-load lines on stdout would corrupt --json
    return wp, mjw


def adapt(model: mujoco.MjModel) -> mujoco.MjModel:
    """A copy of ``model`` without ``<flag autoreset="disable"/>``, which MuJoCo Warp refuses."""
    adapted = copy.deepcopy(model)
    adapted.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    return adapted


@dataclass(frozen=True)
class Warp:
    name: str = "warp"
    precisions: tuple = ("float32",)
    requires: str = "mujoco-warp and warp-lang"

    def version(self) -> str:
        return importlib.metadata.version("mujoco-warp")

    def device(self) -> str:
        d = _import()[0].get_device()
        return f"{d.alias} ({d.name})" if d.is_cuda else "cpu"

    def available(self) -> bool:
        return library.installed("warp", "mujoco_warp")

    def run_batch(self, runs: Sequence[engine.EngineRun], *, precision: str = "float32",
                  nthread: int | None = None) -> list[engine.EngineResult]:
        arguments.name("precision for engine 'warp'", precision, self.precisions)
        return engine.run_grouped(engine.prepare_all(runs), _run_group)


def _run_group(group: list[engine.Prepared]) -> list[engine.EngineResult]:
    wp, mjw = _import()
    adapted = adapt(group[0].run.built.model)
    nq, nv, nu, nstep = adapted.nq, adapted.nv, adapted.nu, group[0].control.shape[0] - 1
    if mujoco.mj_stateSize(adapted, engine.STATE) != 1 + nq + nv + adapted.na:
        raise QcError("engine 'warp': models with history or plugin state are not supported")
    m = mjw.put_model(adapted)
    d = mjw.put_data(adapted, mujoco.MjData(adapted), nworld=len(group))
    rows = np.stack([p.control for p in group], axis=1)  # (N+1) x nworld x ncontrol, mjtState order
    inputs = [(d.ctrl, wp.array(rows[..., :nu], dtype=float))]
    if group[0].spec & engine.QFRC:
        inputs.append((d.qfrc_applied, wp.array(rows[..., nu:nu + nv], dtype=float)))
    if group[0].spec & engine.MOCAP:
        inputs.append((d.mocap_pos, wp.array(rows[..., None, -3:], dtype=wp.vec3)))
    names = ("time", "qpos", "qvel", "qacc") + (("act",) if adapted.na else ())
    kept = {name: wp.zeros((nstep, *getattr(d, name).shape), dtype=float) for name in names}
    sensors = wp.zeros((nstep + 1, *d.sensordata.shape), dtype=float)
    start = time.perf_counter()
    mjw.set_state(m, d, wp.array(np.stack([p.state0 for p in group]), dtype=float), int(engine.STATE))
    for k in range(nstep + 1):
        for target, values in inputs:
            wp.copy(target, values[k])
        (mjw.step if k < nstep else mjw.forward)(m, d)  # sensors at the step's start, then the integrator
        wp.copy(sensors[k], d.sensordata)
        for name, values in kept.items():
            if k < nstep:
                wp.copy(values[k], getattr(d, name))
    wp.synchronize()
    wall = (time.perf_counter() - start) / len(group)
    kept = {name: np.asarray(values.numpy(), dtype=float) for name, values in kept.items()}
    kept.setdefault("act", np.zeros((nstep, len(group), 0)))
    sensors = np.asarray(sensors.numpy(), dtype=float)
    return [engine.result(p, np.concatenate([kept["time"][:, j, None], kept["qpos"][:, j], kept["qvel"][:, j],
                                             kept["act"][:, j]], axis=1), sensors[:, j],
                          engine.bad_values(kept["qpos"][:, j], kept["qvel"][:, j], kept["qacc"][:, j]), wall)
            for j, p in enumerate(group)]


ENGINE = Warp()
