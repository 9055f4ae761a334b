"""Modes of MuJoCo's linearisation: its one-step transition matrix (``mjd_transitionFD``,
or centred differences of ``mj_step`` for the integrators it refuses) of the kinematic
model at rest, as continuous-time modes, against ``linear_ref.modes``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

import linear_ref
from linear_ref import PRESETS
from qc_mujoco.sim import model
from qc_mujoco.errors import QcError
from qc_mujoco.analyses.validation.config import INTEGRATORS, Config
from qc_mujoco.analyses.validation.runs import COST_LINEARISATION, no_progress

FD_EPS = 1e-6  # state perturbation of the finite-difference linearisation [m, m/s]
# Relative mode errors below this count as converged: the finite differences resolve the
# eigenvalues to ~2e-7 at 0.01 ms (round-off 1e-16 / FD_EPS on entries of size dt lambda).
MODE_NOISE = 1e-6
METHOD_FD = "mjd_transitionFD"
METHOD_STEPS = "mj_step differences"


def _at_rest(built: model.BuiltModel) -> mujoco.MjData:
    data = mujoco.MjData(built.model)
    data.qpos[:] = built.qpos_eq
    data.qvel[:] = 0.0
    mujoco.mj_forward(built.model, data)
    return data


def transition_fd(built: model.BuiltModel, *, eps: float = FD_EPS) -> np.ndarray:
    """MuJoCo's one-step transition matrix A (2nv x 2nv) at the static equilibrium, from
    ``mjd_transitionFD`` (centred differences). Raises mujoco.FatalError for RK4, which it
    does not support."""
    m = built.model
    if m.na:
        raise QcError(f"the linearisation expects a model without actuator activations, got na = {m.na}")
    a = np.zeros((2 * m.nv, 2 * m.nv))
    mujoco.mjd_transitionFD(m, _at_rest(built), eps, True, a, None, None, None)
    return a


def transition_by_steps(built: model.BuiltModel, *, eps: float = FD_EPS) -> np.ndarray:
    """The same matrix as :func:`transition_fd`, by centred differences of ``mj_step``
    itself (what mjd_transitionFD does, written out): works for every integrator, RK4
    included. Columns: perturbations of the tangent position (nv) then of the velocity (nv)."""
    m = built.model
    nv = m.nv
    data = _at_rest(built)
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
    for col in range(2 * nv):
        dx = np.zeros(2 * nv)
        dx[col] = eps
        qp, vp = step(dx)
        qm, vm = step(-dx)
        mujoco.mj_differentiatePos(m, dq, 1.0, qm, qp)  # qp - qm in tangent space
        a[:nv, col] = dq / (2 * eps)
        a[nv:, col] = (vp - vm) / (2 * eps)
    return a


def vertical_block(built: model.BuiltModel, a: np.ndarray) -> np.ndarray:
    """The 6 x 6 block of a (2nv x 2nv) transition matrix on (seat, body, wheel)
    displacement then velocity: the carriage's x DOF (no stiffness) dropped."""
    dofs = [built.joint_dof(f"{m}_z") for m in model.MASSES]
    keep = dofs + [built.model.nv + d for d in dofs]
    return a[np.ix_(keep, keep)]


def modes_of_transition(a: np.ndarray, timestep: float, params) -> linear_ref.Modes:
    """Continuous-time modes of a 6 x 6 one-step transition matrix over ``timestep`` [s]:
    log(eig) / timestep."""
    eigenvalues, eigenvectors = np.linalg.eig(a)
    return linear_ref.modes_from_eigenvalues(np.log(eigenvalues.astype(complex)) / timestep, eigenvectors,
                                             spring_rates=(params.k_seat, params.k_susp, params.k_tyre))


@dataclass(frozen=True)
class ModeRow:
    """One linearisation: a vehicle, an integrator, a timestep [s]; per mode, in the
    reference's order (labels): frequencies [Hz] and damping ratios [-], MuJoCo's and the
    reference's. method: METHOD_FD or METHOD_STEPS."""

    vehicle: str
    integrator: str
    timestep: float
    method: str
    labels: tuple
    freqs_hz: np.ndarray
    reference_freqs_hz: np.ndarray
    damping: np.ndarray
    reference_damping: np.ndarray

    @property
    def freq_rel_error(self) -> np.ndarray:
        """(modes,) signed relative frequency error [-]."""
        return self.freqs_hz / self.reference_freqs_hz - 1.0

    @property
    def damping_rel_error(self) -> np.ndarray:
        """(modes,) signed relative damping-ratio error [-]."""
        return self.damping / self.reference_damping - 1.0


@dataclass(frozen=True)
class ModeTable:
    """rows: every (vehicle, integrator, timestep). excluded: integrator -> why
    mjd_transitionFD cannot linearise it (its rows then come from mj_step differences and
    are shown, not graded). reference: vehicle -> linear_ref.Modes."""

    rows: tuple
    excluded: dict
    reference: dict

    def rows_of(self, vehicle: str, integrator: str) -> dict:
        """timestep [s] -> ModeRow of ``vehicle`` and ``integrator``."""
        return {r.timestep: r for r in self.rows if r.vehicle == vehicle and r.integrator == integrator}


def linearised_modes(built: model.BuiltModel) -> tuple[linear_ref.Modes, str, str]:
    """Modes of MuJoCo's linearisation of ``built``, the method used (mjd_transitionFD, or
    differences of mj_step where it refuses the integrator) and, then, its refusal."""
    refusal = ""
    try:
        a, method = transition_fd(built), METHOD_FD
    except mujoco.FatalError as exc:
        a, method, refusal = transition_by_steps(built), METHOD_STEPS, str(exc).strip()
    return modes_of_transition(vertical_block(built, a), built.timestep, built.params), method, refusal


def mode_table(config: Config, *, progress=no_progress) -> ModeTable:
    """Linearise every integrator at every config.mode_timesteps for config.vehicles."""
    rows, excluded, reference = [], {}, {}
    for vehicle in config.vehicles:
        params = PRESETS[vehicle]
        ref = linear_ref.modes(params)
        reference[vehicle] = ref
        for integ in INTEGRATORS:
            for dt in config.mode_timesteps:
                built = model.build(vehicle, params, kinematic=True, integrator=integ, timestep=dt)
                found, method, refusal = linearised_modes(built)
                if refusal:
                    excluded[integ] = refusal
                order = _match(found.labels, ref.labels)
                rows.append(ModeRow(vehicle, integ, float(dt), method, ref.labels,
                                    found.freqs_hz[order], ref.freqs_hz, found.damping_ratios[order],
                                    ref.damping_ratios))
            progress(f"modes {vehicle} {integ}", COST_LINEARISATION * len(config.mode_timesteps))
    return ModeTable(tuple(rows), excluded, reference)


def _match(labels: tuple, reference_labels: tuple) -> list[int]:
    """Indices putting ``labels`` in the order of ``reference_labels``; by frequency rank
    when the two label sets differ."""
    if sorted(labels) == sorted(reference_labels):
        return [labels.index(name) for name in reference_labels]
    return list(range(len(reference_labels)))


def modes_work(config: Config) -> int:
    """Progress units of :func:`mode_table`."""
    return len(config.vehicles) * len(INTEGRATORS) * COST_LINEARISATION * len(config.mode_timesteps)
