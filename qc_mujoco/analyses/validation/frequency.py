"""Frequency response measured from the engine: transfer functions estimated from an
engine run on a periodic multisine road (Welch cross-spectra), against the analytic ones.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import linear_ref
from linear_ref import PRESETS
from qc_mujoco.sim import engine, model
from qc_mujoco.scenario import scenarios
from qc_mujoco.errors import QcError
from qc_mujoco.analyses.validation.config import Config
from qc_mujoco.analyses.validation.runs import RunLog, run_batch, steps

BODE_OUTPUTS = {"seat_disp": "m/m", "body_disp": "m/m", "wheel_disp": "m/m", "seat_acc": "(m/s^2)/m"}


def multisine(*, period_s: float, periods: int, timestep: float, band_hz: tuple, rms_m: float,
              seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A road with equal amplitude on every DFT line of the period inside band_hz, random
    phases, periodic in period_s; periods + 1 periods long (the first one for the transient).

    Returns t (N,) [s], road (N,) [m] scaled to rms_m, and the excited lines (L,) [Hz].
    """
    n_period = steps(period_s, timestep)
    if abs(n_period * timestep - period_s) > 1e-9 * period_s:
        raise QcError(f"the multisine period {period_s} s must be a whole number of {timestep} s steps")
    freqs = np.arange(1, n_period // 2) / period_s
    lines = freqs[(freqs >= band_hz[0] - 1e-9) & (freqs <= band_hz[1] + 1e-9)]
    phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, lines.size)
    t = np.arange(n_period * (periods + 1) + 1) * timestep
    road = np.zeros_like(t)
    for f, phi in zip(lines, phases):
        road += np.cos(2.0 * np.pi * f * t + phi)
    return t, road * (rms_m / np.std(road[:n_period])), lines


@dataclass(frozen=True)
class TransferEstimate:
    """H = Pxy / Pxx and the coherence, per output, on the Welch grid freqs_hz (F,) [Hz].

    Attributes:
      freqs_hz: (F,) [Hz].
      H: output name -> (F,) complex, in output units per input unit.
      coherence: output name -> (F,) [-].
    """

    freqs_hz: np.ndarray
    H: dict
    coherence: dict


def estimate_transfer(u: np.ndarray, outputs: dict, *, fs: float, nperseg: int, window: str = "boxcar",
                      noverlap: int = 0) -> TransferEstimate:
    """Welch estimate of the transfer functions from u (N,) to each output (N,), sampled
    at fs [Hz].

    Defaults suit a periodic input whose period is nperseg samples: with a rectangular
    window and whole periods per segment there is no leakage, so the estimate is exact at
    the excited lines. Means are kept (detrend=False): the road has none.
    """
    from scipy import signal  # ~1 s to import: not for a report read back from the cache

    kw = dict(fs=fs, window=window, nperseg=nperseg, noverlap=noverlap, detrend=False)
    freqs, pxx = signal.welch(u, **kw)
    h, coh = {}, {}
    for name, y in outputs.items():
        _, pxy = signal.csd(u, y, **kw)
        with np.errstate(divide="ignore", invalid="ignore"):
            h[name] = pxy / pxx
        with np.errstate(divide="ignore", invalid="ignore"):  # 0 / 0 on lines without excitation
            _, coh[name] = signal.coherence(u, y, **kw)
    return TransferEstimate(freqs, h, coh)


@dataclass(frozen=True)
class Transfer:
    """One vehicle's transfer function to one output on FrequencyCheck.freqs_hz (F,).

    Attributes:
      vehicle, output: which (output one of BODE_OUTPUTS, units there per m of road).
      estimate: (F,) complex, from the engine run.
      reference: (F,) complex, analytic (linear_ref.frequency_response).
      coherence: (F,) [-].
      error_db: (F,) 20 log10 |estimate / reference| [dB]; nan where the coherence is
        below the threshold.
    """

    vehicle: str
    output: str
    estimate: np.ndarray
    reference: np.ndarray
    coherence: np.ndarray
    error_db: np.ndarray

    @property
    def max_error_db(self) -> float:
        """Largest |error_db| [dB] (nan when no line is coherent)."""
        return float(np.nanmax(np.abs(self.error_db))) if np.any(np.isfinite(self.error_db)) else float("nan")


@dataclass(frozen=True)
class FrequencyCheck:
    """Engine against analytic transfer functions from road displacement.

    Attributes:
      freqs_hz: (F,) the Welch grid inside band [Hz].
      transfers: a Transfer per vehicle and output (vehicles in the config's order).
      max_error_db: the largest |error_db| over all [dB] (nan if nothing is coherent).
      max_error_vehicle, max_error_output, max_error_freq_hz: where it is [Hz].
      hold_db: (F,) what the road's zero-order hold alone accounts for, 20 log10 sinc(f dt)
        [dB] (the engine sees the road held over each step; the analytic response sees it
        smooth).
      band_hz: (lo, hi) [Hz]; coherence_min: threshold [-].
      integrator, timestep: engine settings [-, s].
      lines: excited lines; period_s: multisine period [s]; periods: periods analysed.
    """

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
        """The vehicles measured, in order."""
        return tuple(dict.fromkeys(tr.vehicle for tr in self.transfers))

    def transfer(self, vehicle: str, output: str) -> Transfer:
        """The Transfer of ``vehicle`` to ``output``."""
        return next(tr for tr in self.transfers if (tr.vehicle, tr.output) == (vehicle, output))

    @property
    def half_step_phase_lag_deg(self) -> float:
        """Phase lag of a half-step delay at the top of the band [deg]: what the road's
        zero-order hold adds to the engine's phase there."""
        return 360.0 * self.band_hz[1] * self.timestep / 2.0

    @property
    def vehicles_coincide_db(self) -> float:
        """Largest difference between the vehicles' error_db curves at one output [dB]
        (0 with one vehicle; nan where nothing is coherent)."""
        worst = 0.0
        for output in BODE_OUTPUTS:
            curves = [self.transfer(v, output).error_db for v in self.vehicles]
            for c in curves[1:]:
                d = np.abs(c - curves[0])
                if np.any(np.isfinite(d)):
                    worst = max(worst, float(np.nanmax(d)))
        return worst


def frequency_response(config: Config, *, log: RunLog | None = None) -> FrequencyCheck:
    """One engine run per vehicle on the kinematic multisine road of config, and the
    transfer functions it gives against the analytic ones."""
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
    transfers = []
    worst, worst_at = 0.0, ("", "", float("nan"))
    freqs = None
    for vehicle, res in zip(config.vehicles, results):
        if res is None:
            raise QcError(f"the frequency-response run of {vehicle} diverged at {dt:g} s")
        # Steady state only: the first period carries the transient; drop t_N so that
        # whole periods remain.
        seg = slice(n_period, n_period * (config.fr_periods + 1))
        tf = estimate_transfer(road[seg], {n: res.channels[n][seg] for n in BODE_OUTPUTS}, fs=1.0 / dt,
                               nperseg=n_period)
        band = (tf.freqs_hz >= lo - 1e-9) & (tf.freqs_hz <= hi + 1e-9)
        freqs = tf.freqs_hz[band]
        analytic = linear_ref.frequency_response(PRESETS[vehicle], freqs, input="road_disp")
        for name in BODE_OUTPUTS:
            h, c = tf.H[name][band], tf.coherence[name][band]
            e = 20.0 * np.log10(np.abs(h) / np.abs(analytic[name]))
            e = np.where(c > config.fr_coherence_min, e, np.nan)
            transfers.append(Transfer(vehicle, name, h, analytic[name], c, e))
            if np.any(np.isfinite(e)):
                k = int(np.nanargmax(np.abs(e)))
                if abs(e[k]) >= worst:
                    worst, worst_at = float(abs(e[k])), (vehicle, name, float(freqs[k]))
    coherent = any(np.any(np.isfinite(tr.error_db)) for tr in transfers)
    return FrequencyCheck(freqs, tuple(transfers), worst if coherent else float("nan"), *worst_at,
                          20.0 * np.log10(np.sinc(freqs * dt)), tuple(config.fr_band_hz), config.fr_coherence_min,
                          config.fr_integrator, dt, int(lines.size), config.fr_period_s, config.fr_periods)


def frequency_work(config: Config) -> int:
    """Progress units of :func:`frequency_response`."""
    return len(config.vehicles) * steps(config.fr_period_s * (config.fr_periods + 1), config.fr_timestep)
