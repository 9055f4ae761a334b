"""Closed-form anchors for the ride / working-space trade-off of the two-degree-of-freedom quarter
car (sprung m_s on spring k and damper c, unsprung m_u on tyre spring k_t, no tyre damping) driven
by a white road *velocity* of intensity W [m^2/s] (E[w(t) w(t')] = W delta(t - t')). After Gobbi
and Mastinu (2001):

    var(body acceleration)   = W / 2 * (c k_t / m_s^2 + k^2 (m_s + m_u) / (c m_s^2))
    var(suspension travel)   = W / 2 * (m_s + m_u) / c

so the working space depends on the damper alone, and at a given spring the body acceleration is
least at c* = k sqrt((m_s + m_u) / k_t). The test checks both against the Lyapunov solution."""

from __future__ import annotations

import math

__all__ = ["body_acc_variance", "travel_variance", "optimal_damping", "road_intensity"]


def body_acc_variance(*, m_s: float, m_u: float, k: float, c: float, k_t: float, w: float) -> float:
    """[(m/s^2)^2]"""
    return w / 2 * (c * k_t / m_s**2 + k**2 * (m_s + m_u) / (c * m_s**2))


def travel_variance(*, m_s: float, m_u: float, c: float, w: float) -> float:
    """[m^2]"""
    return w / 2 * (m_s + m_u) / c


def optimal_damping(*, m_s: float, m_u: float, k: float, k_t: float) -> float:
    """The damping [N s/m] that minimises the body acceleration at spring k."""
    return k * math.sqrt((m_s + m_u) / k_t)


def road_intensity(gd_n0: float, n0: float, speed: float) -> float:
    """W [m^2/s] of an ISO 8608 road, one-sided Gd(n) = gd_n0 (n / n0)^-2 [m^3], at ``speed``
    [m/s]: its velocity PSD is flat, (2 pi n0)^2 gd_n0 v one-sided per Hz, and a white noise of
    intensity W has the one-sided PSD 2 W."""
    return 2 * math.pi**2 * gd_n0 * n0**2 * speed
