"""The ev-retune study's dense grid on the exact linear model: ride comfort (ISO 2631-1 a_w
at the seat), road holding (dynamic tyre load coefficient) and RMS suspension working
space on ISO 8608 roads, in closed form from the frequency response and the road's PSD:

    metric^2 = integral |W(f) H(f)|^2 G(f) df,   G(f) = Gd(f / v) / v  [m^2 / Hz],

over the standard's band of spatial frequencies (ISO_BAND) at speed v, W the Wk weighting
for a_w and 1 otherwise. Every metric scales with sqrt(Gd(n0)), so its ratio to the ICE's
is the same on every road class: the grid is computed once per speed, on class C.
(The wheel's rolling envelope, which the time-domain runs include, is left out here: it
only removes wavelengths shorter than the tyre's contact.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from linear_ref import QuarterCarParams, frequency_response
from linear_ref.statespace import OUTPUT_NAMES
from qc_mujoco.standards import iso2631, iso8608

__all__ = ["spectral_metrics", "LinearGrid", "linear_grid", "pareto_3d", "METRICS", "REFERENCE_CLASS"]

METRICS = ("a_w", "dtl_ratio", "susp_rms_m")  # m/s^2, -, m: qc_mujoco.grading.ride.RideMetrics' names
REFERENCE_CLASS = "C"
NFREQ = 600  # log-spaced frequencies over the band: the integrands are smooth on a log axis


def _freqs(speeds) -> np.ndarray:
    lo, hi = iso8608.ISO_BAND
    return np.geomspace(lo * min(speeds), hi * max(speeds), NFREQ)


def spectral_metrics(params: QuarterCarParams, speeds, *, road_class: str = REFERENCE_CLASS) -> np.ndarray:
    """(S, 3) a_w [m/s^2], dtl_ratio (DLC) [-], susp_rms_m [m] of ``params`` at each speed (S,) [m/s]."""
    f = _freqs(speeds)
    h = frequency_response(params, f).H
    seat = np.abs(h[:, OUTPUT_NAMES.index("seat_acc")]) ** 2 * iso2631.wk_magnitude(f) ** 2
    tyre = np.abs(h[:, OUTPUT_NAMES.index("tyre_force")]) ** 2
    susp = np.abs(h[:, OUTPUT_NAMES.index("susp_defl")]) ** 2
    out = np.empty((len(speeds), 3))
    lo, hi = iso8608.ISO_BAND
    for i, v in enumerate(speeds):
        band = (f >= lo * v) & (f <= hi * v)
        g = np.where(band, iso8608.displacement_psd(f / v, road_class) / v, 0.0)
        out[i] = [np.sqrt(np.trapezoid(x * g, f)) for x in (seat, tyre, susp)]
    out[:, 1] /= params.static_tyre_load
    return out


@dataclass(frozen=True)
class LinearGrid:
    """The EV's metrics over k_susp x c_susp, as ratios to the ICE's at each speed.

    Attributes:
      k_susp, c_susp: (K,), (C,) the grid [N/m], [N s/m].
      speeds: (S,) [m/s].
      ratio: (K, C, S, 3) EV metric / ICE metric (METRICS order), any road class.
      ev: (K, C, S, 3) the EV's metrics on class REFERENCE_CLASS.
      ice: (S, 3) the ICE's metrics on class REFERENCE_CLASS.
      preset: (S, 3) the EV preset's ratios.
    """

    k_susp: np.ndarray
    c_susp: np.ndarray
    speeds: np.ndarray
    ratio: np.ndarray
    ev: np.ndarray
    ice: np.ndarray
    preset: np.ndarray

    @property
    def worst(self) -> np.ndarray:
        """(K, C) the largest ratio over speeds and metrics: <= 1 matches or beats the ICE."""
        return self.ratio.max(axis=(2, 3))

    @property
    def mean_ratio(self) -> np.ndarray:
        """(K, C, 3) geometric mean over speeds of each ratio."""
        return np.exp(np.log(self.ratio).mean(axis=2))


def linear_grid(ev: QuarterCarParams, ice: QuarterCarParams, *, k_factors, c_factors, speeds) -> LinearGrid:
    """The grid k_susp = ev.k_susp x k_factors, c_susp = ev.c_susp x c_factors."""
    speeds = np.asarray(speeds, dtype=float)
    k = ev.k_susp * np.asarray(k_factors, dtype=float)
    c = ev.c_susp * np.asarray(c_factors, dtype=float)
    base = spectral_metrics(ice, speeds)
    grid = np.empty((k.size, c.size, speeds.size, 3))
    for i, ki in enumerate(k):
        for j, cj in enumerate(c):
            grid[i, j] = spectral_metrics(ev.replace(k_susp=float(ki), c_susp=float(cj)), speeds)
    return LinearGrid(k, c, speeds, grid / base, grid, base, spectral_metrics(ev, speeds) / base)


def pareto_3d(points: np.ndarray) -> np.ndarray:
    """Indices of the rows of (N, M) ``points`` not dominated when minimising every column."""
    keep = []
    for i, p in enumerate(points):
        dominated = np.any(np.all(points <= p, axis=1) & np.any(points < p, axis=1))
        if not dominated:
            keep.append(i)
    return np.array(keep, dtype=int)
