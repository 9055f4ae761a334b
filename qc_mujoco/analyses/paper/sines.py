"""MuJoCo's own Bode points: kinematic sine runs fitted over whole periods, beside their runs'
references."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.bode import BODE_OUTPUT
from qc_mujoco.analyses.paper.config import FULL, PaperConfig
from qc_mujoco.fileio.jsonable import json_field

SINE_SETTLE_S = 3.0  # the slowest mode (body, ~2 Hz, zeta ~0.3) decays e^-11 in 3 s
MIN_PERIODS = 4  # fitted over at least this many whole periods ...
MIN_FIT_S = 2.0  # ... and at least this long [s]


@dataclass(frozen=True)
class SineGains:
    """One car's gains of BODE_OUTPUT per road displacement from kinematic sine runs.

    freqs_hz (F,) [Hz]; engine, reference: complex (F,) [m/m], MuJoCo's and its run
    reference's; dev_db [dB], dev_deg [deg]: the largest |MuJoCo - reference| in magnitude
    and phase. In JSON: freqs_hz and the engine's real and imaginary parts.
    """

    freqs_hz: np.ndarray
    engine: np.ndarray = json_field(omit=True)
    reference: np.ndarray = json_field(omit=True)
    dev_db: float = json_field(omit=True)
    dev_deg: float = json_field(omit=True)

    JSON_EXTRA = ("engine_re", "engine_im")

    @property
    def engine_re(self) -> np.ndarray:
        return self.engine.real

    @property
    def engine_im(self) -> np.ndarray:
        return self.engine.imag


def fit_sine(t, y, freq_hz: float) -> complex:
    """Complex amplitude A of y ~ Re(A e^{j 2 pi f t}) + c by least squares (N,) -> A."""
    w = 2.0 * np.pi * freq_hz
    basis = np.column_stack([np.cos(w * t), -np.sin(w * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return complex(a, b)


def sine_gains(config: PaperConfig = FULL) -> dict:
    """vehicle -> SineGains at config.sine_freqs_hz.

    Fitted over whole periods after SINE_SETTLE_S; the mocap road holds each sample for a
    step (zero-order hold), a delay of dt/2 both runs share (-0.36 deg at 20 Hz per 0.1 ms).
    """
    freqs = tuple(config.sine_freqs_hz)
    out = {}
    for vehicle in VEHICLES:
        eng, ref = [], []
        for f in freqs:
            periods = max(MIN_PERIODS, math.ceil(MIN_FIT_S * f))
            scenario = scenarios.make("sine", height=config.sine_height, frequency=f,
                                      duration=SINE_SETTLE_S + periods / f)
            r = runner.run(vehicle, scenario)
            keep = r.t >= r.t[-1] - periods / f
            road = fit_sine(r.t[keep], r.road[keep], f)
            eng.append(fit_sine(r.t[keep], r.engine.channels[BODE_OUTPUT][keep], f) / road)
            ref.append(fit_sine(r.t[keep], r.reference[BODE_OUTPUT][keep], f) / road)
        eng, ref = np.array(eng), np.array(ref)
        ratio = eng / ref
        out[vehicle] = SineGains(freqs_hz=np.array(freqs), engine=eng, reference=ref,
                                 dev_db=float(np.max(np.abs(20.0 * np.log10(np.abs(ratio))))),
                                 dev_deg=float(np.max(np.abs(np.degrees(np.angle(ratio))))))
    return out
