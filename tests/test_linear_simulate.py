"""Time responses against independent integrations of the equations of motion and scipy."""

import numpy as np
import pytest
import scipy.integrate
import scipy.signal

from linear_ref import (
    EV, ICE, INPUT_NAMES, OUTPUT_NAMES, ParameterError, STATE_NAMES, UnknownNameError, forced_recurrence,
    simulate, simulate_batch, state_space, step_response,
)

DT = 1e-3  # [s] the 1 kHz grid the MuJoCo runs use
DAMPED_TYRE = ICE.replace(c_tyre=150.0)  # [N s/m] exercises the road-velocity (tyre damper) path
KNOT_STEP = 0.04  # [s] breakpoints of the piecewise-linear test inputs, on the sample grid


def _eom(t, y, p, road, road_slope, forces):
    """The equations of motion of paper-notes.md, written out (not through A and B)."""
    zs, zb, zw, vs, vb, vw = y
    seat = p.k_seat * (zs - zb) + p.c_seat * (vs - vb)
    susp = p.k_susp * (zb - zw) + p.c_susp * (vb - vw)
    tyre = p.k_tyre * (zw - road(t)) + p.c_tyre * (vw - road_slope)
    fs, fb, fw = forces(t)
    return [vs, vb, vw,
            (-seat + fs) / p.m_seat, (seat - susp + fb) / p.m_body, (susp - tyre + fw) / p.m_wheel]


def _reference(p, t, knots, road_knots, force_knots, y0):
    """DOP853 (rtol 1e-12) integrated knot to knot, so the inputs are smooth on every piece."""
    def road(time):
        return np.interp(time, knots, road_knots)

    def forces(time):
        return [np.interp(time, knots, f) for f in force_knots]

    states, y = [np.asarray(y0, float)], np.asarray(y0, float)
    for k in range(len(knots) - 1):
        inside = t[(t > knots[k] + DT / 2) & (t < knots[k + 1] + DT / 2)]
        slope = (road_knots[k + 1] - road_knots[k]) / (knots[k + 1] - knots[k])
        sol = scipy.integrate.solve_ivp(_eom, (knots[k], knots[k + 1]), y, method="DOP853", rtol=1e-12,
                                        atol=1e-14, t_eval=inside, args=(p, road, slope, forces))
        states.append(sol.y.T)
        y = sol.y[:, -1]
    return np.vstack(states)


def _pothole_knots(duration):
    knots = np.arange(0.0, duration + KNOT_STEP / 2, KNOT_STEP)
    road = np.zeros_like(knots)
    road[3:6] = [-0.05, -0.1, -0.04]  # [m] a 100 mm pothole, like the paper's, with ramps
    road[10:] = 0.02  # [m] and a kerb-like rise that stays
    return knots, road


def _assert_close_to_peak(actual, expected, rel, what):
    """|actual - expected| <= rel * peak |expected|, per column."""
    scale = np.abs(expected).max(axis=0)
    err = np.abs(actual - expected).max(axis=0) / scale
    assert err.max() <= rel, f"{what}: worst relative error {err.max():.2e} in column {err.argmax()}"


@pytest.mark.parametrize("params", [ICE, EV, DAMPED_TYRE], ids=["ice", "ev", "ice_tyre_damping"])
def test_road_response_vs_solve_ivp(params):
    duration = 0.8  # [s] covers the pothole, the rise and a few body periods
    t = np.arange(round(duration / DT) + 1) * DT
    knots, road_knots = _pothole_knots(duration)
    y0 = [0.01, -0.005, 0.002, 0.1, 0.0, -0.2]  # [m, m/s] a nonzero start tests initial_state
    ref = _reference(params, t, knots, road_knots, [np.zeros_like(knots)] * 3, y0)
    res = simulate(params, t, road=np.interp(t, knots, road_knots), initial_state=y0)
    # The foh result is exact for this piecewise-linear road, so the difference is the
    # integrator's: DOP853 at rtol 1e-12, restarted at 20 knots, accumulates local errors to
    # ~1e-11 of the peak (seen: up to 5e-11, on the small velocity columns); 1e-9 leaves 20x.
    _assert_close_to_peak(res.states, ref, 1e-9, "states")
    tyre = params.k_tyre * (np.interp(t, knots, road_knots) - ref[:, 2])  # spring part of tyre force
    if params.c_tyre == 0:
        _assert_close_to_peak(res["tyre_force"], tyre, 1e-9, "tyre_force")


def test_force_response_vs_solve_ivp():
    duration = 0.6  # [s]
    t = np.arange(round(duration / DT) + 1) * DT
    knots = np.arange(0.0, duration + KNOT_STEP / 2, KNOT_STEP)
    rng = np.random.default_rng(7)  # fixed seed: a reproducible random piecewise-linear load
    force_knots = [rng.normal(0, scale, knots.size) for scale in (200.0, 1000.0, 500.0)]  # [N]
    ref = _reference(DAMPED_TYRE, t, knots, np.zeros_like(knots), force_knots, np.zeros(6))
    forces = {name: np.interp(t, knots, f) for name, f in zip(("seat", "body", "wheel"), force_knots)}
    res = simulate(DAMPED_TYRE, t, forces=forces)
    _assert_close_to_peak(res.states, ref, 1e-9, "states")  # as in the road test


@pytest.mark.parametrize("params", [ICE, DAMPED_TYRE], ids=["ice", "ice_tyre_damping"])
def test_zoh_matches_cont2discrete(params):
    t = np.arange(1001) * DT
    rng = np.random.default_rng(3)  # fixed seed
    road = np.cumsum(rng.normal(0, 1e-3, t.size))  # [m] a random-walk road, held per sample
    body = rng.normal(0, 100, t.size)  # [N]
    res = simulate(params, t, road=road, forces={"body": body}, hold="zoh")
    ss = state_space(params)
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((ss.A, ss.B, ss.C, ss.D), DT, method="zoh")
    u = np.zeros((t.size, 5))
    u[:, 0], u[:, 3] = road, body  # road_vel stays 0 under zoh
    _, y, x = scipy.signal.dlsim((ad, bd, cd, dd, DT), u, t=t)
    # Same exact discretisation, different recursion: rounding only (~1e-14 of the peak).
    _assert_close_to_peak(res.states, x, 1e-10, "states")
    _assert_close_to_peak(res.outputs, y, 1e-10, "outputs")
    np.testing.assert_array_equal(res["road_vel"], 0.0)


def test_foh_matches_lsim_without_tyre_damping():
    # With c_tyre = 0, road_vel does not enter, so lsim's first-order hold is the same input.
    t = np.arange(2001) * DT
    rng = np.random.default_rng(5)  # fixed seed
    road = np.convolve(rng.normal(0, 0.01, t.size), np.ones(50) / 50, mode="same")  # [m]
    res = simulate(ICE, t, road=road, forces={"seat": 50.0})
    ss = state_space(ICE)
    u = np.zeros((t.size, 5))
    u[:, 0], u[:, 2] = road, 50.0
    _, y, _ = scipy.signal.lsim((ss.A, ss.B, ss.C, ss.D), u, t, interp=True)
    _assert_close_to_peak(res.outputs[:, :-1], y[:, :-1], 1e-10, "outputs")  # rounding only
    # tyre_force differs only through D's road_vel column, which is k_tyre-free and 0 here.
    _assert_close_to_peak(res["tyre_force"], y[:, -1], 1e-10, "tyre_force")


def _static_compression(p, mass):
    tyre, susp, seat = 1 / p.k_tyre, 1 / p.k_susp, 1 / p.k_seat
    return {"seat": (seat + susp + tyre, susp + tyre, tyre), "body": (susp + tyre, susp + tyre, tyre),
            "wheel": (tyre, tyre, tyre)}[mass]


@pytest.mark.parametrize("mass", ["seat", "body", "wheel"])
def test_force_step_settles_to_static_deflection(mass):
    t = np.arange(10_001) * DT  # 10 s: the slowest decay, e^(-4.1 / s * 10 s) ~ 1e-18
    force = 1000.0  # [N]
    res = step_response(EV, t, input=f"{mass}_force", amplitude=force)
    final = res.states[-1, :3]
    np.testing.assert_allclose(final, force * np.array(_static_compression(EV, mass)), rtol=1e-10)  # rounding
    np.testing.assert_allclose(res.states[-1, 3:], 0, atol=1e-12)


@pytest.mark.parametrize("params", [ICE, EV], ids=["ice", "ev"])
def test_road_step_unit_dc_gain(params):
    t = np.arange(10_001) * DT  # 10 s, as above
    res = step_response(params, t)
    np.testing.assert_allclose(res.states[-1, :3], 1.0, rtol=1e-10)
    np.testing.assert_array_equal(res.states[0], 0.0)  # no jump without tyre damping
    assert res["tyre_defl"][0] == -1.0  # the road has stepped at 0+, the wheel not yet


def test_road_step_with_tyre_damping_jumps_wheel_velocity():
    # The step's velocity impulse through the tyre damper gives the wheel a momentum
    # c_tyre * amplitude at 0+ (impulse-momentum); afterwards the road is still.
    amplitude = 0.1  # [m]
    t = np.arange(801) * DT
    res = step_response(DAMPED_TYRE, t, amplitude=amplitude)
    y0 = np.zeros(6)
    y0[5] = DAMPED_TYRE.c_tyre * amplitude / DAMPED_TYRE.m_wheel
    args = (DAMPED_TYRE, lambda _: amplitude, 0.0, lambda _: (0, 0, 0))  # still road, no forces
    sol = scipy.integrate.solve_ivp(_eom, (0, t[-1]), y0, method="DOP853", rtol=1e-12, atol=1e-15,
                                    t_eval=t, args=args)
    _assert_close_to_peak(res.states, sol.y.T, 1e-9, "states")  # as in the road test


def test_time_invariance_and_response_interface():
    t = np.arange(301) * DT
    road = 0.01 * np.sin(2 * np.pi * 3 * t)  # [m] 3 Hz, 10 mm
    a = simulate(ICE, t, road=road)
    b = simulate(ICE, t + 5.0, road=road)  # the grid may start anywhere
    np.testing.assert_allclose(a.outputs, b.outputs, rtol=0, atol=1e-12 * np.abs(a.outputs).max())
    assert a.outputs.shape == (301, 13) and a.states.shape == (301, 6) and a.inputs.shape == (301, 5)
    assert a.output_names == OUTPUT_NAMES and a.state_names == STATE_NAMES and a.input_names == INPUT_NAMES
    np.testing.assert_array_equal(a["body_acc"], a.outputs[:, OUTPUT_NAMES.index("body_acc")])
    np.testing.assert_array_equal(a["road_disp"], road)
    assert list(dict(a)) == list(OUTPUT_NAMES)
    slopes = np.diff(road) / DT
    np.testing.assert_allclose(a["road_vel"], np.append(slopes, slopes[-1]))  # foh road_vel convention
    with pytest.raises(KeyError, match="unknown output 'sprung_disp'"):
        a["sprung_disp"]


def test_batch_equals_single_runs():
    t = np.arange(501) * DT
    road = np.interp(t, *_pothole_knots(0.5))
    params = [ICE, EV, DAMPED_TYRE]
    batch = simulate_batch(params, t, road=road, forces={"body": 100.0}, outputs=["seat_acc", "tyre_force"])
    assert batch.states.shape == (3, 501, 6) and batch.outputs.shape == (3, 501, 2) and len(batch) == 3
    for i, p in enumerate(params):
        single = simulate(p, t, road=road, forces={"body": 100.0})
        # Same discretisation, batched arithmetic: rounding only.
        np.testing.assert_allclose(batch.states[i], single.states, rtol=0,
                                   atol=1e-13 * np.abs(single.states).max())
        for name in ("seat_acc", "tyre_force"):
            np.testing.assert_allclose(batch[name][i], single[name], rtol=0,
                                       atol=1e-12 * np.abs(single[name]).max())
    with pytest.raises(UnknownNameError, match="unknown output 'seat'"):
        simulate_batch(params, t, outputs=["seat"])
    with pytest.raises(ParameterError, match="at least one"):
        simulate_batch([], t)


T_OK = np.arange(11) * DT


@pytest.mark.parametrize("kwargs, message", [
    (dict(t=[0.0]), "at least 2 samples"),
    (dict(t=[0.0, 1e-3, 3e-3]), "uniformly spaced"),
    (dict(t=[0.0, np.nan, 2e-3]), "t must be finite"),
    (dict(t=[2e-3, 1e-3, 0.0]), "t must be increasing"),
    (dict(road=np.zeros(5)), r"road must be a scalar or have shape \(11,\) like t, got shape \(5,\)"),
    (dict(road=np.full(11, np.inf)), "road must be finite"),
    (dict(forces={"sprung": 1.0}), "unknown force 'sprung'; available: seat, body, wheel"),
    (dict(forces=[1.0]), "forces must be a mapping"),
    (dict(initial_state=np.zeros(3)), r"initial_state must have shape \(6,\), got shape \(3,\)"),
    (dict(hold="linear"), "unknown hold 'linear'; available: foh, zoh"),
], ids=["short", "nonuniform", "nan", "decreasing", "road_shape", "road_inf", "force_key", "forces_type",
        "state_shape", "hold"])
def test_bad_simulate_input(kwargs, message):
    kwargs = {"t": T_OK, **kwargs}
    with pytest.raises(ParameterError, match=message):
        simulate(ICE, **kwargs)


def test_bad_step_input():
    with pytest.raises(UnknownNameError, match="unknown step input 'road_vel'; available: road_disp"):
        step_response(ICE, T_OK, input="road_vel")
    with pytest.raises(ParameterError, match="amplitude must be a finite number"):
        step_response(ICE, T_OK, amplitude=np.nan)
    with pytest.raises(ParameterError, match="amplitude must be a finite number"):
        step_response(ICE, T_OK, amplitude="1")
    with pytest.raises(ParameterError, match="params must be a QuarterCarParams, got dict"):
        simulate({"m_seat": 90}, T_OK)


@pytest.mark.parametrize("nsteps", [0, 1, 16, 17, 99, 100, 101, 1000])  # around the block edges
def test_forced_recurrence_equals_plain_loop(nsteps):
    rng = np.random.default_rng(nsteps)  # fixed seed per case
    phi = rng.normal(size=(2, 6, 6))
    phi *= 0.95 / np.abs(np.linalg.eigvals(phi)).max(axis=-1)[:, None, None]  # stable, like exp(A dt)
    gamma, u, x0 = rng.normal(size=(2, 6, 3)), rng.normal(size=(nsteps, 3)), rng.normal(size=(2, 6))
    x = forced_recurrence(phi, gamma, u, x0)
    single = forced_recurrence(phi[0], gamma[0], u, x0[0])
    for member in range(2):
        ref = np.empty((nsteps + 1, 6))
        ref[0] = x0[member]
        for k in range(nsteps):
            ref[k + 1] = phi[member] @ ref[k] + gamma[member] @ u[k]
        # Blocking reorders the sums: rounding only, ~1e-15 of the largest state.
        np.testing.assert_allclose(x[member], ref, rtol=0, atol=1e-13 * np.abs(ref).max())
        if member == 0:
            np.testing.assert_allclose(single, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
