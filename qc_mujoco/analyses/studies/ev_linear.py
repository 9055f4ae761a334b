"""The ev-retune study's dense grid on the exact linear model: a_w at the seat (ISO 2631-1), the
dynamic tyre load coefficient and RMS working space on ISO 8608 roads, in closed form from the
frequency response and the road's PSD over the standard's spatial band (ISO_BAND) at speed v:

    metric^2 = integral |W(f) H(f)|^2 G(f) df,   G(f) = Gd(f / v) / v  [m^2 / Hz],

W the Wk weighting for a_w and 1 otherwise. Every metric scales with sqrt(Gd(n0)), so its ratio
to the ICE's is the same on every road class: the grid is computed once per speed, on class C.
(The wheel's rolling envelope of the time-domain runs is left out: it only removes wavelengths
shorter than the tyre's contact.)"""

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


def spectral_metrics(params: QuarterCarParams, speeds, *, road_class: str = REFERENCE_CLASS) -> np.ndarray:
    """(S, 3) a_w [m/s^2], dtl_ratio (DLC) [-], susp_rms_m [m] of ``params`` at each speed (S,) [m/s]."""
    lo, hi = iso8608.ISO_BAND
    f = np.geomspace(lo * min(speeds), hi * max(speeds), NFREQ)
    h = np.abs(frequency_response(params, f).H) ** 2
    gains = [h[:, OUTPUT_NAMES.index("seat_acc")] * iso2631.wk_magnitude(f) ** 2,
             h[:, OUTPUT_NAMES.index("tyre_force")], h[:, OUTPUT_NAMES.index("susp_defl")]]
    out = np.empty((len(speeds), 3))
    for i, v in enumerate(speeds):
        g = np.where((f >= lo * v) & (f <= hi * v), iso8608.displacement_psd(f / v, road_class) / v, 0.0)
        out[i] = [np.sqrt(np.trapezoid(x * g, f)) for x in gains]
    out[:, 1] /= params.static_tyre_load
    return out


@dataclass(frozen=True)
class LinearGrid:
    """The EV's metrics over k_susp (K,) [N/m] x c_susp (C,) [N s/m] at speeds (S,) [m/s]: ratio
    (K, C, S, 3) EV / ICE (METRICS order, any road class); ev (K, C, S, 3) and ice (S, 3) on class
    REFERENCE_CLASS; preset (S, 3) the EV preset's ratios."""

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
    k, c = ev.k_susp * np.asarray(k_factors, dtype=float), ev.c_susp * np.asarray(c_factors, dtype=float)
    base = spectral_metrics(ice, speeds)
    grid = np.array([[spectral_metrics(ev.replace(k_susp=float(ki), c_susp=float(cj)), speeds) for cj in c]
                     for ki in k]).reshape(k.size, c.size, speeds.size, 3)
    return LinearGrid(k, c, speeds, grid / base, grid, base, spectral_metrics(ev, speeds) / base)


def pareto_3d(points: np.ndarray) -> np.ndarray:
    """Indices of the rows of (N, M) ``points`` not dominated when minimising every column."""
    return np.array([i for i, p in enumerate(points)
                     if not np.any(np.all(points <= p, axis=1) & np.any(points < p, axis=1))], dtype=int)
