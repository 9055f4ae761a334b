"""A terrain run's kinematic twin (error_budget's integration share) without a rollout: its road at
mid-step under the tyre spring is linear in the state x (STATE_NAMES) and the road r: x[k+1] = phi
x[k] + gamma r[k] (A, b: state_space's A and road_disp column; no road velocity reaches the damper):

  RK4           phi = I + hA + (hA)^2/2 + (hA)^3/6 + (hA)^4/24,
                gamma = h (I + hA/2 + (hA)^2/6 + (hA)^3/24) b
  the others    velocities first, then q' = q + h v'; with A = [[0, I], [Aq, Av]]
                (Aq = -M^-1 K, Av = -M^-1 C): (I - h Dv - h^2 Dq) (v' - v) = h (Aq q + (Av + h Dq) v + b r)
    Euler         Dv = Dq = 0: MuJoCo integrates only joint damping implicitly, and these are tendons
    implicit,     Dv = diag(Av), Dq = 0: MuJoCo 4.1 takes the tendon dampers' velocity derivative
    implicitfast  on the dof diagonal only (measured: the full Av is off by 9e-3 in the step)
    discrete      Dv = Av, Dq = Aq: backward Euler in M + hD + h^2 K

Against MuJoCo 4.1's rollout: every integrator, both cars, within 3e-15 m over a 0.15 m range
(checked against mj_step; else, or at a stop, rolled out). Default pothole: ~3 ms, not 0.3-0.8 s.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np

import linear_ref
from linear_ref import STATE_NAMES, QuarterCarParams, forced_recurrence
from qc_mujoco.sim import engine, model
from qc_mujoco.scenario import scenarios

__all__ = ["step_map", "exact_displacements", "twin_run", "mid_step_road"]

_DELTA = 1e-3  # m, m/s: the probe's step in each state; MuJoCo's positions (~1 m) lose 1e-13 over it
_PROBE_TOL = 1e-9  # map against probe, per entry (SI): the probe's round-off is <= 2.2e-13 (measured,
#                    1e-5 to 1e-3 s, both cars); a wrong form is off by >= 1.3e-4 at 0.25 ms (discrete
#                    without its h^2 K v term), ~2e-7 at 10 us (the gap goes as h^2)
_MAX_STATE = 1e10  # MuJoCo's mjMAXVAL: beyond it a rollout flags the state bad (a diverging twin)


def step_map(params: QuarterCarParams, integrator: str, timestep: float) -> tuple[np.ndarray, np.ndarray]:
    """(phi (6 x 6), gamma (6,)) of the module docstring (x in m, m/s; r in m; timestep [s])."""
    ss = linear_ref.state_space(params)
    a, b, h = np.array(ss.A), np.array(ss.B[:, 0]), float(timestep)
    if integrator == "RK4":
        ha, eye = h * a, np.eye(6)
        series = eye + ha / 2 @ (eye + ha / 3 @ (eye + ha / 4))
        return eye + ha @ series, h * series @ b
    aq, av = a[3:, :3], a[3:, 3:]
    dv, dq = {"Euler": (0.0, 0.0), "implicit": (np.diag(np.diag(av)), 0.0),
              "implicitfast": (np.diag(np.diag(av)), 0.0), "discrete": (av, aq)}[integrator]
    kick = np.linalg.solve(np.eye(3) - h * dv - h * h * dq, h * np.column_stack([aq, av + h * dq, b[3:]]))
    vel = np.hstack([np.zeros((3, 3)), np.eye(3), np.zeros((3, 1))]) + kick  # v' of (q, v, r)
    step = np.vstack([np.hstack([np.eye(3), np.zeros((3, 4))]) + h * vel, vel])
    return step[:, :6], step[:, 6]


def mid_step_road(prepared: engine.EngineRun) -> np.ndarray:
    """(N,) the twin's road [m]: the run's road at the middle of each step, held over the step."""
    t = prepared.inputs.t
    return np.interp(t + prepared.built.timestep / 2, t, prepared.inputs.road)


def twin_run(prepared: engine.EngineRun) -> engine.EngineRun:
    """The kinematic twin as a MuJoCo run (the road at mid-step: to second order the continuous one)."""
    built, inputs = prepared.built, prepared.inputs
    twin_model = model.build(built.vehicle, built.params, kinematic=True, integrator=built.integrator,
                             timestep=built.timestep)
    return engine.EngineRun(twin_model, scenarios.Inputs(t=inputs.t, road=mid_step_road(prepared), forces={},
                                                         x=inputs.x))


def exact_displacements(prepared: engine.EngineRun) -> dict | None:
    """The twin's displacements (N,) [m] by name from :func:`step_map`; None where it does not hold."""
    built = prepared.built
    if not _matches_mujoco(built.vehicle, built.params, built.integrator, built.timestep):
        return None
    phi, gamma = step_map(built.params, built.integrator, built.timestep)
    x = forced_recurrence(phi, gamma[:, None], mid_step_road(prepared)[:-1, None], np.zeros(6))
    extension = x[:, 1] - x[:, 2]  # body - wheel: the stops act beyond their clearances
    p = built.params
    if np.any(-extension > p.bump_clearance) or np.any(extension > p.rebound_clearance) \
            or not np.all(np.abs(x) < _MAX_STATE):
        return None
    return {name: x[:, i] for i, name in enumerate(STATE_NAMES[:3])}  # the displacements


@functools.lru_cache(maxsize=256)
def _matches_mujoco(vehicle: str, params: QuarterCarParams, integrator: str, timestep: float) -> bool:
    """Whether :func:`step_map` is MuJoCo's step to _PROBE_TOL (one mj_step per state and input)."""
    built = model.build(vehicle, params, kinematic=True, integrator=integrator, timestep=timestep)
    m, d = built.model, mujoco.MjData(built.model)
    qpos = [built.joint_qpos(f"{n}_z") for n in model.MASSES]
    dofs = [built.joint_dof(f"{n}_z") for n in model.MASSES]

    def step(x, road):
        mujoco.mj_resetData(m, d)  # qpos0 is the kinematic twin's equilibrium, the road at its start
        d.qpos[qpos] += x[:3]
        d.qvel[dofs] = x[3:]
        d.mocap_pos[0, 2] = road
        mujoco.mj_step(m, d)
        return np.concatenate([d.qpos[qpos] - built.qpos_eq[qpos], d.qvel[dofs]])

    rest = step(np.zeros(6), 0.0)
    columns = [step(_DELTA * e, 0.0) for e in np.eye(6)] + [step(np.zeros(6), _DELTA)]
    probe = (np.column_stack(columns) - rest[:, None]) / _DELTA
    phi, gamma = step_map(params, integrator, timestep)
    return bool(np.abs(probe - np.column_stack([phi, gamma])).max() <= _PROBE_TOL)
