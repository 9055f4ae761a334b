"""MuJoCo's own linearisation of a built model at rest: its one-step transition matrix
(``mjd_transitionFD``, or centred differences of ``mj_step`` where it refuses the integrator)
and the continuous-time modes it implies, for comparison with ``linear_ref.modes``."""

from __future__ import annotations

import mujoco
import numpy as np

import linear_ref
from qc_mujoco.sim import model

__all__ = ["FD_EPS", "METHOD_FD", "METHOD_STEPS", "linearised_modes", "transition_by_steps", "transition_fd"]

FD_EPS = 1e-6  # state perturbation of the finite-difference linearisation [m, m/s]
METHOD_FD = "mjd_transitionFD"
METHOD_STEPS = "mj_step differences"


def _at_rest(built: model.BuiltModel) -> mujoco.MjData:
    data = mujoco.MjData(built.model)
    data.qpos[:] = built.qpos_eq
    data.qvel[:] = 0.0
    mujoco.mj_forward(built.model, data)
    return data


def transition_fd(built: model.BuiltModel, *, eps: float = FD_EPS) -> np.ndarray:
    """The one-step transition matrix (2nv x 2nv) at rest by ``mjd_transitionFD``; FatalError for RK4."""
    m = built.model
    a = np.zeros((2 * m.nv, 2 * m.nv))
    mujoco.mjd_transitionFD(m, _at_rest(built), eps, True, a, None, None, None)
    return a


def transition_by_steps(built: model.BuiltModel, *, eps: float = FD_EPS) -> np.ndarray:
    """:func:`transition_fd`'s matrix by centred differences of ``mj_step``, for every integrator."""
    m, nv, data = built.model, built.model.nv, _at_rest(built)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    saved = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, data, saved, spec)

    def step(dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mujoco.mj_setState(m, data, saved, spec)
        qpos = data.qpos.copy()
        mujoco.mj_integratePos(m, qpos, dx[:nv], 1.0)
        data.qpos[:] = qpos
        data.qvel[:] += dx[nv:]
        mujoco.mj_step(m, data)
        return data.qpos.copy(), data.qvel.copy()

    a = np.zeros((2 * nv, 2 * nv))
    dq = np.zeros(nv)
    for col, dx in enumerate(eps * np.eye(2 * nv)):
        qp, vp = step(dx)
        qm, vm = step(-dx)
        mujoco.mj_differentiatePos(m, dq, 1.0, qm, qp)  # qp - qm in tangent space
        a[:nv, col] = dq / (2 * eps)
        a[nv:, col] = (vp - vm) / (2 * eps)
    return a


def linearised_modes(built: model.BuiltModel) -> tuple[linear_ref.Modes, str, str]:
    """Modes, log(eig) / timestep [1/s], of the transition on (seat, body, wheel); method; refusal or ''."""
    refusal = ""
    try:
        a, method = transition_fd(built), METHOD_FD
    except mujoco.FatalError as exc:
        a, method, refusal = transition_by_steps(built), METHOD_STEPS, str(exc).strip()
    dofs = [built.joint_dof(f"{m}_z") for m in model.MASSES]
    keep = dofs + [built.model.nv + d for d in dofs]
    eigenvalues, eigenvectors = np.linalg.eig(a[np.ix_(keep, keep)])
    rates, p = np.log(eigenvalues.astype(complex)) / built.timestep, built.params
    springs = (p.k_seat, p.k_susp, p.k_tyre)
    return linear_ref.modes_from_eigenvalues(rates, eigenvectors, spring_rates=springs), method, refusal
