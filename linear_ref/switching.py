"""The linear modes of the quarter car on a unilateral tyre with bump and rebound stops.

Between switches the car is linear and time-invariant in one of up to 2 x 3 modes: tyre on
the road or airborne, times no stop, bump stop or rebound stop engaged. Each mode is
x' = A x + B u with the inputs u = (road_disp, road_vel, seat_force, body_force,
wheel_force, 1): the constant last input carries the force offsets of the mode (the
tyre's static load once airborne, a stop's clearance). Along one sample interval the input
is linear in time (first-order hold), so z = (x, u, u') obeys z' = M z with the constant
augmented matrix M = [[A, B, 0], [0, 0, I], [0, 0, 0]] (6 + 6 + 6 = 18 components).

Switching functions are linear in z, g = w z, valid while g >= 0. Inside an interval they
are evaluated from the Taylor series of expm(M s): g(s) = sum_j (w M^j / j!) z0 s^j, on
sub-steps short enough (balanced norm of M times the sub-step <= 0.5) that the series
truncated after TAYLOR_TERMS terms equals the matrix exponential to rounding error
(remainder below 0.5^16 / 16! ~ 7e-19 of the balanced state).

Sub-interval search assumption: on one sub-step a switching function's second derivative
changes sign at most once (true while the sub-step is well below a quarter of the
shortest period; the presets' fastest mode is ~170 rad/s, the sub-step <= 0.5 / ~280 s).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from linear_ref.discrete import discretise
from linear_ref.params import QuarterCarParams
from linear_ref.roots import brentq
from linear_ref.statespace import INPUT_NAMES, OUTPUT_NAMES, state_space

__all__ = ["STOPS", "Mode", "Event", "mode", "observable", "unsafe_start", "first_event", "segment_max",
           "advance"]

NX, NU = 6, len(INPUT_NAMES) + 1  # states; inputs plus the constant 1
NZ = NX + 2 * NU
CONST = NU - 1  # index of the constant input
ROAD, ROAD_VEL, SEAT, BODY, WHEEL = range(5)
ZB, ZW, VW = 1, 2, 5
STOPS = ("none", "bump", "rebound")
TAYLOR_TERMS = 16  # coefficients of the intra-step series, for (balanced norm x sub-step) <= 0.5
_SUBSTEP_NORM = 0.5
START_TOL = 1e-12  # [m] a switching function this close below 0 where a mode starts counts as 0
_XTOL = 1e-16  # [s] root-finding tolerance inside a step (plus brentq's relative 4 eps: linear_ref.roots)


@dataclass(frozen=True)
class Event:
    """A mode change: happens when every row of ``rows`` (k x 18) is < 0 (k = 1 unless the
    condition is a "max" of several functions), leading to mode (``contact``, ``stop``).
    ``taylor`` (k x TAYLOR_TERMS x 18): rows w M^j / j!; ``slopes`` (k x 2 x 18): w and w M
    (the function and its time derivative)."""

    rows: np.ndarray
    contact: bool
    stop: str
    taylor: np.ndarray
    slopes: np.ndarray


@dataclass(frozen=True)
class Mode:
    """One linear mode for one time step dt [s].

    a (6 x 6), b (6 x 6) continuous model; c (13 x 6), d (13 x 6) the outputs; phi (6 x 6),
    gamma (6 x 12): x[k+1] = phi x[k] + gamma (u[k], u[k+1] - u[k]) (road_vel and the constant
    have no change); m (18 x 18) the augmented matrix; substep [s] and nsub sub-steps per
    dt; step_map (18 x 18) = expm(m substep); taylor (TAYLOR_TERMS x 18 x 18) = m^j / j!;
    events: the ways out of this mode.
    """

    contact: bool
    stop: str
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    phi: np.ndarray
    gamma: np.ndarray
    m: np.ndarray
    substep: float
    nsub: int
    step_map: np.ndarray
    taylor: np.ndarray
    events: tuple[Event, ...]


def _rows(params: QuarterCarParams) -> dict[str, np.ndarray]:
    """Switching observables as rows over z (18,), all in metres."""
    p = params
    comp = np.zeros(NZ)  # tyre compression static_tyre_defl + road - wheel
    comp[ZW], comp[NX + ROAD], comp[NX + CONST] = -1.0, 1.0, p.static_deflections["tyre"]
    rate = np.zeros(NZ)  # its rate road_vel - wheel_vel
    rate[VW], rate[NX + ROAD_VEL] = -1.0, 1.0
    ext = np.zeros(NZ)  # suspension extension body - wheel from static
    ext[ZB], ext[ZW] = 1.0, -1.0
    one = np.zeros(NZ)
    one[NX + CONST] = 1.0
    force = comp + (p.c_tyre / p.k_tyre) * rate  # total tyre force / k_tyre
    return {"comp": comp, "force": force, "ext": ext, "one": one}


def observable(params: QuarterCarParams, name: str) -> np.ndarray:
    """Row (18,) over z of "gap" (tyre height above the road, -compression) [m] or of a stop's
    travel past its clearance, "bump" / "rebound" [m]."""
    r = _rows(params)
    if name == "gap":
        return -r["comp"]
    if name == "bump":
        return -r["ext"] - params.bump_clearance * r["one"]
    return r["ext"] - params.rebound_clearance * r["one"]


def _event_specs(p: QuarterCarParams, contact: bool, stop: str):
    """(rows, contact, stop) of each way out of a mode."""
    r = _rows(p)
    specs = []
    if contact:  # lift-off when the force reaches 0
        specs.append(([r["force"]], False, stop))
    else:  # landing when the tyre is pressed and would push: compression and force > 0
        rows = [-r["comp"]] + ([-r["force"]] if p.c_tyre > 0 else [])
        specs.append((rows, True, stop))
    if stop == "none":
        if math.isfinite(p.bump_clearance):
            specs.append(([r["ext"] + p.bump_clearance * r["one"]], contact, "bump"))
        if math.isfinite(p.rebound_clearance):
            specs.append(([p.rebound_clearance * r["one"] - r["ext"]], contact, "rebound"))
    elif stop == "bump":
        specs.append(([observable(p, "bump")], contact, "none"))
    else:
        specs.append(([observable(p, "rebound")], contact, "none"))
    return specs


def _matrices(p: QuarterCarParams, contact: bool, stop: str):
    ss = state_space(p)
    a, b = ss.A.copy(), np.hstack([ss.B, np.zeros((NX, 1))])
    c, d = ss.C.copy(), np.hstack([ss.D, np.zeros((len(OUTPUT_NAMES), 1))])
    if not contact:  # no tyre spring or damper; its total force 0 = static load + dynamic
        a[5, 2] += p.k_tyre / p.m_wheel
        a[5, 5] += p.c_tyre / p.m_wheel
        b[5, ROAD] = b[5, ROAD_VEL] = 0.0  # the road no longer acts; a force on the wheel still does
        b[5, CONST] = -p.static_tyre_load / p.m_wheel
        force_row = OUTPUT_NAMES.index("tyre_force")
        c[force_row], d[force_row] = 0.0, 0.0
        d[force_row, CONST] = -p.static_tyre_load
    if stop != "none":  # k_stop between body and wheel, offset by the clearance
        k = p.k_stop
        offset = -k * p.bump_clearance if stop == "bump" else k * p.rebound_clearance  # on the body
        a[4, 1] -= k / p.m_body
        a[4, 2] += k / p.m_body
        a[5, 1] += k / p.m_wheel
        a[5, 2] -= k / p.m_wheel
        b[4, CONST] += offset / p.m_body
        b[5, CONST] -= offset / p.m_wheel
    acc = slice(OUTPUT_NAMES.index("seat_acc"), OUTPUT_NAMES.index("wheel_acc") + 1)
    c[acc], d[acc] = a[3:], b[3:]
    return a, b, c, d


@functools.lru_cache(maxsize=64)
def mode(params: QuarterCarParams, dt: float, contact: bool, stop: str) -> Mode:
    """The mode (``contact``, ``stop``) of ``params`` discretised for step ``dt`` [s] (cached)."""
    a, b, c, d = _matrices(params, contact, stop)
    phi, gamma0, gamma1 = discretise(a, b, dt, hold="foh")
    m = np.zeros((NZ, NZ))
    m[:NX, :NX], m[:NX, NX:NX + NU], m[NX:NX + NU, NX + NU:] = a, b, np.eye(NU)
    balanced = scipy.linalg.matrix_balance(m, permute=False)[0]
    nsub = max(1, math.ceil(np.linalg.norm(balanced, 1) * dt / _SUBSTEP_NORM))
    substep = dt / nsub
    powers = np.empty((TAYLOR_TERMS, NZ, NZ))
    powers[0] = np.eye(NZ)
    for j in range(1, TAYLOR_TERMS):
        powers[j] = powers[j - 1] @ m / j
    events = []
    for rows, to_contact, to_stop in _event_specs(params, contact, stop):
        rows = np.array(rows)
        taylor = np.einsum("kz,jzy->kjy", rows, powers)
        slopes = np.stack([rows, rows @ m], axis=1)
        events.append(Event(rows, to_contact, to_stop, taylor, slopes))
    return Mode(contact, stop, a, b, c, d, phi, np.hstack([gamma0, gamma1]), m, substep, nsub,
                scipy.linalg.expm(m * substep), powers, tuple(events))


def advance(md: Mode, z0: np.ndarray, s: float) -> np.ndarray:
    """z (18,) after time s [s] (0 <= s <= a few dt) in mode md from z0."""
    z = z0
    while s > md.substep:
        z, s = md.step_map @ z, s - md.substep
    series = md.taylor[:, :, :] @ z  # (TAYLOR_TERMS x 18): m^j z / j!
    return _horner_vec(series, s)


def _horner_vec(coefs: np.ndarray, s: float) -> np.ndarray:
    out = coefs[-1].copy()
    for c in coefs[-2::-1]:
        out = out * s + c
    return out


def _poly(c, s: float) -> float:
    v = 0.0
    for ci in reversed(c):
        v = v * s + ci
    return v


def _deriv(c):
    return [j * c[j] for j in range(1, len(c))]


def _root(c, lo: float, hi: float) -> float:
    return brentq(lambda s: _poly(c, s), lo, hi, xtol=_XTOL)


def _monotone_pieces(c, lo: float, hi: float) -> list[float]:
    """Break points lo < ... < hi between which the polynomial c is monotone."""
    c1 = _deriv(c)
    c2 = _deriv(c1)
    pts = [lo, hi]
    if _poly(c2, lo) * _poly(c2, hi) < 0:
        pts.insert(1, _root(c2, lo, hi))
    out = [lo]
    for u, v in zip(pts[:-1], pts[1:]):
        if _poly(c1, u) * _poly(c1, v) < 0:
            out.append(_root(c1, u, v))
        out.append(v)
    return out


def _unsafe(c, lo: float, hi: float, clamp: bool) -> list[tuple[float, float]]:
    """Intervals of [lo, hi] where the polynomial c is < 0. ``clamp``: the value at lo is
    taken as 0 if it is within START_TOL below 0 (where a mode starts on its own boundary)."""
    out = []
    pts = _monotone_pieces(c, lo, hi)
    for i, (u, v) in enumerate(zip(pts[:-1], pts[1:])):
        pu, pv = _poly(c, u), _poly(c, v)
        if i == 0 and clamp and pu > -START_TOL:
            pu = max(pu, 0.0)
        if pu < 0 and pv < 0:
            out.append((u, v))
        elif pu < 0 <= pv:
            out.append((u, _root(c, u, v) if pv > 0 else v))
        elif pv < 0 <= pu:
            out.append((u if pu == 0 else _root(c, u, v), v))
    return out


def _intersect(a: list, b: list) -> list:
    """The intersection of two lists of closed intervals."""
    return [(max(u0, u1), min(v0, v1)) for u0, v0 in a for u1, v1 in b if max(u0, u1) <= min(v0, v1)]


def first_event(md: Mode, z0: np.ndarray, lo: float, hi: float, *, from_event: bool):
    """The earliest (s, event) with lo <= s <= hi where an event of md happens, in local time
    s [s] of a step that starts (s = 0) at z0 (18,); None if there is none. ``from_event``:
    the mode starts at lo on a switching boundary (values within START_TOL below 0 count as 0).
    """
    best = None
    for piece in range(md.nsub):
        p0, p1 = piece * md.substep, (piece + 1) * md.substep
        if p1 < lo or p0 > hi:
            continue
        zp = z0 if piece == 0 else _piece_start(md, z0, piece)
        a, b = max(lo, p0) - p0, min(hi, p1) - p0
        for ev in md.events:
            sets = None
            for taylor in ev.taylor:
                c = (taylor @ zp).tolist()
                unsafe = _unsafe(c, a, b, from_event and a + p0 == lo)
                sets = unsafe if sets is None else _intersect(sets, unsafe)
                if not sets:
                    break
            if sets:
                s = p0 + min(u for u, _ in sets)
                if best is None or s < best[0]:
                    best = (s, ev)
        if best is not None:
            return best
    return None


def _piece_start(md: Mode, z0: np.ndarray, piece: int) -> np.ndarray:
    z = z0
    for _ in range(piece):
        z = md.step_map @ z
    return z


def segment_max(md: Mode, z0: np.ndarray, row: np.ndarray, lo: float, hi: float) -> float:
    """max over lo <= s <= hi of row . z(s) in mode md, z(0) = z0 (local time s [s])."""
    best = -math.inf
    taylor = np.einsum("z,jzy->jy", row, md.taylor)
    for piece in range(md.nsub):
        p0, p1 = piece * md.substep, (piece + 1) * md.substep
        if p1 < lo or p0 > hi:
            continue
        c = (taylor @ _piece_start(md, z0, piece)).tolist()
        a, b = max(lo, p0) - p0, min(hi, p1) - p0
        best = max(best, *(_poly(c, s) for s in _monotone_pieces(c, a, b)))
    return best


def unsafe_start(md: Mode, z: np.ndarray) -> bool:
    """True if md is not valid at z (18,): some event's rows are all < 0 there."""
    return any(bool(np.all(ev.rows @ z < 0)) for ev in md.events)
