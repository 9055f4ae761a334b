"""MuJoCo against the exact linear reference, scenario by scenario (the issue's numbers)."""

import numpy as np
import pytest

from linear_ref import EV, ICE
from qc_mujoco.sim import engine, model
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import defaults, scenarios
from qc_mujoco.grading.compare import DISPLACEMENTS
from qc_mujoco.errors import DivergenceError, QcError


@pytest.fixture(scope="module")
def pothole_default():
    return runner.run("ev", scenarios.make("pothole"))


@pytest.mark.parametrize("vehicle", ["ice", "ev"])
@pytest.mark.parametrize("height", [0.1, -0.1], ids=["up", "down"])
def test_road_step_rk4_is_exact_to_a_millionth_of_the_step(vehicle, height):
    r = runner.run(vehicle, scenarios.make("road_step", height=height), integrator="RK4", timestep=1e-3)
    for name in DISPLACEMENTS:
        # 1e-7 m = 1e-6 of the step: RK4's local error at omega dt ~ 0.07 (10 Hz wheel hop
        # at 1 ms) is ~(omega dt)^5 / 120 of the amplitude per step.
        assert r.comparison.channels[name].max_abs_error <= 1e-7, name
    assert r.verdict == "pass"
    assert not r.comparison.contact.applicable


@pytest.mark.parametrize("integrator", ["Euler", "implicit", "implicitfast", "discrete"])
def test_first_order_integrators_are_first_order(integrator):
    # Halving the step halves a first-order method's error (ratio 2; allow 20% for the
    # higher-order terms at these steps): an independent check that the kinematic road
    # carries integration error alone. (Measured at 1 ms on the 0.1 m step: Euler 0.5 mm,
    # discrete 1 mm, implicit and implicitfast 8 mm on the body.)
    errs = []
    for dt in (2e-3, 1e-3):
        r = runner.run("ice", scenarios.make("road_step"), integrator=integrator, timestep=dt)
        errs.append(r.comparison.channels["body_disp"].max_abs_error)
    assert errs[0] / errs[1] == pytest.approx(2.0, rel=0.2)


def test_rk4_is_fourth_order():
    errs = [runner.run("ice", scenarios.make("road_step"), timestep=dt).comparison.channels["body_disp"].max_abs_error
            for dt in (2e-3, 1e-3)]
    assert errs[0] / errs[1] == pytest.approx(16.0, rel=0.25)  # 2^4, higher-order terms allowed


@pytest.mark.parametrize("target", ["seat", "body", "wheel"])
def test_force_step_matches_reference(target):
    r = runner.run("ice", scenarios.make("force_step", target=target, force=-1000.0))
    for name in DISPLACEMENTS:
        # Static deflection of the target under 1000 N is 1-3 cm; RK4 at 1 ms is good to
        # ~1e-9 of it (see the road step); 1e-9 m leaves room for round-off in the rollout.
        assert r.comparison.channels[name].max_abs_error < 1e-9
    assert r.verdict == "pass"


@pytest.mark.parametrize("name", ["sine", "chirp"])
def test_sine_and_chirp_pass(name):
    r = runner.run("ev", scenarios.make(name))
    assert r.verdict == "pass"
    # RK4 at 1 ms against the same zero-order-hold road: integration error alone, ~1e-8 of
    # the range even at the chirp's 20 Hz end (omega dt = 0.13), on every channel: the
    # accelerations too (their last sample uses that sample's road).
    for name, m in r.comparison.channels.items():
        assert m.nrmse < 1e-6, name


def test_pothole_default_agrees_within_two_percent(pothole_default):
    r = pothole_default
    assert r.vehicle == "ev" and r.scenario.speed == 0.5
    for name in DISPLACEMENTS:
        assert r.comparison.channels[name].nrmse <= 0.02, name  # the bound
        # Measured 7e-5: 1e-3 still catches a contact model ten times worse.
        assert r.comparison.channels[name].nrmse <= 1e-3, name
    c = r.comparison.contact
    assert c.applicable and not c.lift_off and c.airborne_time_s == 0.0
    assert c.min_tyre_force_n > 0.0
    assert r.comparison.linear_valid and r.verdict == "pass"


def test_carriage_speed_is_held_within_a_thousandth(pothole_default):
    for r in (pothole_default, runner.run("ev", scenarios.make("pothole", speed=10.0))):
        v = r.scenario.speed
        assert np.abs(r.engine.carriage_speed - v).max() <= 1e-3 * v


def test_fast_pothole_throws_the_tyre_off_the_road_and_is_graded():
    r = runner.run("ev", scenarios.make("pothole", speed=10.0))
    c = r.comparison.contact
    assert c.lift_off and c.airborne_time_s > 0 and c.max_gap_m > 0
    # At the default 0.25 ms MuJoCo matches the exact reference (measured 0.17% NRMSE,
    # lift-off and landing within 0.1 ms): a pass, with the flights agreeing.
    assert r.comparison.reference_model == "contact" and r.verdict == "pass"
    assert r.comparison.flights.agree and "graded flight(s) agree" in r.comparison.verdict_reason
    assert any("left the road" in f for f in r.comparison.findings)
    # The exact reference flies over the far edge: one flight, and the engine's matches it.
    (flight,) = r.reference.flights
    assert flight.landing_s is not None and flight.max_gap_m > 0.01
    assert not r.comparison.flights.missed_flights
    assert r.comparison.linear_model.tyre_pulls  # the linear tyre would have to pull there


def test_reference_predicts_lift_off_at_speed_and_not_when_slow():
    # Known outcomes of the default pothole (0.1 m deep, 0.6 m, sharp) for the EV: at 10 m/s
    # the tyre flies off the far edge, at 0.5 m/s it rolls through (README, measured).
    fast = runner.run("ev", scenarios.make("pothole", speed=10.0))
    assert fast.comparison.contact.reference_predicts_lift_off
    slow = runner.run("ev", scenarios.make("pothole", speed=0.5))
    assert not slow.comparison.contact.reference_predicts_lift_off


def test_contact_force_at_rest_is_the_weight(pothole_default):
    r = pothole_default
    w = r.params.static_tyre_load
    # Before the wheel reaches the pothole it stands on the flat road.
    assert r.engine.contact_force[0] == pytest.approx(w, rel=1e-6)


def test_bump_on_heightfield_equals_bump_on_boxes():
    a = runner.run("ice", scenarios.make("bump", speed=2.0, representation="heightfield"))
    b = runner.run("ice", scenarios.make("bump", speed=2.0))  # boxes by default
    for name in DISPLACEMENTS:
        # Same polyline, two geometries: they differ only by contact-solver details (multi-
        # contact on heightfield prisms), well below the 2% tolerance of the comparison.
        assert np.abs(a.engine.channels[name] - b.engine.channels[name]).max() < 1e-4
    assert a.verdict == b.verdict == "pass"


def test_too_large_timestep_raises_divergence_not_a_silent_reset():
    with pytest.raises(DivergenceError, match="diverged.*timestep is too large"):
        runner.run("ice", scenarios.make("road_step"), integrator="Euler", timestep=0.05)


def test_engine_rejects_a_grid_other_than_the_timestep():
    built = model.build("ice", ICE, kinematic=True)
    sc = scenarios.make("road_step")
    inputs = sc.inputs(sc.time_grid(2e-3), ICE.wheel_radius)
    with pytest.raises(ValueError, match="differs from the model's timestep"):
        engine.run(built, inputs)


@pytest.mark.parametrize("name, kwargs, match", [
    ("pothol", {}, "unknown scenario 'pothol'; available: road_step, sine, chirp, force_step, pothole, bump"),
    ("pothole", {"speed": -1.0}, "speed must be a finite number > 0 and <= 60 m/s, got -1"),
    ("pothole", {"depth": float("inf")}, "depth must be a finite number"),
    ("force_step", {"target": "roof"}, "unknown target 'roof'; available: seat, body, wheel"),
    ("road_step", {"speed": 2.0}, "--speed do not apply to scenario 'road_step'"),
    ("road_step", {"height": 0.0}, "height must be a finite number > -1 and <= 1 and non-zero m"),
])
def test_bad_scenario_options_raise_one_line(name, kwargs, match):
    with pytest.raises(QcError, match=match):
        scenarios.make(name, **kwargs)


def test_error_budget_puts_the_rk4_pothole_error_on_the_contact(pothole_default):
    # RK4's integration error on this road (its kinematic twin) is ~1e-9 of the range, so
    # the terrain run's error is the contact's; with Euler (the default here, at 1 ms) the
    # integration share is real.
    rk4 = runner.run("ev", scenarios.make("pothole"), integrator="RK4", timestep=2.5e-4)
    for name in DISPLACEMENTS:
        part = rk4.comparison.budget[name]
        assert part.integration < 1e-6
        assert part.contact == pytest.approx(rk4.comparison.channels[name].nrmse, rel=1e-2)
        # No flight at 0.5 m/s: the linear model is the exact reference (to round-off).
        assert part.linearisation < 1e-9
    euler = pothole_default
    assert euler.integrator == "Euler" and euler.comparison.budget["body_disp"].integration > 1e-4
    assert any("error budget" in f for f in euler.comparison.findings)


def test_rough_highway_road_agrees_at_the_scenario_timestep():
    sc = scenarios.make("iso_road", road_class="C", speed=20.0, duration=2.0)
    r = runner.run("ev", sc)
    assert (r.integrator, r.timestep) == ("Euler", sc.timestep)  # the scenario's default: its 10 cm grid's rule
    # Class C flies too little for the flight cap (0.1 ms, rougher roads): the NRMSE rule's step.
    assert 1e-4 < r.timestep <= defaults.SMOOTH_DT_MAX and np.allclose(np.diff(sc.profile.x), 0.1)
    c = r.comparison
    assert not c.contact.lift_off and c.verdict == "pass"
    # Measured 0.2-0.5% on class C at 20 m/s: the 2% terrain tolerance with room.
    assert max(c.channels[n].nrmse for n in DISPLACEMENTS) < 0.01
    assert c.contact.chatter_max_gap_m < 1e-4


def test_kinematic_run_where_the_linear_tyre_pulls_says_a_real_tyre_would_leave():
    # A 0.15 m step down under the EV: the linear tyre's dynamic force reaches about -15.8 kN
    # against a 2.94 kN static load, so it pulls on the road; the integrator still passes.
    r = runner.run("ev", scenarios.make("road_step", height=-0.15))
    lm = r.comparison.linear_model
    assert lm.tyre_pulls and lm.min_tyre_force_n < -0.1 * r.params.static_tyre_load
    assert not r.comparison.linear_valid and r.verdict == "pass"
    assert any("a real tyre would leave the road" in f for f in r.comparison.findings)
    up = runner.run("ev", scenarios.make("road_step", height=0.05))
    assert up.comparison.linear_valid and not up.comparison.linear_model.tyre_pulls


def test_provenance_hashes_the_model_simulated():
    a = runner.run("ev", scenarios.make("road_step", duration=0.2))
    b = runner.run("ev", scenarios.make("road_step", duration=0.2), params=runner.resolve_params("ev", {"m_wheel": 60.0}))
    assert a.provenance["model_file_sha256"] == b.provenance["model_file_sha256"]  # same shipped file
    assert a.provenance["model_sha256"] != b.provenance["model_sha256"]
    again = runner.run("ev", scenarios.make("road_step", duration=0.2))
    assert again.provenance["model_sha256"] == a.provenance["model_sha256"]
