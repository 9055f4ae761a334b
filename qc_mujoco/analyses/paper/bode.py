"""The paper's Bode plot (Figure 11) from the exact linear reference and MuJoCo's sine runs, its
ride-comfort bands, and its Bode claims checked with numbers."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from linear_ref import PRESETS, frequency_response
from qc_mujoco.analyses.paper.config import FULL, PaperConfig
from qc_mujoco.fileio.jsonable import json_field
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim.model import VEHICLES

# The paper's ride-comfort bands [Hz]: (name, lower, upper), each [lower, upper).
PAPER_BANDS_HZ = (
    ("comfortable", 1.0, 1.5), ("harsh", 2.0, 5.0), ("abdominal injuries", 5.0, 7.0),
    ("spinal injuries", 7.0, 18.0), ("head and neck", 18.0, math.inf),
)
COMFORT_BAND_HZ = PAPER_BANDS_HZ[0][1:]  # the band its Bode claims are about
NAMED_RANGE_HZ = (PAPER_BANDS_HZ[0][1], PAPER_BANDS_HZ[-1][1])  # the bands with an upper limit: 1-18 Hz
BODE_OUTPUTS = ("seat_disp", "body_disp", "wheel_disp")  # per m of road displacement
BODE_OUTPUT = "seat_disp"  # the testbed's reading of Figure 11: what the driver feels
MAGNITUDE_LIMIT_DB = 10.0  # the paper: "less than 10 dB" in 1-1.5 Hz
PHASE_CROSSOVER_DEG = -180.0  # the paper: "no -180 degree phase crossover" in 1-1.5 Hz
# "Slightly": 1 dB is 12% in amplitude, well inside one ISO 2631-1 Annex C reaction band
# (those step by a factor ~2, 6 dB); the same bound, as a ratio 10^(1/20) = 1.12, reads
# "slightly" for a_w.
SLIGHT_DB = 1.0
SLIGHT_PHASE_DEG = 10.0  # a tenth of the phase swing across one mode (~180 deg) is "slight"
# "Elsewhere" the magnitudes are compared only where both gains are above this: at -20 dB a
# response is a tenth of the road's; beyond ~15 Hz both fall to -30 dB and below, where a
# few dB between two negligible responses say nothing about the ride.
SIGNIFICANT_GAIN_DB = -20.0
SINE_SETTLE_S = 3.0  # the slowest mode (body, ~2 Hz, zeta ~0.3) decays e^-11 in 3 s
MIN_PERIODS = 4  # fitted over at least this many whole periods ...
MIN_FIT_S = 2.0  # ... and at least this long [s]


def paper_band(freq_hz: float) -> str:
    """The paper's band of a frequency [Hz], "below 1 Hz" or "between bands"."""
    for name, lo, hi in PAPER_BANDS_HZ:
        if lo <= freq_hz < hi:
            return name
    return f"below {PAPER_BANDS_HZ[0][1]:g} Hz" if freq_hz < PAPER_BANDS_HZ[0][1] else "between bands"


def band_text(lo: float, hi: float) -> str:
    """In words: "1-1.5 Hz", or "> 18 Hz" when open above."""
    return f"{lo:g}-{hi:g} Hz" if math.isfinite(hi) else f"> {lo:g} Hz"


@dataclass(frozen=True)
class BodeLine:
    """magnitude_db (F,) [dB re 1 m/m], phase_deg (F,) [deg, unwrapped from 0 at DC]."""

    magnitude_db: np.ndarray
    phase_deg: np.ndarray


@dataclass(frozen=True)
class VehicleBode:
    """One car's BodeLine per BODE_OUTPUTS on freqs_hz (F,) [Hz]."""

    freqs_hz: np.ndarray
    seat_disp: BodeLine
    body_disp: BodeLine
    wheel_disp: BodeLine

    def line(self, output: str) -> BodeLine:
        if output not in BODE_OUTPUTS:
            raise ValueError(f"output must be one of {', '.join(BODE_OUTPUTS)}, got {output!r}")
        return getattr(self, output)


def bode(freqs_hz=None) -> dict:
    """vehicle -> VehicleBode of the exact linear reference; default grid 0.1-50 Hz logarithmic plus
    1 mHz steps through the comfort band (fine enough to unwrap: the wheel mode spans ~40 points)."""
    freqs = (np.unique(np.concatenate([np.geomspace(0.1, 50.0, 800), np.linspace(*COMFORT_BAND_HZ, 501)]))
             if freqs_hz is None else np.asarray(freqs_hz, dtype=float))
    responses = {v: frequency_response(PRESETS[v], freqs, input="road_disp") for v in VEHICLES}
    return {v: VehicleBode(freqs, **{n: BodeLine(fr.magnitude_db(n), fr.phase_deg(n)) for n in BODE_OUTPUTS})
            for v, fr in responses.items()}


@dataclass(frozen=True)
class BodeVehicleCheck:
    """One car in the comfort band [deg, dB, Hz] (minus_180_at_hz: nan: never; peak: over the whole grid)."""

    phase_min_deg: float
    phase_max_deg: float
    crosses_minus_180_in_band: bool
    minus_180_at_hz: float
    magnitude_max_db: float
    magnitude_min_db: float
    peak_db: float
    peak_hz: float


@dataclass(frozen=True)
class BodeDifference:
    """EV - ICE: the largest |difference| [dB, deg] in the comfort band (band_*) and over range_hz,
    with where [Hz]; magnitudes only where both gains exceed significant_gain_db (over significant_hz)."""

    band_max_abs_db: float
    band_max_abs_deg: float
    range_hz: tuple
    significant_gain_db: float
    significant_hz: tuple
    max_abs_db: float
    max_abs_db_at_hz: float
    max_abs_deg: float
    max_abs_deg_at_hz: float


@dataclass(frozen=True)
class BodeClaims:
    """The paper's four Bode claims, True where it holds."""

    no_minus_180_crossover_in_band: bool
    magnitude_below_10db_in_band: bool
    ev_differs_slightly_in_band: bool
    ev_differs_only_in_band: bool  # "the small change ... only occurred in the 1-1.5 Hz range"

    def items(self) -> tuple:
        return tuple((f.name, getattr(self, f.name)) for f in dataclasses.fields(self))


@dataclass(frozen=True)
class BodeChecks:
    """The Bode claims for one output: vehicles: vehicle -> BodeVehicleCheck."""

    output: str
    band_hz: tuple
    vehicles: dict
    difference: BodeDifference
    holds: BodeClaims


def first_crossing(freqs, phase, *, level: float = PHASE_CROSSOVER_DEG) -> float:
    """The first frequency [Hz] where ``phase`` (F,) [deg] reaches ``level``, interpolated; nan: never."""
    below = np.flatnonzero(phase <= level)
    if below.size == 0:
        return math.nan
    k = below[0]
    if k == 0:
        return float(freqs[0])
    f0, f1, p0, p1 = freqs[k - 1], freqs[k], phase[k - 1], phase[k]
    return float(f0 + (f1 - f0) * (level - p0) / (p1 - p0))


def _in(f, band) -> np.ndarray:
    return (f >= band[0]) & (f <= band[1])


def bode_checks(bode_data: Mapping, output: str = BODE_OUTPUT) -> BodeChecks:
    """The paper's Bode claims for ``output``, per car and EV - ICE, from bode()'s data (one grid)."""
    f = bode_data["ice"].freqs_hz
    band, vehicles = _in(f, COMFORT_BAND_HZ), {}
    for v in VEHICLES:
        mag, ph = bode_data[v].line(output).magnitude_db, bode_data[v].line(output).phase_deg
        k = int(np.argmax(mag))
        vehicles[v] = BodeVehicleCheck(
            phase_min_deg=float(ph[band].min()), phase_max_deg=float(ph[band].max()),
            crosses_minus_180_in_band=bool(np.any(ph[band] <= PHASE_CROSSOVER_DEG)),
            minus_180_at_hz=first_crossing(f, ph), magnitude_max_db=float(mag[band].max()),
            magnitude_min_db=float(mag[band].min()), peak_db=float(mag[k]), peak_hz=float(f[k]))
    ice, ev = bode_data["ice"].line(output), bode_data["ev"].line(output)
    dmag, dph = ev.magnitude_db - ice.magnitude_db, ev.phase_deg - ice.phase_deg
    # Elsewhere: over the bands the paper names (1-18 Hz): magnitudes where both gains exceed
    # SIGNIFICANT_GAIN_DB (near 18 Hz they are ~-31 / -37 dB), the phase over the whole range.
    rest = _in(f, NAMED_RANGE_HZ)
    loud = rest & (np.minimum(ev.magnitude_db, ice.magnitude_db) > SIGNIFICANT_GAIN_DB)
    k = np.flatnonzero(loud)[int(np.argmax(np.abs(dmag[loud])))]
    j = np.flatnonzero(rest)[int(np.argmax(np.abs(dph[rest])))]
    diff = BodeDifference(
        band_max_abs_db=float(np.abs(dmag[band]).max()), band_max_abs_deg=float(np.abs(dph[band]).max()),
        range_hz=NAMED_RANGE_HZ, significant_gain_db=SIGNIFICANT_GAIN_DB,
        significant_hz=(float(f[loud].min()), float(f[loud].max())), max_abs_db=float(abs(dmag[k])),
        max_abs_db_at_hz=float(f[k]), max_abs_deg=float(abs(dph[j])), max_abs_deg_at_hz=float(f[j]))
    holds = BodeClaims(
        no_minus_180_crossover_in_band=not any(c.crosses_minus_180_in_band for c in vehicles.values()),
        magnitude_below_10db_in_band=all(c.magnitude_max_db < MAGNITUDE_LIMIT_DB for c in vehicles.values()),
        ev_differs_slightly_in_band=(diff.band_max_abs_db <= SLIGHT_DB
                                     and diff.band_max_abs_deg <= SLIGHT_PHASE_DEG),
        # "only occurred in the 1-1.5 Hz range": nowhere in 1-18 Hz more than slightly.
        ev_differs_only_in_band=diff.max_abs_db <= SLIGHT_DB and diff.max_abs_deg <= SLIGHT_PHASE_DEG)
    return BodeChecks(output=output, band_hz=COMFORT_BAND_HZ, vehicles=vehicles, difference=diff, holds=holds)


@dataclass(frozen=True)
class SineGains:
    """One car's gains of BODE_OUTPUT at freqs_hz (F,) [Hz]: engine and reference complex (F,) [m/m];
    dev_db, dev_deg: the largest |MuJoCo - reference|. JSON: freqs_hz, the engine's re and im."""

    freqs_hz: np.ndarray
    engine: np.ndarray = json_field(omit=True)
    reference: np.ndarray = json_field(omit=True)
    dev_db: float = json_field(omit=True)
    dev_deg: float = json_field(omit=True)

    JSON_EXTRA = ("engine_re", "engine_im")
    engine_re = property(lambda self: self.engine.real)
    engine_im = property(lambda self: self.engine.imag)


def fit_sine(t, y, freq_hz: float) -> complex:
    """Complex amplitude A of y ~ Re(A e^{j 2 pi f t}) + c by least squares, y (N,) on t (N,)."""
    w = 2.0 * np.pi * freq_hz
    basis = np.column_stack([np.cos(w * t), -np.sin(w * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return complex(a, b)


def sine_gains(config: PaperConfig = FULL) -> dict:
    """vehicle -> SineGains, fitted over whole periods after SINE_SETTLE_S. The mocap road's zero-order
    hold delays by dt/2 in both runs alike (-0.36 deg at 20 Hz per 0.1 ms)."""
    freqs, out = tuple(config.sine_freqs_hz), {}
    for vehicle in VEHICLES:
        gains = []  # (engine, reference) per frequency
        for f in freqs:
            periods = max(MIN_PERIODS, math.ceil(MIN_FIT_S * f))
            r = runner.run(vehicle, scenarios.make("sine", height=config.sine_height, frequency=f,
                                                   duration=SINE_SETTLE_S + periods / f))
            keep = r.t >= r.t[-1] - periods / f
            road = fit_sine(r.t[keep], r.road[keep], f)
            gains.append([fit_sine(r.t[keep], y[BODE_OUTPUT][keep], f) / road
                          for y in (r.engine.channels, r.reference)])
        eng, ref = (np.array(g) for g in zip(*gains))
        out[vehicle] = SineGains(freqs_hz=np.array(freqs), engine=eng, reference=ref,
                                 dev_db=float(np.max(np.abs(20.0 * np.log10(np.abs(eng / ref))))),
                                 dev_deg=float(np.max(np.abs(np.degrees(np.angle(eng / ref))))))
    return out
