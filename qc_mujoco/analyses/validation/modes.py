"""Modes of MuJoCo's linearisation (qc_mujoco.sim.linearise) of the kinematic model at rest,
at every integrator and timestep, against ``linear_ref.modes``."""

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
    """One linearisation (method: linearise.METHOD_FD or METHOD_STEPS); per mode, in the
    reference's order (labels), MuJoCo's and the reference's frequencies [Hz] and damping ratios [-]."""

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
        return self.freqs_hz / self.reference_freqs_hz - 1.0

    @property
    def damping_rel_error(self) -> np.ndarray:
        return self.damping / self.reference_damping - 1.0


@dataclass(frozen=True)
class ModeTable:
    """rows: every (vehicle, integrator, timestep); excluded: integrator -> why mjd_transitionFD
    refuses it (its rows, from mj_step differences, are not graded); reference: vehicle -> Modes."""

    rows: tuple
    excluded: dict
    reference: dict

    def rows_of(self, vehicle: str, integrator: str) -> dict:
        return {r.timestep: r for r in self.rows if r.vehicle == vehicle and r.integrator == integrator}


def mode_table(config: Config) -> ModeTable:
    """Linearise every integrator at every config.mode_timesteps for config.vehicles."""
    rows, excluded, reference = [], {}, {}
    for vehicle in config.vehicles:
        params = PRESETS[vehicle]
        ref = reference[vehicle] = linear_ref.modes(params)
        for integ in INTEGRATORS:
            for dt in config.mode_timesteps:
                built = model.build(vehicle, params, kinematic=True, integrator=integ, timestep=dt)
                found, method, refusal = linearised_modes(built)
                if refusal:
                    excluded[integ] = refusal
                # by label; by frequency rank where the label sets differ
                same = sorted(found.labels) == sorted(ref.labels)
                order = [found.labels.index(n) for n in ref.labels] if same else list(range(len(ref.labels)))
                rows.append(ModeRow(vehicle, integ, float(dt), method, ref.labels,
                                    found.freqs_hz[order], ref.freqs_hz, found.damping_ratios[order],
                                    ref.damping_ratios))
    return ModeTable(tuple(rows), excluded, reference)


def modes_work(config: Config) -> int:
    """Progress units of :func:`mode_table`."""
    return len(config.vehicles) * len(INTEGRATORS) * COST_LINEARISATION * len(config.mode_timesteps)
