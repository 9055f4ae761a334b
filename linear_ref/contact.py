"""The exact piecewise-linear reference: the quarter car on a massless unilateral tyre.

The tyre pushes with F = max(0, k_tyre comp + c_tyre comp'), comp = static tyre deflection +
road - wheel_disp: on the road while comp > 0 and F > 0 (c_tyre = 0: iff comp > 0); stops add
an undamped k_stop x (travel past the clearance) between body and wheel. Each linear phase
(``linear_ref.switching``) is propagated exactly: the blocked recurrence from sample to sample,
the intra-step Taylor series where brentq finds a switch, in any step where a switching
function changes sign or may dip below 0 (flights shorter than a step are found; with c_tyre >
0 a FOH road's slope change can switch exactly at a sample). One BLAS thread: ~4x faster loaded."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from linear_ref import switching
from linear_ref.blas import one_blas_thread
from linear_ref.params import QuarterCarParams, check_params
from linear_ref.statespace import OUTPUT_NAMES
from linear_ref.simulate import (Response, _check_state, _check_time_grid, _copy_rows, _input_samples, _powers,
                                 forced_recurrence)
from linear_ref.switching import CONST, NU, NX, ROAD_VEL, Mode

__all__ = ["Flight", "StopContact", "ContactResponse", "simulate_contact"]

_FIRST_CHUNK = 256  # steps propagated at once after a switch (most flights are shorter), then x4
_SLAB = 4096  # steps whose switching functions are evaluated at once (small temporaries)
_AT_SAMPLE = np.arange(NU) != ROAD_VEL  # the inputs a step's end shares with the next sample
_MAX_EVENTS_PER_STEP = 32  # more means chattering on a grazing contact (an internal error)


@dataclass(frozen=True)
class Flight:
    """One flight of the tyre."""

    lift_off_s: float  # when the tyre force reached 0 (t[0] if airborne from the start)
    landing_s: float | None  # None if still airborne at the end
    max_gap_m: float  # max of wheel_disp - road - static tyre deflection (> 0 unless damping lifts)


@dataclass(frozen=True)
class StopContact:
    """One engagement of a suspension stop."""

    stop: str  # "bump" (compression past bump_clearance) or "rebound" (extension)
    start_s: float  # when the travel passed the clearance (t[0] if engaged from the start)
    end_s: float | None  # when it came back; None if still engaged at the end
    max_travel_m: float  # the largest travel past the clearance


@dataclass(frozen=True, kw_only=True)
class ContactResponse(Response):
    """A Response on the unilateral tyre plus in_contact (N,) bool, flights and stop_contacts
    (in time order). Each sample has the outputs and contact of the phase starting there (the
    last: the phase ending there); tyre_force [N] is total minus static load, exactly
    -static_tyre_load while airborne; tyre_defl stays wheel - road [m]; accelerations include
    the stop forces."""

    in_contact: np.ndarray
    flights: tuple[Flight, ...] = ()
    stop_contacts: tuple[StopContact, ...] = ()


def _tracked(md: Mode) -> list[str]:
    """What is open while in md: "gap" when airborne, the engaged stop's name."""
    return (["gap"] if not md.contact else []) + ([md.stop] if md.stop != "none" else [])


class _Episodes:
    """Flights ("gap") and stop engagements as they open and close, with their running maxima."""

    def __init__(self, params: QuarterCarParams, dt: float):
        self.dt = dt
        names = ("gap",) + tuple(stop for stop in ("bump", "rebound")
                                 if math.isfinite(getattr(params, f"{stop}_clearance")))
        self.rows = {name: switching.observable(params, name) for name in names}
        self.open: dict[str, list] = {}  # name -> [start_s, max]
        self.flights: list[Flight] = []
        self.stops: list[StopContact] = []

    def switch(self, old: Mode | None, new: Mode, time: float, z: np.ndarray):
        """At time [s], z (18,): close what old (None: the start) had open and new has not."""
        for name in set(_tracked(old) if old else ()) - set(_tracked(new)):
            self._close(name, time)
        for name in _tracked(new):
            self.open.setdefault(name, [time, float(self.rows[name] @ z)])

    def _close(self, name: str, time: float | None):
        start, peak = self.open.pop(name)
        if name == "gap":
            self.flights.append(Flight(lift_off_s=start, landing_s=time, max_gap_m=peak))
        else:
            self.stops.append(StopContact(stop=name, start_s=start, end_s=time, max_travel_m=peak))

    def samples(self, md: Mode, xs: np.ndarray, zin: np.ndarray):
        """Maxima over whole steps in md: states xs ((K+1) x 6), inputs zin ((K+1) x 12) (_ends)."""
        for name in _tracked(md):
            row = self.rows[name]
            a, b = _ends(_row_parts(np.stack([row, row @ md.m])), xs, zin)
            peak = max(a[0].max(), b[0].max())
            for i in np.flatnonzero((a[1] > 0) & (b[1] < 0)):  # an interior maximum
                z = np.concatenate([xs[i], zin[i]])
                peak = max(peak, switching.segment_max(md, z, row, 0.0, self.dt))
            self.open[name][1] = max(self.open[name][1], float(peak))

    def segment(self, md: Mode, z: np.ndarray, length: float):
        """Part of a step in md: [0, length] [s] from z (18,)."""
        for name in _tracked(md):
            peak = switching.segment_max(md, z, self.rows[name], 0.0, length)
            self.open[name][1] = max(self.open[name][1], peak)

    def finish(self):
        for name in list(self.open):
            self._close(name, None)
        return (tuple(sorted(self.flights, key=lambda f: f.lift_off_s)),
                tuple(sorted(self.stops, key=lambda s: s.start_s)))


def _initial_mode(params: QuarterCarParams, dt: float, z: np.ndarray) -> Mode:
    """The mode valid at z (18,): in contact if the tyre is pressed and pushes; a stop past its clearance."""
    ext = z[switching.ZB] - z[switching.ZW]
    stop = "bump" if ext < -params.bump_clearance else "rebound" if ext > params.rebound_clearance else "none"
    airborne = switching.mode(params, dt, False, stop)  # valid unless the tyre is pressed and pushes
    return switching.mode(params, dt, True, stop) if switching.unsafe_start(airborne, z) else airborne


class _Phase:
    """One mode's states from any sample k and state x there: its solution P from where it
    was first entered (extended in doubling blocks) plus the free response phi^m (x - P[k]).
    P grows as free fall (~g t^2 / 2) in flight: the cancellation costs ~1e-13 m after 10 s."""

    def __init__(self, md: Mode, zin: np.ndarray, k: int, x: np.ndarray):
        self.md, self.zin, self.start = md, zin, k  # zin (N x 12): z's inputs at the samples
        self.particular = np.asarray(x, dtype=float)[None]  # P at samples start, start + 1, ...
        self.powers = _powers(md.phi.T, math.isqrt(len(zin)) + 2)  # (phi^T)^j for the free response

    def states(self, k: int, x: np.ndarray, steps: int, out: np.ndarray):
        """States ((steps + 1) x 6) at samples k .. k + steps from x at k (read only), and
        whether they were written to out (rows k ..; >= steps + isqrt(steps + 1) of them):
        the free response goes there, not to a temporary copied afterwards."""
        have = self.start + len(self.particular) - 1
        if k + steps > have:  # extend P to k + steps at least, doubling its length within the horizon
            last = min(len(self.zin) - 1, max(k + steps, self.start + 2 * len(self.particular)))
            more = forced_recurrence(self.md.phi, self.md.gamma, self.zin[have:last], self.particular[-1])
            self.particular = np.concatenate([self.particular, more[1:]]) if have > self.start else more
        off = k - self.start
        part = self.particular[off:off + steps + 1]
        d = x - part[0]
        if not d.any():
            return part, False
        block = math.isqrt(steps + 1)  # d^T (phi^T)^(b L + i) from powers of phi^L and phi^1 .. phi^L
        starts = d @ _powers(self.powers[block], -(-(steps + 1) // block))  # (nblocks x 6)
        free = out[:len(starts) * block]
        np.matmul(starts, self.powers[:block].transpose(1, 0, 2).reshape(NX, block * NX),
                  out=free.reshape(len(starts), block * NX))
        return np.add(part, free[:steps + 1], out=free[:steps + 1]), True


def _row_parts(rows: np.ndarray):
    """rows (r x 18) split as _ends uses them (once per search, not per slab)."""
    return rows[:, :NX], rows[:, NX:NX + NU] * _AT_SAMPLE, rows[:, NX + NU:], rows[:, NX + ROAD_VEL, None]


def _ends(parts, xs: np.ndarray, zin: np.ndarray):
    """rows (r x 18, as _row_parts) applied to z at the start and the end of each step, (r x K)
    each, from xs ((K+1) x 6) and zin ((K+1) x 12; road_vel at a step's end is still the step's slope)."""
    on_x, on_u, on_rate, on_slope = parts
    at_sample = on_x @ xs.T + on_u @ zin[:, :NU].T
    on_step = on_rate @ zin[:-1, NU:].T + on_slope * zin[:-1, ROAD_VEL]
    return at_sample[:, :-1] + on_step, at_sample[:, 1:] + on_step


def _candidates(md: Mode, xs: np.ndarray, zin: np.ndarray, dt: float):
    """Steps where an event of md may happen (states xs ((K+1) x 6), zin ((K+1) x 12)), in order,
    found slab by slab as asked for: every row of the event < 0 at an end or possibly at an interior
    minimum, bounded by the end tangents extended over twice the step (margin for varying curvature).
    The tangent test runs only where g' turns from < 0 to > 0 (a few steps in a period) and a
    one-row event (most) stays 1-D: a 4096-step slab costs ~30 us of calls plus ~25 ns a step."""
    events = [_row_parts(ev.slopes.reshape(-1, switching.NZ)) for ev in md.events]  # g, g' of each row
    for first in range(0, len(zin) - 1, _SLAB):
        flags = None
        for parts in events:
            ga, gb = _ends(parts, xs[first:first + _SLAB + 1], zin[first:first + _SLAB + 1])
            if len(ga) == 2:
                g_a, d_a, g_b, d_b = ga[0], ga[1], gb[0], gb[1]
            else:
                g_a, d_a, g_b, d_b = ga[0::2], ga[1::2], gb[0::2], gb[1::2]
            below = (g_a < 0) | (g_b < 0)
            turn = np.nonzero((d_a < 0) & (d_b > 0))
            below[turn] |= (g_a[turn] + 2 * d_a[turn] * dt < 0) | (g_b[turn] - 2 * d_b[turn] * dt < 0)
            if below.ndim > 1:
                below = below.all(axis=0)
            flags = below if flags is None else flags | below
        yield from first + np.flatnonzero(flags)


@one_blas_thread
def simulate_contact(params: QuarterCarParams, t, *, road=None, forces=None,
                     initial_state=None) -> ContactResponse:
    """Exact ContactResponse on the unilateral tyre (and stops) to the inputs of
    ``simulate(..., hold="foh")`` (road: the enveloped road [m]); the phase at t[0] is the one
    valid at initial_state. Flights and stop engagements are located to rounding error."""
    p = check_params(params)
    t, dt = _check_time_grid(t)
    inputs = _input_samples(t, dt, road, forces, "foh")
    x0 = _check_state("initial_state", initial_state)
    n = t.size
    zin = np.empty((n, 2 * NU))  # z's inputs at each sample: u (inputs, 1) and u' of the step from it
    _copy_rows(zin[:, :CONST], inputs)
    rate = np.diff(inputs, axis=0)
    rate /= dt
    _copy_rows(zin[:-1, NU:NU + CONST], rate)
    zin[:, CONST] = 1.0
    zin[:, NU + ROAD_VEL] = zin[:, NU + CONST] = zin[-1, NU:] = 0.0  # road_vel: the step's slope throughout

    padded = np.empty((n + math.isqrt(n) + 1, NX))  # room for _Phase.states' last block
    states = padded[:n]
    states[0] = x0
    z0 = np.concatenate([x0, zin[0]])
    md = _initial_mode(p, dt, z0)
    labels: list[tuple[int, Mode]] = [(0, md)]  # (first sample, mode), in order
    episodes = _Episodes(p, dt)
    episodes.switch(None, md, float(t[0]), z0)
    phases: dict[tuple[bool, str], _Phase] = {}  # (contact, stop) -> its phase
    k, x, chunk = 0, x0, n  # the whole horizon first: most runs have few switches
    while k < n - 1:
        end = min(n - 1, k + chunk)
        if (md.contact, md.stop) not in phases:
            phases[md.contact, md.stop] = _Phase(md, zin, k, x)
        xs, in_place = phases[md.contact, md.stop].states(k, x, end - k, padded[k:])
        zs = zin[k:end + 1]
        hit = None
        for i in _candidates(md, xs, zs, dt):
            z = np.concatenate([xs[i], zs[i]])
            found = switching.first_event(md, z, 0.0, dt, from_event=False)
            if found is not None:
                hit = (int(i), z, found)
                break
        whole = end - k if hit is None else hit[0]  # steps entirely in md
        if whole:
            episodes.samples(md, xs[:whole + 1], zs[:whole + 1])
        if in_place:  # rows past k + whole are rewritten by the next phases
            states[k] = x  # x itself, not x - P[k] + P[k]
        else:
            states[k + 1:k + whole + 1] = xs[1:whole + 1]
        if hit is None:
            k, x, chunk = end, xs[-1].copy(), 4 * chunk
            continue
        i, z, (s, event) = hit
        j = k + i
        md, z_end = _step_with_events(p, dt, episodes, labels, md, z, s, event, t[j], j)
        states[j + 1] = x = z_end[:NX]
        k, chunk = j + 1, _FIRST_CHUNK
        if (labels[-1][1].contact, labels[-1][1].stop) != (md.contact, md.stop):
            labels.append((k, md))
    flights, stops = episodes.finish()

    in_contact = np.empty(n, dtype=bool)
    outputs = np.empty((n, len(OUTPUT_NAMES)))
    for (first, m), (last, _) in zip(labels, labels[1:] + [(n, None)]):
        in_contact[first:last] = m.contact
        np.matmul(states[first:last], m.c.T, out=outputs[first:last])
        for a in range(first, last, _SLAB):  # u's part slab by slab: no (n x 13) temporary
            outputs[a:min(a + _SLAB, last)] += zin[a:min(a + _SLAB, last), :NU] @ m.d.T
    return ContactResponse(t=t, states=states, outputs=outputs, inputs=inputs, in_contact=in_contact,
                           flights=flights, stop_contacts=stops)


def _step_with_events(p, dt, episodes, labels, md, z, s, event, t_step, j):
    """Finish step j (from t_step [s], z (18,), mode md) whose first event is at local time
    s [s]: (the mode, z) at the step's end."""
    s_prev = 0.0
    for _ in range(_MAX_EVENTS_PER_STEP):
        z_event = switching.advance(md, z, s - s_prev)
        if s > s_prev:
            episodes.segment(md, z, s - s_prev)
        new = switching.mode(p, dt, event.contact, event.stop)
        episodes.switch(md, new, float(t_step + s), z_event)
        if s == 0.0:  # a switch at the sample itself: the sample belongs to the new phase
            if labels[-1][0] == j:
                labels[-1] = (j, new)
            else:
                labels.append((j, new))
        md, z, s_prev = new, z_event, s
        found = switching.first_event(md, z, 0.0, dt - s_prev, from_event=True)
        if found is None:
            if dt > s_prev:
                episodes.segment(md, z, dt - s_prev)
            return md, switching.advance(md, z, dt - s_prev)
        s, event = s_prev + found[0], found[1]
    raise RuntimeError(f"more than {_MAX_EVENTS_PER_STEP} switches in the step from t = {t_step} s "
                       f"(chattering on a grazing contact)")
