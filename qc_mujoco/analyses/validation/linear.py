"""MuJoCo's linear dynamics against linear_ref: the modes of its linearisation
(qc_mujoco.sim.linearise) of the kinematic model at rest, at every integrator and timestep,
against ``linear_ref.modes``; and the frequency response measured from the engine: transfer
functions estimated from an engine run on a periodic multisine road (Welch cross-spectra),
against the analytic ones."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import linear_ref
from linear_ref import PRESETS
from qc_mujoco.sim import engine, model
from qc_mujoco.sim.linearise import linearised_modes
from qc_mujoco.scenario import scenarios
from qc_mujoco.errors import QcError
from qc_mujoco.analyses.validation.config import (COST_LINEARISATION, INTEGRATORS, Config, RunLog, run_batch,
                                                   steps)

# Relative mode errors below this count as converged: the finite differences resolve the
# eigenvalues to ~2e-7 at 0.01 ms (round-off 1e-16 / FD_EPS on entries of size dt lambda).
MODE_NOISE = 1e-6
BODE_OUTPUTS = {"seat_disp": "m/m", "body_disp": "m/m", "wheel_disp": "m/m", "seat_acc": "(m/s^2)/m"}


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
    return len(config.vehicles) * len(INTEGRATORS) * COST_LINEARISATION * len(config.mode_timesteps)


def multisine(*, period_s: float, periods: int, timestep: float, band_hz: tuple, rms_m: float,
              seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Equal amplitude on every DFT line of the period inside band_hz, random phases, periods + 1
    periods long (the first for the transient): t (N,) [s], road (N,) [m] of RMS rms_m, lines (L,) [Hz]."""
    n_period = steps(period_s, timestep)
    if abs(n_period * timestep - period_s) > 1e-9 * period_s:
        raise QcError(f"the multisine period {period_s} s must be a whole number of {timestep} s steps")
    freqs = np.arange(1, n_period // 2) / period_s
    lines = freqs[(freqs >= band_hz[0] - 1e-9) & (freqs <= band_hz[1] + 1e-9)]
    phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, lines.size)
    t = np.arange(n_period * (periods + 1) + 1) * timestep
    road = np.zeros_like(t)
    for f, phi in zip(lines, phases):  # line by line: the summation order of the published numbers
        road += np.cos(2.0 * np.pi * f * t + phi)
    return t, road * (rms_m / np.std(road[:n_period])), lines


@dataclass(frozen=True)
class TransferEstimate:
    """On the Welch grid freqs_hz (F,) [Hz], per output name: H = Pxy / Pxx (F,) complex
    [output unit per input unit] and the coherence (F,) [-]."""

    freqs_hz: np.ndarray
    H: dict
    coherence: dict


def estimate_transfer(u: np.ndarray, outputs: dict, *, fs: float, nperseg: int) -> TransferEstimate:
    """Welch estimate from u (N,) to each output (N,), sampled at fs [Hz], for an input periodic in
    nperseg samples: a rectangular window over whole periods, no overlap, has no leakage, so the
    estimate is exact at the excited lines. Means kept: the road has none."""
    from scipy import signal  # ~1 s to import: not for a report read back from the cache

    kw = dict(fs=fs, window="boxcar", nperseg=nperseg, noverlap=0, detrend=False)
    freqs, pxx = signal.welch(u, **kw)
    h, coh = {}, {}
    for name, y in outputs.items():
        _, pxy = signal.csd(u, y, **kw)
        with np.errstate(divide="ignore", invalid="ignore"):  # 0 / 0 on lines without excitation
            h[name] = pxy / pxx
            _, coh[name] = signal.coherence(u, y, **kw)
    return TransferEstimate(freqs, h, coh)


@dataclass(frozen=True)
class Transfer:
    """One car's transfer to one of BODE_OUTPUTS on FrequencyCheck.freqs_hz (F,): the engine's
    estimate and the analytic reference (complex), the coherence [-], and error_db 20 log10
    |estimate / reference| [dB] (nan where not coherent)."""

    vehicle: str
    output: str
    estimate: np.ndarray
    reference: np.ndarray
    coherence: np.ndarray
    error_db: np.ndarray

    @property
    def max_error_db(self) -> float:
        return float(np.nanmax(np.abs(self.error_db))) if np.any(np.isfinite(self.error_db)) else float("nan")


@dataclass(frozen=True)
class FrequencyCheck:
    """Engine against analytic transfer functions from road displacement on freqs_hz (F,), the
    Welch grid inside band_hz [Hz]: a Transfer per car and output, the largest |error_db| and
    where (nan if nothing is coherent), and hold_db (F,) 20 log10 sinc(f dt) [dB], what the
    road's zero-order hold alone accounts for (the analytic side sees it smooth)."""

    freqs_hz: np.ndarray
    transfers: tuple
    max_error_db: float
    max_error_vehicle: str
    max_error_output: str
    max_error_freq_hz: float
    hold_db: np.ndarray
    band_hz: tuple
    coherence_min: float
    integrator: str
    timestep: float
    lines: int
    period_s: float
    periods: int

    @property
    def vehicles(self) -> tuple:
        return tuple(dict.fromkeys(tr.vehicle for tr in self.transfers))

    def transfer(self, vehicle: str, output: str) -> Transfer:
        return next(tr for tr in self.transfers if (tr.vehicle, tr.output) == (vehicle, output))


def frequency_response(config: Config, *, log: RunLog | None = None) -> FrequencyCheck:
    """One engine run per car on config's kinematic multisine road, against the analytic response."""
    log = RunLog() if log is None else log
    dt = config.fr_timestep
    t, road, lines = multisine(period_s=config.fr_period_s, periods=config.fr_periods, timestep=dt,
                               band_hz=config.fr_band_hz, rms_m=config.fr_rms_m)
    inputs = scenarios.Inputs(t=t, road=road, forces={}, x=np.full(t.size, np.nan))
    runs = [engine.EngineRun(model.build(v, kinematic=True, integrator=config.fr_integrator, timestep=dt), inputs)
            for v in config.vehicles]
    results = run_batch(runs, [f"frequency response {v}" for v in config.vehicles], log)
    n_period = steps(config.fr_period_s, dt)
    lo, hi = config.fr_band_hz
    transfers, freqs = [], None
    for vehicle, res in zip(config.vehicles, results):
        if res is None:
            raise QcError(f"the frequency-response run of {vehicle} diverged at {dt:g} s")
        # Steady state: drop the first period (transient) and t_N, leaving whole periods.
        seg = slice(n_period, n_period * (config.fr_periods + 1))
        tf = estimate_transfer(road[seg], {n: res.channels[n][seg] for n in BODE_OUTPUTS}, fs=1.0 / dt,
                               nperseg=n_period)
        band = (tf.freqs_hz >= lo - 1e-9) & (tf.freqs_hz <= hi + 1e-9)
        freqs = tf.freqs_hz[band]
        analytic = linear_ref.frequency_response(PRESETS[vehicle], freqs, input="road_disp")
        for name in BODE_OUTPUTS:
            h, c = tf.H[name][band], tf.coherence[name][band]
            e = 20.0 * np.log10(np.abs(h) / np.abs(analytic[name]))
            transfers.append(Transfer(vehicle, name, h, analytic[name], c,
                                      np.where(c > config.fr_coherence_min, e, np.nan)))
    coherent = [tr for tr in transfers if np.any(np.isfinite(tr.error_db))]
    top = max(reversed(coherent), key=lambda tr: tr.max_error_db, default=None)  # ties: the last
    worst_at = (float("nan"), "", "", float("nan")) if top is None else (
        top.max_error_db, top.vehicle, top.output, float(freqs[int(np.nanargmax(np.abs(top.error_db)))]))
    return FrequencyCheck(freqs, tuple(transfers), *worst_at,
                          20.0 * np.log10(np.sinc(freqs * dt)), tuple(config.fr_band_hz), config.fr_coherence_min,
                          config.fr_integrator, dt, int(lines.size), config.fr_period_s, config.fr_periods)


def frequency_work(config: Config) -> int:
    return len(config.vehicles) * steps(config.fr_period_s * (config.fr_periods + 1), config.fr_timestep)
