"""The paper's Bode plot (Figure 11) from the exact linear reference, and its Bode claims
checked with numbers."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from linear_ref import PRESETS, frequency_response
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.bands import COMFORT_BAND_HZ, NAMED_RANGE_HZ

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


@dataclass(frozen=True)
class BodeLine:
    """One output's frequency response: magnitude_db (F,) [dB re 1 m/m], phase_deg (F,)
    [deg, unwrapped from 0 at DC]."""

    magnitude_db: np.ndarray
    phase_deg: np.ndarray


@dataclass(frozen=True)
class VehicleBode:
    """One car's Bode data on freqs_hz (F,) [Hz]: a BodeLine per BODE_OUTPUTS, per m of
    road displacement."""

    freqs_hz: np.ndarray
    seat_disp: BodeLine
    body_disp: BodeLine
    wheel_disp: BodeLine

    def line(self, output: str) -> BodeLine:
        """The BodeLine of ``output`` (one of BODE_OUTPUTS)."""
        if output not in BODE_OUTPUTS:
            raise ValueError(f"output must be one of {', '.join(BODE_OUTPUTS)}, got {output!r}")
        return getattr(self, output)


def bode_grid() -> np.ndarray:
    """0.1-50 Hz, logarithmic, plus 1 mHz steps through the 1-1.5 Hz band (F,) [Hz]; fine
    enough to unwrap the phase (the fastest swing, the wheel mode, spans ~40 points)."""
    return np.unique(np.concatenate([np.geomspace(0.1, 50.0, 800), np.linspace(*COMFORT_BAND_HZ, 501)]))


def bode(freqs_hz=None) -> dict:
    """vehicle -> VehicleBode from the exact linear reference, on bode_grid() unless given."""
    freqs = bode_grid() if freqs_hz is None else np.asarray(freqs_hz, dtype=float)
    out = {}
    for vehicle in VEHICLES:
        fr = frequency_response(PRESETS[vehicle], freqs, input="road_disp")
        out[vehicle] = VehicleBode(freqs, **{name: BodeLine(fr.magnitude_db(name), fr.phase_deg(name))
                                             for name in BODE_OUTPUTS})
    return out


@dataclass(frozen=True)
class BodeVehicleCheck:
    """One car's response in the comfort band and its peak.

    phase_min_deg, phase_max_deg [deg]: the phase range in the band;
    crosses_minus_180_in_band: it reaches PHASE_CROSSOVER_DEG there; minus_180_at_hz [Hz]:
    where it first does (nan if never); magnitude_max_db, magnitude_min_db [dB]: in the band;
    peak_db [dB], peak_hz [Hz]: the largest gain over the whole grid.
    """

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
    """EV - ICE.

    band_max_abs_db [dB], band_max_abs_deg [deg]: the largest |difference| in the comfort
    band; range_hz: the range "elsewhere" means (the paper's named bands) [Hz];
    significant_gain_db [dB]: magnitudes compared only where both gains exceed it, which
    they do over significant_hz [Hz]; max_abs_db [dB] at max_abs_db_at_hz [Hz] and
    max_abs_deg [deg] at max_abs_deg_at_hz [Hz]: the largest |difference| over that range.
    """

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
    """The paper's four Bode claims, each True where it holds."""

    no_minus_180_crossover_in_band: bool
    magnitude_below_10db_in_band: bool
    ev_differs_slightly_in_band: bool
    ev_differs_only_in_band: bool  # "the small change ... only occurred in the 1-1.5 Hz range"

    def items(self) -> tuple:
        """(name, holds) per claim, in the paper's order."""
        return tuple((f.name, getattr(self, f.name)) for f in dataclasses.fields(self))


@dataclass(frozen=True)
class BodeChecks:
    """The Bode claims for one output: band_hz [Hz] the comfort band; vehicles: vehicle ->
    BodeVehicleCheck; difference: BodeDifference; holds: BodeClaims."""

    output: str
    band_hz: tuple
    vehicles: dict
    difference: BodeDifference
    holds: BodeClaims


def first_crossing(freqs, phase, *, level: float = PHASE_CROSSOVER_DEG) -> float:
    """The first frequency [Hz] at which ``phase`` (F,) [deg] on ``freqs`` (F,) reaches
    ``level``, interpolated linearly between grid points; nan if it never does."""
    below = np.flatnonzero(phase <= level)
    if below.size == 0:
        return math.nan
    k = below[0]
    if k == 0:
        return float(freqs[0])
    f0, f1, p0, p1 = freqs[k - 1], freqs[k], phase[k - 1], phase[k]
    return float(f0 + (f1 - f0) * (level - p0) / (p1 - p0))


def _vehicle_check(d: VehicleBode, output: str) -> BodeVehicleCheck:
    f, line = d.freqs_hz, d.line(output)
    mag, ph = line.magnitude_db, line.phase_deg
    band = (f >= COMFORT_BAND_HZ[0]) & (f <= COMFORT_BAND_HZ[1])
    k = int(np.argmax(mag))
    return BodeVehicleCheck(
        phase_min_deg=float(ph[band].min()), phase_max_deg=float(ph[band].max()),
        crosses_minus_180_in_band=bool(np.any(ph[band] <= PHASE_CROSSOVER_DEG)), minus_180_at_hz=first_crossing(f, ph),
        magnitude_max_db=float(mag[band].max()), magnitude_min_db=float(mag[band].min()),
        peak_db=float(mag[k]), peak_hz=float(f[k]))


def bode_checks(bode_data: Mapping, output: str = BODE_OUTPUT) -> BodeChecks:
    """The paper's Bode claims for ``output`` with numbers, per car and EV - ICE, from
    bode()'s data (vehicle -> VehicleBode, on one grid)."""
    vehicles = {v: _vehicle_check(bode_data[v], output) for v in VEHICLES}
    ice, ev = bode_data["ice"].line(output), bode_data["ev"].line(output)
    f = bode_data["ice"].freqs_hz
    band = (f >= COMFORT_BAND_HZ[0]) & (f <= COMFORT_BAND_HZ[1])
    dmag = ev.magnitude_db - ice.magnitude_db
    dph = ev.phase_deg - ice.phase_deg
    # Elsewhere: over the bands the paper names (1-18 Hz); beyond, both gains are tens of
    # dB down and a dB difference between two negligible responses says nothing. Within
    # them the magnitude is compared only where both gains exceed SIGNIFICANT_GAIN_DB (near
    # 18 Hz they are ~-31 / -37 dB); the phase over the whole range.
    rest = (f >= NAMED_RANGE_HZ[0]) & (f <= NAMED_RANGE_HZ[1])
    loud = rest & (np.minimum(ev.magnitude_db, ice.magnitude_db) > SIGNIFICANT_GAIN_DB)
    k = np.flatnonzero(loud)[int(np.argmax(np.abs(dmag[loud])))]
    j = np.flatnonzero(rest)[int(np.argmax(np.abs(dph[rest])))]
    above = f[loud]
    diff = BodeDifference(
        band_max_abs_db=float(np.abs(dmag[band]).max()), band_max_abs_deg=float(np.abs(dph[band]).max()),
        range_hz=NAMED_RANGE_HZ, significant_gain_db=SIGNIFICANT_GAIN_DB,
        significant_hz=(float(above.min()), float(above.max())),
        max_abs_db=float(abs(dmag[k])), max_abs_db_at_hz=float(f[k]),
        max_abs_deg=float(abs(dph[j])), max_abs_deg_at_hz=float(f[j]))
    holds = BodeClaims(
        no_minus_180_crossover_in_band=not any(c.crosses_minus_180_in_band for c in vehicles.values()),
        magnitude_below_10db_in_band=all(c.magnitude_max_db < MAGNITUDE_LIMIT_DB for c in vehicles.values()),
        ev_differs_slightly_in_band=diff.band_max_abs_db <= SLIGHT_DB and diff.band_max_abs_deg <= SLIGHT_PHASE_DEG,
        # "The small change for the EV only occurred in the 1-1.5 Hz range": nowhere in
        # 1-18 Hz may it differ by more than slightly.
        ev_differs_only_in_band=diff.max_abs_db <= SLIGHT_DB and diff.max_abs_deg <= SLIGHT_PHASE_DEG)
    return BodeChecks(output=output, band_hz=COMFORT_BAND_HZ, vehicles=vehicles, difference=diff, holds=holds)
