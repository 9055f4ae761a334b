"""The linear modes of the quarter car on a unilateral tyre with bump and rebound stops.

2 x 3 modes (tyre on the road or airborne; no stop, bump or rebound): x' = A x + B u, u =
(road_disp, road_vel, seat_force, body_force, wheel_force, 1), the 1 carrying force offsets.
With u linear over an interval, z = (x, u, u') obeys z' = M z, M = [[A, B, 0], [0, 0, I],
[0, 0, 0]] (18 x 18). Switching functions g = w z (valid while g >= 0) are Taylor series
sum_j (w M^j / j!) z0 s^j on sub-steps with (balanced norm of M) x sub-step <= 0.5, where 16
terms equal expm to rounding (remainder 0.5^16 / 16! ~ 7e-19). Assumed: g'' changes sign at
most once per sub-step (the presets' fastest mode ~170 rad/s, the sub-step <= 0.5 / ~280 s)."""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from linear_ref.params import QuarterCarParams
from linear_ref.roots import brentq
from linear_ref.statespace import INPUT_NAMES, OUTPUT_NAMES, state_space

__all__ = ["Mode", "Event", "mode", "observable", "unsafe_start", "first_event", "segment_max", "advance"]

NX, NU = 6, len(INPUT_NAMES) + 1  # states; inputs plus the constant 1
NZ = NX + 2 * NU
CONST = NU - 1  # index of the constant input
ROAD, ROAD_VEL, SEAT, BODY, WHEEL = range(5)
ZB, ZW, VW = 1, 2, 5
TAYLOR_TERMS = 16  # coefficients of the intra-step series, for (balanced norm x sub-step) <= 0.5
_SUBSTEP_NORM = 0.5
START_TOL = 1e-12  # [m] a switching function this close below 0 where a mode starts counts as 0
_XTOL = 1e-16  # [s] root-finding tolerance inside a step (plus brentq's relative 4 eps: linear_ref.roots)


@dataclass(frozen=True)
class Event:
    """A change to mode (contact, stop) when every row of ``rows`` (k x 18) is < 0."""

    rows: np.ndarray
    contact: bool
    stop: str
    taylor: np.ndarray  # (k x TAYLOR_TERMS x 18): w M^j / j!
    slopes: np.ndarray  # (k x 2 x 18): w and w M, the function and its time derivative


@dataclass(frozen=True)
class Mode:
    """One linear mode for a step dt [s]."""

    contact: bool
    stop: str
    c: np.ndarray  # (13 x 6) and d (13 x 6): the outputs; A, B are m's top blocks
    d: np.ndarray
    phi: np.ndarray  # (6 x 6) and gamma (6 x 12): x[k+1] = phi x[k] + gamma (u[k], u' on the step)
    gamma: np.ndarray
    m: np.ndarray  # (18 x 18) the augmented matrix
    substep: float  # [s], nsub of them per dt
    nsub: int
    step_map: np.ndarray  # expm(m substep)
    taylor: np.ndarray  # (TAYLOR_TERMS x 18 x 18): m^j / j!
    events: tuple[Event, ...]  # the ways out of this mode


def _rows(params: QuarterCarParams) -> dict[str, np.ndarray]:
    """Switching observables as rows over z (18,), all in metres."""
    e = np.eye(NZ)
    one = e[NX + CONST]
    comp = e[NX + ROAD] - e[ZW] + params.static_deflections["tyre"] * one  # static_tyre_defl + road - wheel
    rate = e[NX + ROAD_VEL] - e[VW]  # its rate road_vel - wheel_vel
    force = comp + (params.c_tyre / params.k_tyre) * rate  # total tyre force / k_tyre
    return {"comp": comp, "force": force, "ext": e[ZB] - e[ZW], "one": one}  # ext: body - wheel from static


def observable(params: QuarterCarParams, name: str) -> np.ndarray:
    """Row (18,) over z of "gap" (-compression) [m] or a stop's travel past its clearance,
    "bump" / "rebound" [m]."""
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
        specs.append((np.array([r["force"]]), False, stop))
    else:  # landing when the tyre is pressed and would push: compression and force > 0
        specs.append((np.array([-r["comp"]] + ([-r["force"]] if p.c_tyre > 0 else [])), True, stop))
    if stop != "none":  # the engaged stop releases when its travel returns to 0
        return specs + [(np.array([observable(p, stop)]), contact, "none")]
    return specs + [(np.array([-observable(p, name)]), contact, name) for name in ("bump", "rebound")
                    if math.isfinite(getattr(p, f"{name}_clearance"))]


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
        masses = np.array([[p.m_body], [p.m_wheel]])
        a[4:6, 1:3] += np.array([[-k, k], [k, -k]]) / masses  # the body and wheel accelerations
        b[4:6, CONST] += np.array([offset, -offset]) / masses[:, 0]
    acc = slice(OUTPUT_NAMES.index("seat_acc"), OUTPUT_NAMES.index("wheel_acc") + 1)
    c[acc], d[acc] = a[3:], b[3:]
    return a, b, c, d


@functools.lru_cache(maxsize=64)
def mode(params: QuarterCarParams, dt: float, contact: bool, stop: str) -> Mode:
    """The mode (contact, stop) of params discretised for step dt [s] (cached)."""
    import scipy.linalg  # here: importing linear_ref needs no SciPy (0.12 s; qc_mujoco's recording writer)

    a, b, c, d = _matrices(params, contact, stop)
    m = np.zeros((NZ, NZ))
    m[:NX, :NX], m[:NX, NX:NX + NU], m[NX:NX + NU, NX + NU:] = a, b, np.eye(NU)
    step = scipy.linalg.expm(m * dt)  # its top rows: phi and gamma (the first-order hold's exact step)
    balanced = scipy.linalg.matrix_balance(m, permute=False)[0]
    nsub = max(1, math.ceil(np.linalg.norm(balanced, 1) * dt / _SUBSTEP_NORM))
    substep = dt / nsub
    powers = np.empty((TAYLOR_TERMS, NZ, NZ))
    powers[0] = np.eye(NZ)
    for j in range(1, TAYLOR_TERMS):
        powers[j] = powers[j - 1] @ m / j
    events = tuple(Event(rows, to_contact, to_stop, np.einsum("kz,jzy->kjy", rows, powers),
                         np.stack([rows, rows @ m], axis=1))
                   for rows, to_contact, to_stop in _event_specs(params, contact, stop))
    return Mode(contact, stop, c, d, step[:NX, :NX], step[:NX, NX:], m, substep, nsub,
                scipy.linalg.expm(m * substep), powers, events)


def advance(md: Mode, z0: np.ndarray, s: float) -> np.ndarray:
    """z (18,) after time s [s] (0 <= s <= a few dt) in mode md from z0."""
    z = z0
    while s > md.substep:
        z, s = md.step_map @ z, s - md.substep
    series = md.taylor @ z  # (TAYLOR_TERMS x 18): m^j z / j!, summed by Horner's rule
    out = series[-1].copy()
    for c in series[-2::-1]:
        out = out * s + c
    return out


def _poly(c, s: float) -> float:
    v = 0.0
    for ci in reversed(c):
        v = v * s + ci
    return v


def _root(c, lo: float, hi: float) -> float:
    return brentq(lambda s: _poly(c, s), lo, hi, xtol=_XTOL)


def _monotone_pieces(c, lo: float, hi: float) -> list[float]:
    """Break points lo < ... < hi between which the polynomial c is monotone."""
    c1 = [j * c[j] for j in range(1, len(c))]  # the derivatives' coefficients
    c2 = [j * c1[j] for j in range(1, len(c1))]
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
    """Intervals of [lo, hi] where the polynomial c is < 0; clamp: a value at lo within
    START_TOL below 0 counts as 0 (a mode starting on its own boundary)."""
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
    return [(max(u0, u1), min(v0, v1)) for u0, v0 in a for u1, v1 in b if max(u0, u1) <= min(v0, v1)]


def first_event(md: Mode, z0: np.ndarray, lo: float, hi: float, *, from_event: bool):
    """The earliest (s, event), lo <= s <= hi [s] local time from z0 (18,) at s = 0, or None.
    from_event: the mode starts at lo on a boundary (within START_TOL below 0 counts as 0)."""
    best = None
    for p0, zp, a, b in _pieces(md, z0, lo, hi):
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


def _pieces(md: Mode, z0: np.ndarray, lo: float, hi: float):
    """(start p0 [s], z there, local bounds a, b [s]) of each sub-step overlapping [lo, hi]."""
    z = z0
    for piece in range(md.nsub):
        p0, p1 = piece * md.substep, (piece + 1) * md.substep
        if p0 > hi:  # the sub-steps are in time order
            return
        if p1 >= lo:
            yield p0, z, max(lo, p0) - p0, min(hi, p1) - p0
        z = md.step_map @ z


def segment_max(md: Mode, z0: np.ndarray, row: np.ndarray, lo: float, hi: float) -> float:
    """max over lo <= s <= hi of row . z(s) in mode md, z(0) = z0 (local time s [s])."""
    best = -math.inf
    taylor = np.einsum("z,jzy->jy", row, md.taylor)
    for _, z, a, b in _pieces(md, z0, lo, hi):
        c = (taylor @ z).tolist()
        best = max(best, *(_poly(c, s) for s in _monotone_pieces(c, a, b)))
    return best


def unsafe_start(md: Mode, z: np.ndarray) -> bool:
    """True if md is not valid at z (18,): some event's rows are all < 0 there."""
    return any(bool(np.all(ev.rows @ z < 0)) for ev in md.events)
