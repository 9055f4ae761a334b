"""simulate_contact: agreement with the linear reference while in contact, the analytic
airborne phase, flights and stop engagements, grid refinement, input checks. (The
comparison with an independent DOP853 oracle is in test_linear_contact_oracle.py.)"""

import dataclasses
import re

import numpy as np
import pytest

from linear_ref import (
    EV, ICE, ContactResponse, Flight, OUTPUT_NAMES, ParameterError, Response, StopContact, discretise,
    simulate, simulate_contact, switching,
)
from qc_mujoco.scenario import scenarios

DT = 1e-3  # [s]
DAMPED_TYRE = ICE.replace(c_tyre=150.0)  # [N s/m] the tyre-damper path (force-based switching)
STOPS = dict(bump_clearance=0.02, rebound_clearance=0.015, k_stop=200_000.0)  # reached by the 1 m pothole


def _pothole(p, *, depth=0.1, length=0.6, speed=5.0, duration=None, dt=DT):
    sc = scenarios.make("pothole", depth=depth, length=length, speed=speed, duration=duration)
    t = sc.time_grid(dt)
    return t, sc.inputs(t, p.wheel_radius).road


def _forces(t):
    return {"body": 300.0 * np.sin(2 * np.pi * 1.3 * t), "wheel": 50.0, "seat": -20.0 * t}


@pytest.mark.parametrize("params", [ICE, EV, DAMPED_TYRE, ICE.replace(bump_clearance=0.2, k_stop=1e5)],
                         ids=["ice", "ev", "damped-tyre", "stop-not-reached"])
def test_in_contact_throughout_equals_linear_simulate(params):
    # A 5 mm pothole at 2 m/s and small forces never unload the tyre: the same linear model, the
    # same first-order hold. Both are exact to rounding (~1e-15 m); 1e-9 m is the bound.
    t, road = _pothole(params, depth=0.005, speed=2.0)
    forces = _forces(t)
    ours = simulate_contact(params, t, road=road, forces=forces)
    linear = simulate(params, t, road=road, forces=forces, hold="foh")
    assert ours.in_contact.all() and ours.flights == () and ours.stop_contacts == ()
    np.testing.assert_allclose(ours.states, linear.states, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.inputs, linear.inputs, rtol=0, atol=0)
    # Outputs up to accelerations and forces: 1e-9 of their own scale (rounding is ~1e-13).
    scale = np.abs(linear.outputs).max(axis=0) + 1e-30
    assert (np.abs(ours.outputs - linear.outputs).max(axis=0) / scale).max() <= 1e-9


def test_response_interface():
    t, road = _pothole(ICE, speed=10.0)
    r = simulate_contact(ICE, t, road=road)
    assert isinstance(r, ContactResponse) and isinstance(r, Response)
    assert r.output_names == OUTPUT_NAMES and r.keys() == OUTPUT_NAMES
    assert r.states.shape == (t.size, 6) and r.outputs.shape == (t.size, 13) and r.inputs.shape == (t.size, 5)
    assert r.in_contact.shape == (t.size,) and r.in_contact.dtype == bool
    np.testing.assert_array_equal(r["wheel_disp"], r.states[:, 2])
    assert "tyre_force" in r and set(dict(r)) == set(OUTPUT_NAMES)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.flights = ()


@pytest.mark.parametrize("params", [ICE, EV, ICE.replace(**STOPS)], ids=["ice", "ev", "stops"])
def test_airborne_phase_is_free_fall_plus_suspension(params):
    # While airborne the tyre term is exactly -static load (the wheel's share of gravity in
    # deviation coordinates): wheel_acc = (suspension + stop force - static load) / m_wheel,
    # computed here from the states by hand. Tolerance: rounding of ~1e3 N terms, 1e-9 m/s^2.
    t, road = _pothole(params, length=1.0, speed=10.0)
    r = simulate_contact(params, t, road=road)
    air = ~r.in_contact
    assert air.sum() > 10  # a flight of several steps
    zb, zw, vb, vw = r["body_disp"], r["wheel_disp"], r["body_vel"], r["wheel_vel"]
    susp = params.k_susp * (zb - zw) + params.c_susp * (vb - vw)
    ext = zb - zw
    stop = np.zeros_like(ext)
    if params.has_stops:
        stop = params.k_stop * (np.maximum(-ext - params.bump_clearance, 0)
                                - np.maximum(ext - params.rebound_clearance, 0))  # upward on the body
    expected = (susp - stop - params.static_tyre_load) / params.m_wheel
    np.testing.assert_allclose(r["wheel_acc"][air], expected[air], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(r["tyre_force"][air], -params.static_tyre_load)
    # No external force acts in flight but gravity: the total momentum (deviation velocities)
    # falls at exactly M g. Per flight, between its samples; rounding of ~1e2 N s, 1e-9 N s.
    mass = np.array([params.m_seat, params.m_body, params.m_wheel])
    momentum = r.states[:, 3:] @ mass
    for flight in r.flights:
        inside = (t > flight.lift_off_s) & (t < flight.landing_s)
        k = np.flatnonzero(inside)
        change = momentum[k] - momentum[k[0]]
        np.testing.assert_allclose(change, -params.static_tyre_load * (t[k] - t[k[0]]), rtol=0, atol=1e-9)
    if params.has_stops:
        assert r.stop_contacts  # the stop force above was exercised


def test_unilateral_tyre_force():
    t, road = _pothole(ICE, speed=5.0)
    r = simulate_contact(ICE, t, road=road)
    load = ICE.static_tyre_load
    # In contact the total force k_tyre x compression is >= 0; rounding of ~2e3 N: 1e-9 N.
    assert (r["tyre_force"] >= -load - 1e-9).all()
    total = r["tyre_force"] + load
    comp = ICE.static_deflections["tyre"] + road - r["wheel_disp"]
    np.testing.assert_allclose(total[r.in_contact], ICE.k_tyre * comp[r.in_contact], rtol=0, atol=1e-9)
    assert (comp[~r.in_contact] <= 0).all()
    np.testing.assert_array_equal(r["tyre_defl"], r["wheel_disp"] - road)  # the linear definition


@pytest.mark.parametrize("params", [ICE, DAMPED_TYRE, EV.replace(**STOPS)],
                         ids=["ice", "damped-tyre", "stops"])
def test_finer_grid_changes_nothing(params):
    # A grid 5x finer carrying the same first-order-hold road (linear interpolation of the
    # samples reproduces the same piecewise-linear road) describes the same motion: the states
    # at the common samples and the switch times agree to rounding, 1e-12 m and 1e-12 s, and
    # the flights' largest gaps to rounding too, since the fine grid's sampled maximum is no
    # closer to the continuous one than the exact maximum both compute.
    t, road = _pothole(params, length=1.0, speed=10.0, duration=1.5)
    fine_t = np.arange(5 * (t.size - 1) + 1) * (DT / 5)
    fine_road = np.interp(fine_t, t, road)
    coarse = simulate_contact(params, t, road=road)
    fine = simulate_contact(params, fine_t, road=fine_road)
    np.testing.assert_allclose(fine.states[::5], coarse.states, rtol=0, atol=1e-12)
    assert len(coarse.flights) == len(fine.flights) >= 1
    for a, b in zip(coarse.flights, fine.flights):
        assert abs(a.lift_off_s - b.lift_off_s) <= 1e-12 and abs(a.landing_s - b.landing_s) <= 1e-12
        assert abs(a.max_gap_m - b.max_gap_m) <= 1e-12
    assert [(s.stop, round(s.start_s, 9)) for s in coarse.stop_contacts] == \
        [(s.stop, round(s.start_s, 9)) for s in fine.stop_contacts]


def test_max_gap_is_the_continuous_maximum():
    t, road = _pothole(ICE, length=1.0, speed=10.0)
    r = simulate_contact(ICE, t, road=road)
    gap = r["wheel_disp"] - road - ICE.static_deflections["tyre"]
    (flight,) = r.flights
    inside = (t >= flight.lift_off_s) & (t <= flight.landing_s)
    sampled = gap[inside].max()
    # At least the sampled maximum, and above it by at most what a parabola of curvature
    # |gap''| <= 2 g-ish (~100 m/s^2 here) can rise within half a step: 100 (dt/2)^2 / 2.
    assert sampled <= flight.max_gap_m <= sampled + 100 * (DT / 2) ** 2 / 2


def test_stop_contacts():
    p = ICE.replace(**STOPS)
    t, road = _pothole(p, length=1.0, speed=10.0)
    r = simulate_contact(p, t, road=road)
    assert {s.stop for s in r.stop_contacts} == {"bump", "rebound"}
    ext = r["susp_defl"]
    for s in r.stop_contacts:
        assert isinstance(s, StopContact) and s.end_s is not None and s.start_s < s.end_s
        inside = (t > s.start_s) & (t < s.end_s)
        travel = -ext - p.bump_clearance if s.stop == "bump" else ext - p.rebound_clearance
        # Engaged exactly where the travel passes the clearance (samples inside: > 0), and the
        # largest travel is at least the sampled one, by at most a half-step parabola of
        # curvature ~ the stop's ~500 m/s^2 (k_stop / m_wheel x travel): 500 (dt/2)^2 / 2.
        assert (travel[inside] > 0).all()
        assert travel[inside].max() <= s.max_travel_m <= travel[inside].max() + 500 * (DT / 2) ** 2 / 2
    assert simulate_contact(ICE, t, road=road).stop_contacts == ()


def test_flight_fields_and_still_airborne_at_the_end():
    t, road = _pothole(ICE, length=1.0, speed=10.0)
    full = simulate_contact(ICE, t, road=road)
    (flight,) = full.flights
    assert isinstance(flight, Flight)
    assert flight.lift_off_s < flight.landing_s
    with pytest.raises(dataclasses.FrozenInstanceError):
        flight.landing_s = None
    # Stop 10 ms after lift-off: still airborne.
    n = int(np.searchsorted(t, flight.lift_off_s + 0.01))
    cut = simulate_contact(ICE, t[:n], road=road[:n])
    (open_flight,) = cut.flights
    assert open_flight.landing_s is None and not cut.in_contact[-1]
    # The same motion up to there; the blocked recurrence rounds differently for another
    # length: 1e-15 m, 1e-15 s.
    assert open_flight.lift_off_s == pytest.approx(flight.lift_off_s, abs=1e-15)
    assert open_flight.max_gap_m <= flight.max_gap_m
    np.testing.assert_allclose(cut.states, full.states[:n], rtol=0, atol=1e-15)


def test_airborne_from_the_start():
    # Wheel lifted 5 mm clear of the road at rest: airborne at t[0], lands later.
    y0 = np.zeros(6)
    y0[2] = ICE.static_deflections["tyre"] + 0.005
    t = np.arange(201) * DT
    r = simulate_contact(ICE, t, initial_state=y0)
    assert not r.in_contact[0] and r.in_contact[-1]
    assert r.flights[0].lift_off_s == t[0] and r.flights[0].landing_s > t[0]
    assert r.flights[0].max_gap_m == pytest.approx(0.005, abs=1e-15)  # it only falls (rounding)


BAD_INPUTS = [
    dict(t=[0.0]),
    dict(t=[0.0, 0.001, 0.003]),
    dict(t=[0.0, np.nan]),
    dict(road=np.zeros(3)),
    dict(road=np.full(11, np.inf)),
    dict(forces={"tyre": 1.0}),
    dict(forces=[1.0]),
    dict(forces={"body": np.zeros(4)}),
    dict(initial_state=np.zeros(5)),
    dict(initial_state=[np.nan] * 6),
    dict(params={"m_seat": 90.0}),
]


@pytest.mark.parametrize("bad", BAD_INPUTS, ids=lambda b: next(iter(b)))
def test_bad_inputs_raise_like_simulate(bad):
    kwargs = dict(params=ICE, t=np.arange(11) * DT) | bad
    with pytest.raises(ParameterError) as linear:
        simulate(kwargs.pop("params"), kwargs.pop("t"), **kwargs)
    kwargs = dict(params=ICE, t=np.arange(11) * DT) | bad
    with pytest.raises(type(linear.value), match=re.escape(str(linear.value))):
        simulate_contact(kwargs.pop("params"), kwargs.pop("t"), **kwargs)


@pytest.mark.parametrize(("contact", "stop"),
                         [(True, "none"), (False, "none"), (False, "bump"), (True, "rebound")])
def test_intra_step_series_equals_the_matrix_exponential(contact, stop):
    # The switch search propagates inside a step with the truncated Taylor series of the
    # augmented matrix exponential; against discretise (scipy expm) of the partial step, with
    # the same first-order hold: agreement to rounding, 1e-13 of the state's scale.
    p = EV.replace(**STOPS, c_tyre=200.0)
    md = switching.mode(p, DT, contact, stop)
    rng = np.random.default_rng(5)
    x = rng.normal(0.0, [0.05, 0.05, 0.05, 0.5, 0.5, 0.5])
    u = np.append(rng.normal(0.0, [0.05, 0.5, 100, 100, 100]), 1.0)
    udot = rng.normal(0.0, [0.5, 0.0, 1e4, 1e4, 1e4, 0.0])
    udot[0] = u[1]  # the road's rate is its slope
    z = np.concatenate([x, u, udot])
    for s in (DT * 0.37, DT):
        phi, gamma0, gamma1 = discretise(md.m[:6, :6], md.m[:6, 6:12], s)  # A, B
        expected = phi @ x + gamma0 @ u + gamma1 @ (udot * s)
        got = switching.advance(md, z, s)[:6]
        assert np.abs(got - expected).max() <= 1e-13 * np.abs(expected).max()


def test_two_samples_and_forces_only():
    # The shortest grid, no road: a 5 kN upward pull on the wheel (twice its 2.4 kN static
    # load) lifts the tyre after ~24 ms, inside the one 50 ms step; a 10 us grid finds the
    # same lift-off (1e-12 s: both are exact to rounding) and the same largest gap.
    t = np.array([0.0, 0.05])
    r = simulate_contact(ICE, t, forces={"wheel": 5000.0})
    assert r.states.shape == (2, 6) and r.in_contact[0] and not r.in_contact[1]
    (flight,) = r.flights
    fine = simulate_contact(ICE, np.linspace(0.0, 0.05, 5001), forces={"wheel": 5000.0})
    assert flight.landing_s is None and fine.flights[0].landing_s is None
    assert flight.lift_off_s == pytest.approx(fine.flights[0].lift_off_s, abs=1e-12)
    assert flight.max_gap_m == pytest.approx(fine.flights[0].max_gap_m, abs=1e-12)
    np.testing.assert_allclose(r.states[-1], fine.states[-1], rtol=0, atol=1e-12)


def test_forces_keep_acting_while_airborne():
    # External forces on each mass while the tyre is off the road (a review found the wheel's
    # force dropped in flight): with forces, the airborne wheel_acc is (suspension + F_wheel
    # - static load) / m_wheel by hand, and the total momentum changes at exactly
    # sum(F) - M g. Rounding of ~1e3 N terms: 1e-9.
    params = ICE
    t, road = _pothole(params, length=1.0, speed=10.0)
    forces = _forces(t)
    r = simulate_contact(params, t, road=road, forces=forces)
    air = ~r.in_contact
    assert air.sum() > 10
    zb, zw, vb, vw = r["body_disp"], r["wheel_disp"], r["body_vel"], r["wheel_vel"]
    susp = params.k_susp * (zb - zw) + params.c_susp * (vb - vw)
    expected = (susp + forces["wheel"] - params.static_tyre_load) / params.m_wheel
    np.testing.assert_allclose(r["wheel_acc"][air], expected[air], rtol=0, atol=1e-9)
    mass = np.array([params.m_seat, params.m_body, params.m_wheel])
    total_acc = r.outputs[:, [OUTPUT_NAMES.index(f"{m}_acc") for m in ("seat", "body", "wheel")]] @ mass
    applied = forces["seat"] + forces["body"] + forces["wheel"] - params.static_tyre_load
    np.testing.assert_allclose(total_acc[air], applied[air], rtol=0, atol=1e-8)
