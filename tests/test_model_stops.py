"""Bump and rebound stops in the MuJoCo model (qc_mujoco.sim.mjcf_params): the force the model
applies is the stop formula, a drop into the stop follows the exact piecewise-linear
solution, the stops read back, and without stops the model is exactly the one without them.

Run as a script (``python tests/test_model_stops.py``) it prints the measurement behind the
choice of a dead-band tendon spring over a tendon limit (see models/README.md)."""

import dataclasses
import math

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from linear_ref import EV, ICE
from qc_mujoco.sim import mjcf_params, model
from qc_mujoco.scenario import terrain
from qc_mujoco.errors import QcError
from qc_mujoco.sim.mjcf_params import STOP_TENDON

BUMP, REBOUND, K_STOP = 0.02, 0.03, 2.0e5  # m, m, N/m: a stiff stop 20 mm / 30 mm from static
STOPS = EV.replace(bump_clearance=BUMP, rebound_clearance=REBOUND, k_stop=K_STOP)


def formula(params, s: float) -> float:
    """The stops' force on the body [N], up positive, at suspension extension s [m] from
    static (the definition in QuarterCarParams; the wheel gets the opposite)."""
    if -s > params.bump_clearance:
        return params.k_stop * (-s - params.bump_clearance)  # pushes body and wheel apart
    if s > params.rebound_clearance:
        return -params.k_stop * (s - params.rebound_clearance)  # pulls them together
    return 0.0


def _passive_at(m: mujoco.MjModel, s: float) -> np.ndarray:
    """qfrc_passive with the body at extension s above a wheel at rest, nothing moving."""
    d = mujoco.MjData(m)
    d.qpos[m.jnt_qposadr[m.joint("body_z").id]] = s
    mujoco.mj_forward(m, d)
    return d.qfrc_passive.copy()


DEFLECTIONS = [-(BUMP + 0.01), -(BUMP + 1e-3), -(BUMP + 1e-6), -BUMP / 2, 0.0, REBOUND / 2, REBOUND + 1e-6,
               REBOUND + 1e-3, REBOUND + 0.01]


@pytest.mark.parametrize("kinematic", [False, True], ids=["contact", "kinematic"])
@pytest.mark.parametrize("s", DEFLECTIONS, ids=lambda s: f"{s * 1000:+.3f}mm")
def test_stop_force_is_the_formula(s, kinematic):
    """The stop force is what the model with stops applies beyond the model without them,
    in the same state: on the body, the formula; on the wheel, its opposite."""
    with_stops = model.build("ev", STOPS, terrain=terrain.flat(-5, 5), kinematic=kinematic).model
    without = model.build("ev", EV, terrain=terrain.flat(-5, 5), kinematic=kinematic).model
    extra = _passive_at(with_stops, s) - _passive_at(without, s)
    body, wheel = (with_stops.jnt_dofadr[with_stops.joint(f"{b}_z").id] for b in ("body", "wheel"))
    want = formula(STOPS, s)
    # 1e-9 relative: the tendon computes (L0 + s) - (L0 - clearance), whose rounding is
    # ~1e-16 L0 / 1e-6 m = 4e-11 of the force at the smallest deflection; the other passive
    # forces (kN) cancel in the difference to ~1e-13 N. In the dead band the force is 0 exactly.
    assert extra[body] == pytest.approx(want, rel=1e-9, abs=1e-9 if want == 0 else 0)
    assert extra[wheel] == pytest.approx(-want, rel=1e-9, abs=1e-9 if want == 0 else 0)
    others = np.delete(extra, [body, wheel])
    assert np.all(others == 0.0)


def test_stop_tendon_reads_its_force_from_its_length():
    """The same check through the tendon itself: its spring force from data.ten_length and
    the dead band, against the formula on s from qpos."""
    m = model.build("ice", ICE.replace(bump_clearance=BUMP, k_stop=K_STOP), kinematic=True).model
    tid = m.tendon(STOP_TENDON).id
    lo, hi = m.tendon_lengthspring[tid]
    assert hi == math.inf  # no rebound stop
    for s in (-(BUMP + 0.005), -BUMP / 2, 0.05):
        d = mujoco.MjData(m)
        d.qpos[m.jnt_qposadr[m.joint("body_z").id]] = s
        mujoco.mj_forward(m, d)
        length = d.ten_length[tid]
        tension = -K_STOP * (length - lo) if length < lo else 0.0  # > 0 pushes apart
        assert tension == pytest.approx(formula(ICE.replace(bump_clearance=BUMP, k_stop=K_STOP), s), rel=1e-9,
                                        abs=1e-9)


def _reference_drop(params, t: np.ndarray, v0: float) -> np.ndarray:
    """Exact s(t) for the body launched at v0 [m/s] on the kinematic flat road: the three
    masses, springs, dampers and the stops, by scipy's DOP853 at tight tolerances."""
    p = params

    def rhs(_, y):
        zs, zb, zw, vs, vb, vw = y
        seat = -p.k_seat * (zs - zb) - p.c_seat * (vs - vb)
        susp = -p.k_susp * (zb - zw) - p.c_susp * (vb - vw)
        stop = formula(p, zb - zw)
        return [vs, vb, vw, seat / p.m_seat, (-seat + susp + stop) / p.m_body,
                (-susp - stop - p.k_tyre * zw - p.c_tyre * vw) / p.m_wheel]

    sol = solve_ivp(rhs, (t[0], t[-1]), [0, 0, 0, 0, v0, 0], method="DOP853", t_eval=t, rtol=1e-11, atol=1e-13,
                    max_step=1e-4)
    return sol.y[1] - sol.y[2]


def _engine_drop(params, v0: float, seconds: float, timestep: float) -> tuple[np.ndarray, np.ndarray]:
    built = model.build("ev", params, kinematic=True, timestep=timestep)
    m = built.model
    d = mujoco.MjData(m)
    body, wheel = built.joint_dof("body_z"), built.joint_dof("wheel_z")
    d.qvel[body] = v0
    n = int(round(seconds / timestep))
    s = np.empty(n + 1)
    for i in range(n + 1):
        s[i] = d.qpos[built.joint_qpos("body_z")] - d.qpos[built.joint_qpos("wheel_z")]
        if i < n:
            mujoco.mj_step(m, d)
    return np.arange(n + 1) * timestep, s


@pytest.mark.parametrize("v0", [-1.5, 2.0], ids=["into_bump", "into_rebound"])
def test_a_drop_into_the_stop_follows_the_exact_solution(v0):
    t, s = _engine_drop(STOPS, v0, 0.6, 1e-3)
    exact = _reference_drop(STOPS, t, v0)
    engaged = np.abs(np.array([formula(STOPS, x) for x in exact])) > 0
    assert engaged.sum() > 50  # it does reach the stop, for tens of milliseconds
    # 1e-6 m: RK4 at 1 ms measured 8e-8 m here (the force's kink at the clearance brings
    # the order down from 4 to about 2); 1e-6 is 0.005% of the 20-30 mm clearance.
    assert np.abs(s - exact).max() < 1e-6
    no_stops = _engine_drop(EV, v0, 0.6, 1e-3)[1]
    assert np.abs(no_stops - exact).max() > 1e-3  # without stops it goes millimetres further


@pytest.mark.parametrize("params", [STOPS, ICE.replace(bump_clearance=0.01, k_stop=1e5),
                                    ICE.replace(rebound_clearance=0.05, k_stop=3e4)], ids=["both", "bump", "rebound"])
def test_stops_round_trip_through_the_spec(params):
    vehicle = "ev" if params.m_wheel == EV.m_wheel else "ice"
    for kinematic in (False, True):
        got = model.read_params(model.build(vehicle, params, kinematic=kinematic).model).to_dict()
        assert got == pytest.approx(params.to_dict(), rel=1e-12), kinematic


def test_without_stops_the_model_is_the_one_without_the_feature():
    base = model.build("ice", ICE)
    # k_stop alone, both clearances inf: has_stops is False, so nothing is added.
    idle = model.build("ice", ICE.replace(k_stop=K_STOP))
    assert base.model.ntendon == idle.model.ntendon == 3
    assert idle.model_hash == base.model_hash  # every number, name and option alike
    assert model.read_params(base.model).bump_clearance == math.inf and model.read_params(base.model).k_stop == 0.0
    with_stops = model.build("ice", ICE.replace(bump_clearance=BUMP, k_stop=K_STOP))
    assert with_stops.model.ntendon == 4 and with_stops.model_hash != base.model_hash


def test_applying_params_again_replaces_the_stops():
    spec = model.load_spec("ev")
    model.apply_params(spec, STOPS)
    model.apply_params(spec, STOPS.replace(k_stop=1e5))
    model.apply_params(spec, dataclasses.replace(EV))
    assert [t.name for t in spec.tendons] == ["seat_spring", "suspension", "tyre"]


def test_a_bump_clearance_past_the_suspension_length_is_refused():
    with pytest.raises(QcError, match=r"bump_clearance must be below the suspension's length 0.36 m"):
        model.build("ice", ICE.replace(bump_clearance=0.4, k_stop=K_STOP))


# --- The rejected alternative: a tendon limit (a soft constraint) -------------------------

def _limit_model(params, d_imp: float) -> tuple[mujoco.MjModel, int]:
    """The kinematic EV with the bump stop as a tendon limit instead, its direct-format
    stiffness chosen so that its static rate is k_stop (MuJoCo's rest penetration
    r = a (1 - d) / stiffness, a the unconstrained acceleration, for relative mass m_eff)."""
    spec = model.load_spec("ev")
    model.apply_params(spec, params.replace(bump_clearance=math.inf, rebound_clearance=math.inf))
    model.use_kinematic_road(spec)
    length = mjcf_params.suspension_length(spec, params.wheel_radius)
    tendon = spec.add_tendon(name="limit_stop", limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                             range=[length - params.bump_clearance, 1e9])
    tendon.wrap_site("wheel_hub")
    tendon.wrap_site("body_bottom")
    m_eff = 1.0 / (1.0 / params.m_body + 1.0 / params.m_wheel)
    tendon.solref_limit = [-params.k_stop * (1 - d_imp) / m_eff, 0.0]
    tendon.solimp_limit = [d_imp, d_imp, 0.001, 0.5, 2.0]
    m = spec.compile()
    return m, m.tendon("limit_stop").id


def limit_force_at_rest(deflection: float, load: float, d_imp: float = 0.9) -> float:
    """The tendon limit's force [N] with the suspension ``deflection`` [m] past the bump
    clearance, nothing moving, ``load`` [N] pushing the body down."""
    m, tid = _limit_model(STOPS, d_imp)
    d = mujoco.MjData(m)
    d.qpos[m.jnt_qposadr[m.joint("body_z").id]] = -(BUMP + deflection)
    d.qfrc_applied[m.jnt_dofadr[m.joint("body_z").id]] = -load
    mujoco.mj_forward(m, d)
    return float(sum(d.efc_force[i] for i in range(d.nefc)
                     if d.efc_type[i] == mujoco.mjtConstraint.mjCNSTR_LIMIT_TENDON and d.efc_id[i] == tid))


def limit_drop(v0: float, seconds: float, timestep: float, d_imp: float = 0.9) -> tuple[np.ndarray, np.ndarray]:
    """s(t) of the drop with the bump stop as the tendon limit (RK4)."""
    m, _ = _limit_model(STOPS, d_imp)
    m.opt.timestep = timestep
    d = mujoco.MjData(m)
    body, wheel = (m.jnt_qposadr[m.joint(f"{b}_z").id] for b in ("body", "wheel"))
    d.qvel[m.jnt_dofadr[m.joint("body_z").id]] = v0
    n = int(round(seconds / timestep))
    s = np.empty(n + 1)
    for i in range(n + 1):
        s[i] = d.qpos[body] - d.qpos[wheel]
        if i < n:
            mujoco.mj_step(m, d)
    return np.arange(n + 1) * timestep, s


def test_a_tendon_limit_would_not_give_the_stop_formula():
    """Why the stops are a spring: a limit's force comes out of the constraint solver, so at
    rest it depends on the other loads, not on the deflection alone."""
    deflection = 0.005
    want = K_STOP * deflection
    unloaded, pushed = limit_force_at_rest(deflection, 0.0), limit_force_at_rest(deflection, 1e4)
    assert unloaded == 0.0  # the springs alone already push the body up: the limit is idle
    assert abs(pushed - want) > 0.01 * want or abs(unloaded - want) > 0.01 * want


if __name__ == "__main__":
    print(f"bump stop {BUMP * 1000:g} mm from static, k_stop {K_STOP:g} N/m, EV, kinematic road")
    print("force at rest [N] at deflections past the clearance, under loads pushing the body down:")
    for d_imp in (0.9, 0.9999):
        for load in (0.0, 3e3, 1e4):
            row = ", ".join(f"{x * 1000:g} mm: {limit_force_at_rest(x, load, d_imp):.1f}" for x in (0.001, 0.005, 0.01))
            print(f"  tendon limit (impedance {d_imp:g}), load {load:g} N: {row}")
    row = ", ".join(f"{x * 1000:g} mm: {formula(STOPS, -(BUMP + x)):.1f}" for x in (0.001, 0.005, 0.01))
    print(f"  dead-band tendon spring (= the formula, any load): {row}")
    v0 = -1.5
    print(f"drop: body launched at {v0:g} m/s, 0.6 s, RK4; max |s - exact| [m] and deepest compression [m]:")
    for dt in (1e-3, 1e-4):
        t, s = _engine_drop(STOPS, v0, 0.6, dt)
        exact = _reference_drop(STOPS, t, v0)
        print(f"  spring, dt {dt:g} s: {np.abs(s - exact).max():.2e}, {-s.min():.5f} (exact {-exact.min():.5f})")
        _, s_free = _engine_drop(EV, v0, 0.6, dt)
        print(f"  no stop at all, dt {dt:g} s: {np.abs(s_free - exact).max():.2e}, {-s_free.min():.5f}")
        for d_imp in (0.9, 0.9999):
            _, s_lim = limit_drop(v0, 0.6, dt, d_imp)
            print(f"  limit (impedance {d_imp:g}), dt {dt:g} s: {np.abs(s_lim - exact).max():.2e}, {-s_lim.min():.5f}")
