"""The faster contact reference (issue 17) against plain per-step loops of the same matrices.

simulate_contact propagates each phase with the blocked recurrence (blocks of ~K^(1/3)
steps) and, after a switch back into a mode already solved, with its solution plus a free
response from powers of phi^L; forced_recurrence handles a batch member by member. Each is
checked here against x[k+1] = phi x[k] + gamma u[k] one step at a time. Tolerance: both sides
are exact to rounding, ~1e-15 of the largest state over thousands of steps; 1e-12 m (relative
1e-10 of the largest magnitude, for velocities) is the equality the speed-up promises.
"""

import numpy as np
import pytest

from linear_ref import EV, ICE, discretise, forced_recurrence, simulate_contact, switching
from qc_mujoco.scenario import scenarios

DT = 0.25e-3  # [s] the pothole's default step
STOPS = dict(bump_clearance=0.02, rebound_clearance=0.015, k_stop=200_000.0)  # reached by the 1 m pothole


def _pothole(p, **options):
    sc = scenarios.make("pothole", duration=1.5, **options)
    t = sc.time_grid(DT)
    return t, sc.inputs(t, p.wheel_radius).road


def _z_inputs(r):
    """The inputs of z at each step's start, (N-1 x 12): u (inputs, 1) and u' over the step."""
    u = np.hstack([r.inputs, np.ones((len(r.t), 1))])
    rate = np.diff(u, axis=0) / DT
    rate[:, [switching.ROAD_VEL, switching.CONST]] = 0.0  # the slope is constant on a step
    return np.hstack([u[:-1], rate])


def _tolerance(states):
    return max(1e-12, 1e-10 * np.abs(states).max())


@pytest.mark.parametrize("params", [ICE, EV], ids=["ice", "ev"])
def test_in_contact_throughout_equals_a_plain_loop_of_the_mode(params):
    # A 5 mm pothole at 2 m/s with forces: no switch. The plain loop uses scipy's expm of the
    # mode's A, B (discretise, first-order hold), not the mode's own phi and gamma.
    t, road = _pothole(params, depth=0.005, speed=2.0)
    forces = {"body": 300.0 * np.sin(2 * np.pi * 1.3 * t), "wheel": 50.0, "seat": -20.0 * t}
    r = simulate_contact(params, t, road=road, forces=forces)
    assert r.in_contact.all() and not r.flights
    md = switching.mode(params, DT, True, "none")
    phi, gamma0, gamma1 = discretise(md.m[:6, :6], md.m[:6, 6:12], DT)
    zin = _z_inputs(r)
    x = np.empty_like(r.states)
    x[0] = 0.0
    for k in range(len(t) - 1):
        x[k + 1] = phi @ x[k] + gamma0 @ zin[k, :6] + gamma1 @ (zin[k, 6:] * DT)
    np.testing.assert_allclose(r.states, x, rtol=0, atol=_tolerance(x))


@pytest.mark.parametrize(("params", "speed", "length"),
                         [(EV, 5.0, 0.6), (EV, 10.0, 0.6), (ICE.replace(**STOPS), 10.0, 1.0)],
                         ids=["ev-5", "ev-10", "ice-stops"])
def test_every_step_without_a_switch_is_one_step_of_its_mode(params, speed, length):
    # Flights and stops: each step that starts and ends in one phase and has no switch inside
    # is phi x[k] + gamma z_in[k] of that phase's mode, whatever way (whole-horizon solution,
    # free response after a landing, extension) the reference reached it.
    t, road = _pothole(params, speed=speed, length=length)
    r = simulate_contact(params, t, road=road)
    assert r.flights and r.flights[0].landing_s is not None  # a landing: a mode entered again
    switches = [f.lift_off_s for f in r.flights] + [f.landing_s for f in r.flights if f.landing_s]
    switches += [s.start_s for s in r.stop_contacts] + [s.end_s for s in r.stop_contacts if s.end_s]
    assert params is EV or r.stop_contacts
    ext = r["body_disp"] - r["wheel_disp"]
    stop = np.where(ext < -params.bump_clearance, 1, np.where(ext > params.rebound_clearance, 2, 0))
    zin = _z_inputs(r)
    near = np.zeros(len(t) - 1, dtype=bool)  # the steps with a switch and their neighbours
    for s in switches:
        j = int((s - t[0]) // DT)
        near[max(0, j - 1):j + 2] = True
    checked = 0
    for k in np.flatnonzero(~near & (r.in_contact[:-1] == r.in_contact[1:]) & (stop[:-1] == stop[1:])):
        md = switching.mode(params, DT, bool(r.in_contact[k]), ("none", "bump", "rebound")[stop[k]])
        expected = md.phi @ r.states[k] + md.gamma @ zin[k]
        assert np.abs(r.states[k + 1] - expected).max() <= 1e-12 * max(1.0, np.abs(expected).max()), k
        checked += 1
    assert checked > len(t) - 50  # all but the steps at the switches


@pytest.mark.parametrize("nsteps", [8, 26, 27, 28, 63, 64, 65, 342, 343, 18000])  # around cubes: block edges
def test_forced_recurrence_equals_plain_loop_around_the_block_sizes(nsteps):
    rng = np.random.default_rng(nsteps)  # fixed seed per case
    phi = rng.normal(size=(6, 6))
    phi *= 0.999 / np.abs(np.linalg.eigvals(phi)).max()  # stable and slow, like exp(A dt)
    gamma, u, x0 = rng.normal(size=(6, 12)), rng.normal(size=(nsteps, 12)), rng.normal(size=6)
    ref = np.empty((nsteps + 1, 6))
    ref[0] = x0
    for k in range(nsteps):
        ref[k + 1] = phi @ ref[k] + gamma @ u[k]
    # Blocking reorders the sums: rounding only, ~1e-15 of the largest state (1e-13 allowed).
    np.testing.assert_allclose(forced_recurrence(phi, gamma, u, x0), ref, rtol=0, atol=1e-13 * np.abs(ref).max())


def test_forced_recurrence_batch_shares_or_stacks_each_argument():
    # A (2 x 3) batch: phi stacked, gamma shared, u stacked, x0 shared: each member equals its
    # own single run (the same products: bit-identical).
    rng = np.random.default_rng(17)
    phi = rng.normal(size=(2, 3, 4, 4))
    phi *= 0.9 / np.abs(np.linalg.eigvals(phi)).max(axis=-1)[..., None, None]
    gamma, u, x0 = rng.normal(size=(4, 2)), rng.normal(size=(2, 3, 500, 2)), rng.normal(size=4)
    x = forced_recurrence(phi, gamma, u, x0)
    assert x.shape == (2, 3, 501, 4)
    for i in np.ndindex(2, 3):
        np.testing.assert_array_equal(x[i], forced_recurrence(phi[i], gamma, u[i], x0))
