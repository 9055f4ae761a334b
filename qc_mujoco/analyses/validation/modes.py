"""Modes of MuJoCo's linearisation (qc_mujoco.sim.linearise) of the kinematic model at rest,
at every integrator and timestep, against ``linear_ref.modes``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import linear_ref
from linear_ref import PRESETS
from qc_mujoco.sim import model
from qc_mujoco.sim.linearise import linearised_modes
from qc_mujoco.analyses.validation.config import INTEGRATORS, Config
from qc_mujoco.analyses.validation.runs import COST_LINEARISATION

# Relative mode errors below this count as converged: the finite differences resolve the
# eigenvalues to ~2e-7 at 0.01 ms (round-off 1e-16 / FD_EPS on entries of size dt lambda).
MODE_NOISE = 1e-6


@dataclass(frozen=True)
class ModeRow:
    """One linearisation: a vehicle, an integrator, a timestep [s]; per mode, in the
    reference's order (labels): frequencies [Hz] and damping ratios [-], MuJoCo's and the
    reference's. method: qc_mujoco.sim.linearise's METHOD_FD or METHOD_STEPS."""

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


def mode_table(config: Config) -> ModeTable:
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
