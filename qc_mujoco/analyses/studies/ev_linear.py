"""The ev-retune study's dense grid on the exact linear model: a_w at the seat (ISO 2631-1), the
dynamic tyre load coefficient and RMS working space on ISO 8608 roads, in closed form from the
frequency response and the road's PSD over the standard's spatial band (ISO_BAND) at speed v:

    metric^2 = integral |W(f) H(f)|^2 G(f) df,   G(f) = Gd(f / v) / v  [m^2 / Hz],

W the Wk weighting for a_w and 1 otherwise. Every metric scales with sqrt(Gd(n0)), so its ratio
to the ICE's is the same on every road class: the grid is computed once per speed, on class C.
(The wheel's rolling envelope of the time-domain runs is left out: it only removes wavelengths
shorter than the tyre's contact.)

Closed-form anchors after Gobbi and Mastinu (2001), for the two-DOF quarter car (sprung m_s on
spring k and damper c, unsprung m_u on tyre spring k_t, no tyre damping) on a white road
*velocity* of intensity W [m^2/s] (E[w(t) w(t')] = W delta(t - t')):

    var(body acceleration)   = W / 2 * (c k_t / m_s^2 + k^2 (m_s + m_u) / (c m_s^2))
    var(suspension travel)   = W / 2 * (m_s + m_u) / c

so the working space depends on the damper alone, and at a given spring the body acceleration is
least at c* = k sqrt((m_s + m_u) / k_t). The tests check both against the Lyapunov solution."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from linear_ref import QuarterCarParams, frequency_response
from linear_ref.statespace import OUTPUT_NAMES
from qc_mujoco.standards import iso2631, iso8608

__all__ = ["spectral_metrics", "LinearGrid", "linear_grid", "pareto_3d", "METRICS", "REFERENCE_CLASS",
           "body_acc_variance", "travel_variance", "optimal_damping", "road_intensity"]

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


def body_acc_variance(*, m_s: float, m_u: float, k: float, c: float, k_t: float, w: float) -> float:
    """[(m/s^2)^2]"""
    return w / 2 * (c * k_t / m_s**2 + k**2 * (m_s + m_u) / (c * m_s**2))


def travel_variance(*, m_s: float, m_u: float, c: float, w: float) -> float:
    """[m^2]"""
    return w / 2 * (m_s + m_u) / c


def optimal_damping(*, m_s: float, m_u: float, k: float, k_t: float) -> float:
    """The damping [N s/m] that minimises the body acceleration at spring k [N/m] (or an array of them)."""
    return k * math.sqrt((m_s + m_u) / k_t)


def road_intensity(gd_n0: float, n0: float, speed: float) -> float:
    """W [m^2/s] of an ISO 8608 road, one-sided Gd(n) = gd_n0 (n / n0)^-2 [m^3], at ``speed``
    [m/s]: its velocity PSD is flat, (2 pi n0)^2 gd_n0 v one-sided per Hz, and a white noise of
    intensity W has the one-sided PSD 2 W."""
    return 2 * math.pi**2 * gd_n0 * n0**2 * speed
