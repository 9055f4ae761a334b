"""Contact convergence: MuJoCo over terrain against the exact contact reference."""

import dataclasses

import numpy as np
import pytest

from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses import validation
from qc_mujoco.analyses.validation.config import ContactCase

# The lift-off pothole (0.1 m deep, 0.6 m long, 5 m/s) for one car at three timesteps:
# the fewest the order fit takes (MIN_FIT_POINTS).
LIFT_OFF = dataclasses.replace(validation.config.LIFT_OFF_POTHOLE, timesteps=(1e-3, 5e-4, 2.5e-4))
CONFIG = validation.QUICK.replace(name="contact", contact_cases=(LIFT_OFF,), contact_vehicles=("ev",))
# A slow, shallow pothole (3 m/s, 0.05 m): at 1 ms the ICE's lift-off here is graded late
# (measured: 4.6 ms off against 4 ms of steps), so the event's tolerance shows in the grading.
SLOW = ContactCase("slow_pothole", "pothole", (("speed", 3.0), ("depth", 0.05), ("length", 0.6)), (1e-3,))


def test_largest_timestep_meeting_a_level_needs_every_smaller_one_to_meet_it():
    dts = [1e-3, 5e-4, 2.5e-4, 1e-4]
    assert validation.largest_timestep_meeting(dts, [0.03, 0.01, 0.004, 0.001], 0.005) == 2.5e-4
    assert validation.largest_timestep_meeting(dts, [0.03, 0.01, 0.004, 0.001], 0.05) == 1e-3
    assert validation.largest_timestep_meeting(dts, [0.03, 0.01, 0.004, 0.001], 1e-4) is None
    # A non-monotone ladder: 1 ms meets 2% but 0.5 ms does not, so 1 ms is not trusted.
    assert validation.largest_timestep_meeting(dts, [0.01, 0.03, 0.004, 0.001], 0.02) == 2.5e-4
    assert validation.largest_timestep_meeting(dts, [0.01, np.nan, 0.004, 0.001], 0.02) == 2.5e-4


@pytest.fixture(scope="module")
def contact():
    return validation.contact_convergence(CONFIG)


def test_mujoco_converges_to_the_exact_reference_across_lift_off(contact):
    s = contact.get("ev", LIFT_OFF.name)
    # The exact reference flies over this pothole (the case is chosen for that), and the
    # engine sees the flight at every timestep.
    assert np.all(s.reference_flights >= 1)
    assert np.all(s.missed_flights == 0)
    # The error falls at every halving, at the fitted order. RK4's fourth order is lost
    # to the tyre force's jumps inside a step (the edges, lift-off, landing): each leaves
    # an O(dt^2) local error, so ~2 is expected (issue 9 measured ~2); 1.5 leaves room for
    # a three-point fit not yet fully asymptotic.
    assert np.all(np.diff(s.nrmse) < 0)
    assert s.fit.order >= 1.5
    assert s.fit.order <= 3.0  # and not higher: a fourth-order fall here would mean no contact event was seen
    # The largest timestep for each level is one that meets it.
    for level, dt in s.largest_timestep_for:
        if dt is not None:
            assert s.nrmse[list(s.timesteps).index(dt)] <= level


def test_the_order_check_fails_when_the_bound_is_out_of_reach(contact):
    ok = validation.grading.grade_contact(CONFIG, contact)
    too_high = validation.grading.grade_contact(CONFIG.replace(contact_min_order=4.0), contact)
    assert [c.passed for c in ok] == [True] and [c.passed for c in too_high] == [False]
    assert LIFT_OFF.name in ok[0].name


def test_contact_convergence_grades_flights_as_the_runner_grades_the_same_run():
    contact = validation.contact_convergence(CONFIG.replace(contact_cases=(SLOW,), contact_vehicles=("ice",)))
    (mine,) = contact.get("ice", SLOW.name).flights
    theirs = runner.run("ice", scenarios.make(SLOW.scenario, **dict(SLOW.options)),
                        timestep=1e-3).comparison.flights
    # The same deterministic run graded by the same rule: equal record for record, the late
    # event with its tolerance included (the old reading left out the gap-rate term).
    assert mine == theirs
    ((what, _, err, tolerance),) = theirs.late_events
    assert what == "lift-off" and err > tolerance > theirs.time_tolerance_s  # steps plus the gap-rate term
    assert list(contact.get("ice", SLOW.name).missed_flights) == [len(theirs.missed_flights)]
