"""Flights of the tyre: the engine's (from its sampled contact state) against the exact
reference's (located to round-off by ``linear_ref.simulate_contact``).

Everything here works on plain arrays and ``linear_ref`` records, so it knows nothing of
MuJoCo. :func:`run_agreement` is the one rule by which a terrain run's flights are graded
(the runner's, and the contact convergence's on the same runs).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from linear_ref import Flight
from qc_mujoco.grading.compare import LIFT_OFF_GAP_M, FlightSegments, flight_segments

# A reference flight this long or longer, rising above the lift-off gap, must be seen by the
# engine (issue #9's rule, with the height rule that tells the engine's flights from chatter
# applied to the reference's too): a millisecond is one default step of the coarsest
# scenario, and 0.1 mm is compare.LIFT_OFF_GAP_M (the engine's static contact penetration is
# 31-39 um, so lower hops are below what it resolves).
MIN_FLIGHT_S = 1e-3
# Lift-off and landing times may differ by this many engine steps: the engine knows its
# contact state only at samples (one step), its contact force builds up over its time
# constant of two steps (model.py: solref = 2 dt), and RK4 evaluates the contact at the
# step's stages, so a switch can show one step late (one step more) ...
FLIGHT_TIME_STEPS = 4
# ... plus the time the gap takes to open or close by the height at which flights are
# resolved (LIFT_OFF_GAP_M) at the rate it does so in the exact reference: a tyre leaving
# the road slowly has an ill-defined lift-off time. Measured on an ISO class D road at
# 30 m/s (0.2 ms): lift-off time errors of 0.5-1.1 ms are 0.32-0.44 mm over the rate.
MIN_GAP_RATE = 1e-3  # m/s: below this the event's time is not graded (a grazing touch)


@dataclass(frozen=True)
class FlightAgreement:
    """Do the engine's flights agree with the exact reference's?

    Attributes:
      engine_flights: the engine's flights (tread more than lift_off_gap above the road),
        lift-off and landing at the engine's samples [s], landing None if still airborne.
      reference_flights: the exact reference's flights [s] (all of them).
      missed_flights: reference flights of at least MIN_FLIGHT_S during which the engine
        never left the road (not even by micrometres).
      spurious_flights: engine flights of at least MIN_FLIGHT_S during which the exact
        reference's tyre never left the road.
      lift_off_time_error_s: largest |engine - reference| lift-off time over matched
        flights [s] (nan if none matched).
      landing_time_error_s: the same for landings [s] (nan if none matched with landings).
      late_events: the events whose time error exceeds their own tolerance, as
        (what, reference time [s], error [s], tolerance [s]) with what 'lift-off'/'landing'.
      airborne_time_error_s: engine's total airborne time less the reference's, both over
        flights rising above lift_off_gap [s].
      time_tolerance_s: the step part of every event's tolerance (FLIGHT_TIME_STEPS engine
        steps) [s]; an event's own tolerance adds LIFT_OFF_GAP_M over the exact reference's
        gap rate at that event.
      agree: no missed or spurious flight and no late event.
      graded_flights: how many reference flights are long and high enough to be graded
        (at least MIN_FLIGHT_S, above lift_off_gap).
    """

    engine_flights: tuple[Flight, ...]
    reference_flights: tuple[Flight, ...]
    missed_flights: tuple[Flight, ...]
    spurious_flights: tuple[Flight, ...]
    lift_off_time_error_s: float
    landing_time_error_s: float
    airborne_time_error_s: float
    time_tolerance_s: float
    agree: bool
    late_events: tuple = ()
    graded_flights: int = 0


def engine_flights(t: np.ndarray, segments: FlightSegments) -> tuple[Flight, ...]:
    """The real flights of ``segments`` as Flight records on the sample grid ``t`` (N,)."""
    out = []
    for a, b, peak in zip(segments.starts[segments.real], segments.ends[segments.real],
                          segments.peak_gap_m[segments.real]):
        out.append(Flight(float(t[a]), float(t[b]) if b < t.size else None, float(peak)))
    return tuple(out)


def _duration(f: Flight, t_end: float) -> float:
    return (t_end if f.landing_s is None else f.landing_s) - f.lift_off_s


def _overlaps(a0: float, a1: float, b0: float, b1: float, slack: float) -> bool:
    return a0 <= b1 + slack and b0 <= a1 + slack


def agreement(t: np.ndarray, in_contact: np.ndarray, gap: np.ndarray, reference: tuple[Flight, ...], *,
              gap_rate: np.ndarray | None = None, lift_off_gap: float = LIFT_OFF_GAP_M) -> FlightAgreement:
    """Match the engine's contact record ((N,) in_contact, gap [m] on t [s]) with the exact
    reference's ``flights``: see FlightAgreement for the rules. ``gap_rate`` (N,) [m/s]: how
    fast the exact reference's tyre-road gap changes (wheel_vel - road_vel); without it an
    event's tolerance is the step part alone."""
    t = np.asarray(t, dtype=float)
    dt = float(t[1] - t[0])
    t_end = float(t[-1])
    tol = FLIGHT_TIME_STEPS * dt
    seg = flight_segments(in_contact, gap, lift_off_gap=lift_off_gap)
    engine = engine_flights(t, seg)
    # Every separation of the engine, however small: a reference flight it overlaps is seen.
    separations = [(float(t[a]), float(t[min(b, t.size - 1)])) for a, b in zip(seg.starts, seg.ends)]

    def tolerance(at: float) -> float:
        if gap_rate is None:
            return tol
        rate = abs(float(np.interp(at, t, gap_rate)))
        return math.inf if rate < MIN_GAP_RATE else tol + lift_off_gap / rate

    def graded(f: Flight) -> bool:
        return _duration(f, t_end) >= MIN_FLIGHT_S and f.max_gap_m > lift_off_gap

    missed, lift_err, land_err, late = [], [], [], []
    for f in reference:
        f_end = t_end if f.landing_s is None else f.landing_s
        seen = [s for s in separations if _overlaps(s[0], s[1], f.lift_off_s, f_end, dt)]
        if not seen:
            if graded(f):
                missed.append(f)
            continue
        events = [("lift-off", f.lift_off_s, abs(seen[0][0] - f.lift_off_s), lift_err)]
        engine_lands = seen[-1][1] < t_end  # the engine's last separation here ends before the record
        if f.landing_s is not None or engine_lands:
            # Where only one side lands, the other is at least until the end of the record late.
            engine_landing = seen[-1][1] if engine_lands else t_end
            at = f.landing_s if f.landing_s is not None else engine_landing
            reference_landing = f.landing_s if f.landing_s is not None else t_end
            events.append(("landing", at, abs(engine_landing - reference_landing), land_err))
        for what, at, err, errors in events:
            errors.append(err)
            bound = tolerance(at)
            if err > bound:
                late.append((what, at, err, bound))
    spurious = tuple(
        e for e in engine
        if _duration(e, t_end) >= MIN_FLIGHT_S and not any(
            _overlaps(e.lift_off_s, t_end if e.landing_s is None else e.landing_s,
                      f.lift_off_s, t_end if f.landing_s is None else f.landing_s, dt) for f in reference))
    lift = max(lift_err) if lift_err else math.nan
    land = max(land_err) if land_err else math.nan
    # Both totals by the same rule: flights rising above lift_off_gap.
    airborne = (sum(_duration(e, t_end) for e in engine)
                - sum(_duration(f, t_end) for f in reference if f.max_gap_m > lift_off_gap))
    agree = not missed and not spurious and not late
    return FlightAgreement(engine, tuple(reference), tuple(missed), spurious, lift, land, float(airborne), tol, agree,
                           tuple(late), sum(graded(f) for f in reference))


def run_agreement(t: np.ndarray, gap: np.ndarray, reference) -> FlightAgreement:
    """A terrain run graded against ``reference`` (linear_ref.ContactResponse on t (N,) [s]):
    the engine is on the road where its massless-tyre gap (N,) [m] (runner.massless_gap,
    clipped at zero or not) is not above it, and an event's tolerance adds LIFT_OFF_GAP_M over
    the rate at which the exact tyre-road gap opens or closes there (wheel_vel - road_vel)."""
    gap = np.asarray(gap, dtype=float)
    gap_rate = reference["wheel_vel"] - reference["road_vel"]
    return agreement(t, gap <= 0.0, np.maximum(gap, 0.0), reference.flights, gap_rate=gap_rate)
