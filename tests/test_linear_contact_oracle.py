"""simulate_contact against an independent oracle: scipy's DOP853 on the equations of motion
written out by hand (absolute forces in deviation coordinates, not through A and B), with
terminal events on the switching functions and a restart at each event and wherever the
first-order-hold road changes slope.

Tolerances: DOP853 at rtol 1e-10, atol 1e-12 keeps its local error near 1e-12 m on
displacements of ~0.1 m; over a few seconds of well-damped motion the global error stays
below ~1e-9 m, so 1e-8 m bounds the oracle's error, not ours (ours is exact to rounding).
Event times: the oracle locates them by brentq on its 7th-order dense output, whose error
(~1e-11 m) divided by the crossing rate (>= ~1e-2 m/s for the events here) is ~1e-9 s, below
the 1e-8 s asserted.
"""

import math

import numpy as np
import pytest
import scipy.integrate

from linear_ref import EV, ICE, simulate_contact, switching
from qc_mujoco.scenario import scenarios

DT = 1e-3  # [s] the MuJoCo runs' default grid
DISP_TOL = 1e-8  # [m] see the module docstring
TIME_TOL = 1e-8  # [s] see the module docstring
DISPLACEMENTS = slice(0, 3)


def _rhs(time, y, p, contact, stop, r0, slope, t0):
    """The equations of motion, absolute forces, deviations from static equilibrium."""
    zs, zb, zw, vs, vb, vw = y
    road = r0 + slope * (time - t0)
    seat = p.k_seat * (zs - zb) + p.c_seat * (vs - vb)  # pulls the seat down when extended
    susp = p.k_susp * (zb - zw) + p.c_susp * (vb - vw)
    comp = p.static_deflections["tyre"] + road - zw  # tyre compression
    tyre = p.k_tyre * comp + p.c_tyre * (slope - vw) if contact else 0.0  # total, upward on the wheel
    ext = zb - zw
    if stop == "bump":  # upward on the body, downward on the wheel
        stop_force = p.k_stop * (-ext - p.bump_clearance)
    elif stop == "rebound":
        stop_force = -p.k_stop * (ext - p.rebound_clearance)
    else:
        stop_force = 0.0
    # Static: the springs carry the weights, so the wheel's own weight and the tyre's static
    # load appear as the constant -static_tyre_load beside the total tyre force.
    return [vs, vb, vw, -seat / p.m_seat, (seat - susp + stop_force) / p.m_body,
            (susp - stop_force + tyre - p.static_tyre_load) / p.m_wheel]


def _events(p, contact, stop, r0, slope, t0):
    """(function, direction, new contact, new stop) of each way out of the mode."""
    delta = p.static_deflections["tyre"]

    def comp(time, y, *args):
        return delta + r0 + slope * (time - t0) - y[2]

    def force(time, y, *args):
        return p.k_tyre * comp(time, y) + p.c_tyre * (slope - y[5])

    def bump(time, y, *args):
        return -(y[1] - y[2]) - p.bump_clearance

    def rebound(time, y, *args):
        return (y[1] - y[2]) - p.rebound_clearance

    def pressed(time, y, *args):  # > 0 where the tyre is compressed and would push
        return min(comp(time, y), force(time, y) / p.k_tyre)

    out = [(force, -1, False, stop) if contact else (pressed, 1, True, stop)]
    if stop == "none":
        if math.isfinite(p.bump_clearance):
            out.append((bump, 1, contact, "bump"))
        if math.isfinite(p.rebound_clearance):
            out.append((rebound, 1, contact, "rebound"))
    else:
        out.append((bump if stop == "bump" else rebound, -1, contact, "none"))
    return out


def oracle(p, t, road, y0=None, *, max_step=np.inf):
    """States (N x 6) at t and the switch log [(time, contact, stop)].

    The tyre is on the road while compressed and pushing (comp > 0 and k comp + c comp' > 0):
    it lifts off where the force falls through 0 and lands where min(comp, force / k) rises
    through 0. With tyre damping the force jumps where the road's slope does, so each piece
    starts by checking which phase holds there.
    """
    y = np.zeros(6) if y0 is None else np.asarray(y0, float)
    stop = "none"
    contact = None  # decided at the first piece's start
    states = np.empty((t.size, 6))
    states[0] = y
    log = []
    slopes = np.diff(road) / (t[1] - t[0])
    breaks = np.flatnonzero(np.diff(slopes) != 0) + 1  # samples where the slope changes
    edges = np.concatenate([[0], breaks, [t.size - 1]])
    for a, b in zip(edges[:-1], edges[1:]):
        t0, r0, slope = t[a], road[a], slopes[a]
        start = t0
        comp = p.static_deflections["tyre"] + r0 - y[2]
        pressed = comp > 0 and p.k_tyre * comp + p.c_tyre * (slope - y[5]) > 0
        if contact is None:
            contact = pressed
        elif pressed != contact:  # the force jumped with the slope: a switch at the sample
            contact = pressed
            log.append((t0, contact, stop))
        while start < t[b]:
            evs = _events(p, contact, stop, r0, slope, t0)
            for f, direction, _, _ in evs:
                f.terminal, f.direction = True, direction
            inside = t[a + 1:b + 1]
            inside = inside[inside > start]
            sol = scipy.integrate.solve_ivp(_rhs, (start, t[b]), y, method="DOP853", rtol=1e-10, atol=1e-12,
                                            t_eval=inside, events=[f for f, *_ in evs], max_step=max_step,
                                            args=(p, contact, stop, r0, slope, t0))
            got = np.asarray(sol.t)
            if got.size:
                first = int(np.searchsorted(t, got[0] - 1e-12))
                states[first:first + got.size] = sol.y.T
            if sol.status != 1:  # reached t[b]
                break
            which = next(i for i, te in enumerate(sol.t_events) if te.size)
            start, y = float(sol.t_events[which][0]), sol.y_events[which][0]
            _, _, contact, stop = evs[which]
            log.append((start, contact, stop))
        y = states[b]
    return states, log


def _switches(response):
    """[(time, kind)] of simulate_contact, kind "lift-off", "landing", "bump", "rebound" or
    "release" (a stop disengaging), in time order."""
    out = [(f.lift_off_s, "lift-off") for f in response.flights]
    out += [(f.landing_s, "landing") for f in response.flights if f.landing_s is not None]
    out += [(s.start_s, s.stop) for s in response.stop_contacts]
    out += [(s.end_s, "release") for s in response.stop_contacts if s.end_s is not None]
    return sorted(out)


def _oracle_switches(log):
    out, contact = [], True
    for time, new_contact, stop in log:
        if new_contact != contact:
            out.append((time, "landing" if new_contact else "lift-off"))
        else:
            out.append((time, "release" if stop == "none" else stop))
        contact = new_contact
    return out


def _compare(p, t, road, y0=None, **kwargs):
    """simulate_contact and the oracle agree: displacements, switch kinds and times."""
    ours = simulate_contact(p, t, road=road, initial_state=y0)
    states, log = oracle(p, t, road, y0, **kwargs)
    err = np.abs(ours.states[:, DISPLACEMENTS] - states[:, DISPLACEMENTS]).max()
    assert err <= DISP_TOL, f"displacement differs by {err:.2e} m"
    ours_log, ref_log = _switches(ours), _oracle_switches(log)
    assert [kind for _, kind in ours_log] == [kind for _, kind in ref_log], f"ours {ours_log}, oracle {ref_log}"
    assert len(ours.flights) == sum(kind == "lift-off" for _, kind in ref_log)
    worst = max([abs(a - b) for (a, _), (b, _) in zip(ours_log, ref_log)], default=0.0)
    assert worst <= TIME_TOL, f"switch times differ by up to {worst:.2e} s: ours {ours_log}, oracle {ref_log}"
    print(f"max displacement error {err:.1e} m, max switch-time error {worst:.1e} s, {len(ours_log)} switches")
    return ours


def _pothole(p, length, speed, *, depth=0.1):
    sc = scenarios.make("pothole", depth=depth, length=length, speed=speed)
    t = sc.time_grid(DT)
    return t, sc.inputs(t, p.wheel_radius).road


VEHICLES = {"ice": ICE, "ev": EV}
# Stops that the 0.1 m potholes below reach (their linear travel is -33 .. +30 mm and more):
# 20 mm of free compression, 15 mm of free extension, a stiff rubber stop.
STOPS = dict(bump_clearance=0.02, rebound_clearance=0.015, k_stop=200_000.0)


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize("speed", [2.0, 5.0, 10.0])
@pytest.mark.parametrize("length", [0.3, 0.6, 1.0])
def test_pothole_grid_matches_oracle(vehicle, speed, length):
    p = VEHICLES[vehicle]
    t, road = _pothole(p, length, speed)
    ours = _compare(p, t, road)
    if speed >= 5.0:
        assert ours.flights  # the fast potholes lift the tyre off


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize(("speed", "length"), [(2.0, 0.6), (10.0, 1.0)])
def test_pothole_with_stops_matches_oracle(vehicle, speed, length):
    p = VEHICLES[vehicle].replace(**STOPS)
    t, road = _pothole(p, length, speed)
    ours = _compare(p, t, road)
    assert {s.stop for s in ours.stop_contacts} == {"bump", "rebound"}  # both stops are reached


@pytest.mark.parametrize("stops", [False, True], ids=["no-stops", "stops"])
def test_iso_class_d_road_matches_oracle(stops):
    p = EV.replace(**STOPS) if stops else EV
    sc = scenarios.make("iso_road", road_class="D", speed=20.0, duration=2.0)  # 2 s keep the oracle quick
    t = sc.time_grid(DT)
    road = sc.inputs(t, p.wheel_radius).road
    ours = _compare(p, t, road)
    assert ours.flights  # a class D road at 20 m/s throws the tyre off


@pytest.mark.parametrize(("speed", "length"), [(5.0, 0.6), (10.0, 1.0)])
def test_damped_tyre_matches_oracle(speed, length):
    # A strongly damped tyre (time constant c / k = 8 ms): the force reaches 0 while the tyre
    # is still compressed, so lift-off comes before the compression does.
    p = ICE.replace(c_tyre=1000.0)
    t, road = _pothole(p, length, speed)
    ours = _compare(p, t, road)
    assert ours.flights


@pytest.mark.parametrize("params", [ICE.replace(**STOPS), ICE.replace(c_tyre=1000.0)],
                         ids=["stops", "damped-tyre"])
def test_coarse_steps_match_oracle(params):
    # At 4 ms a step is longer than the intra-step series' reach (balanced norm x step ~1.1 >
    # 0.5): the switch search walks 3 sub-steps per step. Same tolerances.
    sc = scenarios.make("pothole", depth=0.1, length=1.0, speed=10.0)
    t = sc.time_grid(4e-3)
    assert switching.mode(params, 4e-3, True, "none").nsub > 1
    _compare(params, t, sc.inputs(t, params.wheel_radius).road)


def test_flight_shorter_than_one_step_is_found():
    # The wheel starts 1 um short of leaving the road and moving up at 20 mm/s: its ~80 m/s^2
    # downward acceleration turns it round after 0.25 ms, 1.5 um above the road, so it flies
    # ~0.39 ms (0.06 .. 0.45 ms) inside the first 1 ms step, on the road at both samples.
    p = ICE
    t = np.arange(51) * DT  # 50 ms
    y0 = np.zeros(6)
    y0[2] = p.static_deflections["tyre"] - 1e-6  # [m] compression 1 um
    y0[5] = 0.02  # [m/s] wheel moving up
    # The oracle's steps must be shorter than the flight to see it: 10 us.
    ours = _compare(p, t, np.zeros(t.size), y0, max_step=1e-5)
    assert ours.in_contact.all()  # on the road at every sample
    (flight,) = ours.flights
    assert 0 < flight.lift_off_s < flight.landing_s < t[1]
    airborne = flight.landing_s - flight.lift_off_s
    assert airborne == pytest.approx(3.9e-4, rel=0.05)  # the estimate in the comment
    assert flight.max_gap_m == pytest.approx(0.02**2 / (2 * 79.6) - 1e-6, rel=0.05)  # v^2 / 2a - 1 um
