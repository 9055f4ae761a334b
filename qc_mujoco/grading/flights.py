"""Flights of the tyre: the engine's (from its sampled contact state) against the exact
reference's (``linear_ref.simulate_contact``). ``run_agreement`` is the one rule by which a
terrain run's flights are graded (the runner's and the contact convergence's)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from linear_ref import Flight
from qc_mujoco.grading.compare import LIFT_OFF_GAP_M, FlightSegments, flight_segments

# A reference flight this long, rising above LIFT_OFF_GAP_M, must be seen by the engine
# (issue #9): 1 ms is one default step of the coarsest scenario; the engine's static contact
# penetration is 31-39 um, so lower hops are below what it resolves.
MIN_FLIGHT_S = 1e-3
# Event times may differ by this many engine steps: contact state known at samples (1), the
# contact force's time constant of 2 steps (model.py: solref = 2 dt), RK4's stages (1) ...
FLIGHT_TIME_STEPS = 4
# ... and by no less than this whatever the step: the engine's own landing lag does not shrink with
# it (the 0.1 kg tread rings after lift-off and touches first: 0.25-0.55 ms at 31-68 us, README), so a
# tolerance of steps alone failed fine steps where coarser ones passed, the verdict flipping with the
# step's phase (bump_flights.py). 1 ms: 4 steps of the coarsest default step over terrain (0.25 ms).
MIN_TIME_TOLERANCE_S = 1e-3
# ... plus LIFT_OFF_GAP_M over the exact gap's rate there: a slow lift-off is ill-defined in
# time (ISO class D road, 30 m/s, 0.2 ms: errors of 0.5-1.1 ms are 0.32-0.44 mm over the rate).
MIN_GAP_RATE = 1e-3  # m/s: below this the event's time is not graded (a grazing touch)


@dataclass(frozen=True)
class FlightAgreement:
    """Do the engine's flights agree with the exact reference's? (Times [s].)"""

    engine_flights: tuple[Flight, ...]  # above lift_off_gap, at the engine's samples
    reference_flights: tuple[Flight, ...]  # all of them
    missed_flights: tuple[Flight, ...]  # >= MIN_FLIGHT_S, the engine never left the road (not even by um)
    spurious_flights: tuple[Flight, ...]  # the engine's >= MIN_FLIGHT_S where the reference stays on
    lift_off_time_error_s: float  # largest |engine - reference| over matched flights (nan: none)
    landing_time_error_s: float
    airborne_time_error_s: float  # engine less reference total, both over flights above lift_off_gap
    time_tolerance_s: float  # FLIGHT_TIME_STEPS steps, at least MIN_TIME_TOLERANCE_S; each event adds LIFT_OFF_GAP_M over its gap rate
    agree: bool  # nothing missed, spurious or late
    late_events: tuple = ()  # (what: 'lift-off' / 'landing', reference time, error, tolerance)
    graded_flights: int = 0  # reference flights >= MIN_FLIGHT_S rising above lift_off_gap


def engine_flights(t: np.ndarray, segments: FlightSegments) -> tuple[Flight, ...]:
    """The real flights of ``segments`` as Flight records on the sample grid ``t`` (N,)."""
    real = segments.real
    return tuple(Flight(float(t[a]), float(t[b]) if b < t.size else None, float(peak))
                 for a, b, peak in zip(segments.starts[real], segments.ends[real], segments.peak_gap_m[real]))


def agreement(t: np.ndarray, in_contact: np.ndarray, gap: np.ndarray, reference: tuple[Flight, ...], *,
              gap_rate: np.ndarray | None = None, lift_off_gap: float = LIFT_OFF_GAP_M) -> FlightAgreement:
    """FlightAgreement of the engine's (N,) in_contact and gap [m] on t [s] with the reference
    flights; gap_rate (N,) [m/s]: the exact gap's rate (None: tolerances of steps alone)."""
    t = np.asarray(t, dtype=float)
    dt, t_end = float(t[1] - t[0]), float(t[-1])
    tol = max(FLIGHT_TIME_STEPS * dt, MIN_TIME_TOLERANCE_S)
    seg = flight_segments(in_contact, gap, lift_off_gap=lift_off_gap)
    engine = engine_flights(t, seg)
    # Every separation of the engine, however small: a reference flight it overlaps is seen.
    separations = [(float(t[a]), float(t[min(b, t.size - 1)])) for a, b in zip(seg.starts, seg.ends)]

    def end(f: Flight) -> float:  # airborne at the end: until the end of the record
        return t_end if f.landing_s is None else f.landing_s

    def tolerance(at: float) -> float:
        rate = math.inf if gap_rate is None else abs(float(np.interp(at, t, gap_rate)))
        return math.inf if rate < MIN_GAP_RATE else tol + lift_off_gap / rate

    def graded(f: Flight) -> bool:
        return end(f) - f.lift_off_s >= MIN_FLIGHT_S and f.max_gap_m > lift_off_gap

    missed, late, errors = [], [], {"lift-off": [], "landing": []}
    for f in reference:
        seen = [(a, b) for a, b in separations if a <= end(f) + dt and f.lift_off_s <= b + dt]
        if not seen:
            missed += [f] if graded(f) else []
            continue
        events = [("lift-off", f.lift_off_s, abs(seen[0][0] - f.lift_off_s))]
        engine_lands = seen[-1][1] < t_end  # the engine's last separation here ends before the record
        if f.landing_s is not None or engine_lands:  # where one side lands, the other is late to t_end
            events.append(("landing", f.landing_s if f.landing_s is not None else seen[-1][1],
                           abs((seen[-1][1] if engine_lands else t_end) - end(f))))
        for what, at, err in events:
            errors[what].append(err)
            if err > (bound := tolerance(at)):
                late.append((what, at, err, bound))
    spurious = tuple(e for e in engine if end(e) - e.lift_off_s >= MIN_FLIGHT_S and not any(
        e.lift_off_s <= end(f) + dt and f.lift_off_s <= end(e) + dt for f in reference))
    lift, land = (max(errors[what]) if errors[what] else math.nan for what in ("lift-off", "landing"))
    # Both totals by the same rule: flights rising above lift_off_gap.
    airborne = (sum(end(e) - e.lift_off_s for e in engine)
                - sum(end(f) - f.lift_off_s for f in reference if f.max_gap_m > lift_off_gap))
    return FlightAgreement(engine, tuple(reference), tuple(missed), spurious, lift, land, float(airborne),
                           tol, not missed and not spurious and not late, tuple(late),
                           sum(graded(f) for f in reference))


def run_agreement(t: np.ndarray, gap: np.ndarray, reference) -> FlightAgreement:
    """A terrain run's agreement with ``reference`` (a ContactResponse on t (N,) [s]): on the
    road where the massless-tyre gap (N,) [m] (runner.massless_gap) is <= 0; the gap rate is
    the reference's wheel_vel - road_vel."""
    gap = np.asarray(gap, dtype=float)
    return agreement(t, gap <= 0.0, np.maximum(gap, 0.0), reference.flights,
                     gap_rate=reference["wheel_vel"] - reference["road_vel"])
