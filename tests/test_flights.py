"""Engine flights against the exact reference's, on hand-made contact records with known answers."""

import math

import numpy as np
import pytest

from linear_ref import Flight
from qc_mujoco.grading import flights

DT = 1e-3
T = np.arange(0, 1.0 + DT / 2, DT)  # 1001 samples at 1 ms


def _record(*spans, gap=2e-3):
    """in_contact and gap with the tyre off the road on each (start, end) span of seconds."""
    in_contact = np.ones(T.size, bool)
    g = np.zeros(T.size)
    for a, b in spans:
        k = (T >= a - 1e-12) & (T < b - 1e-12)
        in_contact[k] = False
        g[k] = gap
    return in_contact, g


def test_matching_flights_agree_and_times_are_measured():
    in_contact, gap = _record((0.300, 0.350))
    ref = (Flight(0.3004, 0.3497, 2.1e-3),)
    a = flights.agreement(T, in_contact, gap, ref)
    assert a.agree and not a.missed_flights and not a.spurious_flights
    assert a.lift_off_time_error_s == pytest.approx(0.4e-3, abs=1e-9)
    assert a.landing_time_error_s == pytest.approx(0.3e-3, abs=1e-9)
    # engine 50 ms airborne (samples 300..349, landing at sample 350), reference 49.3 ms
    assert a.airborne_time_error_s == pytest.approx(0.7e-3, abs=1e-9)
    (e,) = a.engine_flights
    assert (e.lift_off_s, e.landing_s, e.max_gap_m) == pytest.approx((0.3, 0.35, 2e-3), abs=1e-12)
    assert a.time_tolerance_s == pytest.approx(flights.FLIGHT_TIME_STEPS * DT)


def test_a_missed_flight_of_a_millisecond_or_more_fails():
    in_contact, gap = _record()
    a = flights.agreement(T, in_contact, gap, (Flight(0.5, 0.5 + flights.MIN_FLIGHT_S, 1e-3),))
    assert not a.agree and len(a.missed_flights) == 1
    # A shorter one the engine cannot be asked to see.
    b = flights.agreement(T, in_contact, gap, (Flight(0.5, 0.5 + 0.5 * flights.MIN_FLIGHT_S, 1e-6),))
    assert b.agree and not b.missed_flights


def test_chatter_overlapping_a_reference_flight_counts_as_seen():
    in_contact, gap = _record((0.500, 0.503), gap=20e-6)  # below the 0.1 mm lift-off gap
    a = flights.agreement(T, in_contact, gap, (Flight(0.5002, 0.5028, 15e-6),))
    assert not a.missed_flights and a.engine_flights == () and a.agree


def test_late_lift_off_beyond_the_tolerance_fails():
    late = (flights.FLIGHT_TIME_STEPS + 2) * DT
    in_contact, gap = _record((0.300 + late, 0.400))
    a = flights.agreement(T, in_contact, gap, (Flight(0.300, 0.400, 3e-3),))
    assert not a.agree and a.lift_off_time_error_s == pytest.approx(late, abs=1e-9)


def test_a_spurious_engine_flight_fails_and_one_still_airborne_has_no_landing():
    in_contact, gap = _record((0.9, 1.1))
    a = flights.agreement(T, in_contact, gap, ())
    assert not a.agree and len(a.spurious_flights) == 1
    assert a.engine_flights[0].landing_s is None and math.isnan(a.landing_time_error_s)


def test_a_slowly_opening_gap_widens_that_events_tolerance():
    # 0.2 ms steps: the step part of the tolerance is 1 ms (4 x 0.2 = 0.8 ms, raised to
    # MIN_TIME_TOLERANCE_S). A lift-off 1.6 ms late is beyond it when the exact gap opens at
    # 1 m/s (0.1 mm / 1 m/s adds 0.1 ms) and within it when it opens at 0.05 m/s (adds 2 ms):
    # a slow lift-off has an ill-defined time.
    dt = 2e-4
    t = np.arange(0, 1.0 + dt / 2, dt)
    in_contact = ~((t >= 0.3016 - 1e-12) & (t < 0.4))
    gap = np.where(in_contact, 0.0, 3e-3)
    ref = (Flight(0.300, 0.400, 3e-3),)
    fast = flights.agreement(t, in_contact, gap, ref, gap_rate=np.full(t.size, 1.0))
    slow = flights.agreement(t, in_contact, gap, ref, gap_rate=np.full(t.size, 0.05))
    assert not fast.agree and slow.agree and slow.late_events == ()
    ((what, at, err, tol),) = fast.late_events
    assert what == "lift-off" and at == 0.300
    assert err == pytest.approx(1.6e-3, abs=1e-9)
    assert tol == pytest.approx(flights.MIN_TIME_TOLERANCE_S + 1e-4 / 1.0, rel=1e-9)


def test_a_reference_hop_below_the_lift_off_gap_need_not_be_seen():
    in_contact, gap = _record()
    hop = flights.agreement(T, in_contact, gap, (Flight(0.5, 0.5015, 0.08e-3),))  # 1.5 ms, 0.08 mm
    assert hop.agree and not hop.missed_flights


def test_a_landing_on_one_side_only_is_graded():
    # The reference lands at 0.8 s; the engine is still airborne when the record ends at 1 s:
    # its landing is at least 0.2 s late. And the other way round.
    in_contact, gap = _record((0.300, 1.1))
    late = flights.agreement(T, in_contact, gap, (Flight(0.3002, 0.8, 3e-3),))
    assert not late.agree and late.landing_time_error_s == pytest.approx(0.2, abs=1e-9)
    in_contact, gap = _record((0.300, 0.600))
    early = flights.agreement(T, in_contact, gap, (Flight(0.3002, None, 3e-3),))
    assert not early.agree and early.landing_time_error_s == pytest.approx(0.4, abs=1e-9)
    assert [e[0] for e in early.late_events] == ["landing"]


def test_graded_flights_count_only_long_high_ones():
    in_contact, gap = _record((0.300, 0.350))
    ref = (Flight(0.3002, 0.3497, 2e-3), Flight(0.7, 0.7015, 0.05e-3), Flight(0.9, 0.9005, 1e-3))
    assert flights.agreement(T, in_contact, gap, ref).graded_flights == 1


class _Reference(dict):
    """The two channels and the flights of an exact reference (linear_ref.ContactResponse)."""

    def __init__(self, flights_, **channels):
        super().__init__(channels)
        self.flights = flights_


def test_a_run_is_graded_on_its_massless_gap_with_the_references_gap_rate():
    # The massless-tyre gap: negative (pressing) on the road, 3 mm off it from 0.3016 s; the
    # exact reference lifts off at 0.300 s as its gap opens at 0.05 m/s (wheel 0.05 m/s up
    # on a flat road): 1.6 ms late is within 1 ms (4 steps, 0.8 ms, at least 1 ms) + 0.1 mm / 0.05 m/s (2 ms).
    dt = 2e-4
    t = np.arange(0, 1.0 + dt / 2, dt)
    off = (t >= 0.3016 - 1e-12) & (t < 0.4)
    gap = np.where(off, 3e-3, -35e-6)
    ref = _Reference((Flight(0.300, 0.400, 3e-3),), wheel_vel=np.full(t.size, 0.05), road_vel=np.zeros(t.size))
    a = flights.run_agreement(t, gap, ref)
    assert a.agree and a.lift_off_time_error_s == pytest.approx(1.6e-3, abs=1e-9)
    assert a == flights.run_agreement(t, np.maximum(gap, 0.0), ref)  # clipped or not, the same
    # The same record against a gap opening at 1 m/s: late by more than 1 + 0.1 ms.
    fast = flights.run_agreement(t, gap, _Reference(ref.flights, wheel_vel=np.ones(t.size), road_vel=np.zeros(t.size)))
    ((what, _, _, tol),) = fast.late_events
    assert what == "lift-off" and tol == pytest.approx(flights.MIN_TIME_TOLERANCE_S + 1e-4, rel=1e-9)


@pytest.mark.parametrize("dt, tolerance", [(5e-5, 1e-3), (2.5e-4, 1e-3), (1e-3, 4e-3)],
                         ids=["50us", "250us", "1ms"])
def test_the_time_tolerance_is_four_steps_and_never_below_a_millisecond(dt, tolerance):
    """A fine step is held to what the coarsest default step is (4 x 0.25 ms): the engine's own
    landing lag does not shrink with the step, so a tolerance of steps alone failed fine steps."""
    t = np.arange(0.0, 1.0, dt)
    for late, on_time in ((math.floor(0.8 * tolerance / dt) * dt, True), (math.ceil(1.2 * tolerance / dt) * dt, False)):
        in_contact = ~((t >= 0.3 + late - 1e-12) & (t < 0.4))
        gap = np.where(in_contact, 0.0, 3e-3)
        a = flights.agreement(t, in_contact, gap, (Flight(0.3, 0.4, 3e-3),))
        assert a.time_tolerance_s == pytest.approx(tolerance)
        assert a.agree is on_time, (dt, late)
        assert a.lift_off_time_error_s == pytest.approx(late, abs=1e-9)  # lifting off on a sample
