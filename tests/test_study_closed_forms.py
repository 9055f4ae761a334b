"""The studies' closed forms against independent computations: Gobbi and Mastinu's two-DOF
variances against the Lyapunov solution, the ev-retune grid's spectral metrics against a
time-domain run of the reference on a long generated ISO road."""

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from linear_ref import EV, ICE, simulate
from qc_mujoco.standards import iso2631, iso8608
from qc_mujoco.analyses.studies import ev_linear


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gobbi_mastinu_variances_equal_the_lyapunov_solution(seed):
    rng = np.random.default_rng(seed)
    ms, mu, k, c, kt = rng.uniform(200, 400), rng.uniform(30, 80), rng.uniform(1e4, 4e4), rng.uniform(1e3, 4e3), \
        rng.uniform(1e5, 3e5)
    # States: suspension travel, body velocity, tyre deflection, wheel velocity; input the
    # road velocity, white with unit intensity.
    a = np.array([[0, 1, 0, -1], [-k / ms, -c / ms, 0, c / ms], [0, 0, 0, 1], [k / mu, c / mu, -kt / mu, -c / mu]])
    b = np.array([[0.0], [0.0], [-1.0], [0.0]])
    p = solve_continuous_lyapunov(a, -b @ b.T)
    w = 0.7
    # rtol 1e-9: both are exact; what is left is the Lyapunov solver's round-off.
    assert ev_linear.travel_variance(m_s=ms, m_u=mu, c=c, w=w) == pytest.approx(w * p[0, 0], rel=1e-9)
    assert ev_linear.body_acc_variance(m_s=ms, m_u=mu, k=k, c=c, k_t=kt, w=w) == pytest.approx(
        w * a[1] @ p @ a[1], rel=1e-9)
    # c* minimises the body acceleration: neighbours on either side are worse.
    cs = ev_linear.optimal_damping(m_s=ms, m_u=mu, k=k, k_t=kt)
    f = [ev_linear.body_acc_variance(m_s=ms, m_u=mu, k=k, c=x, k_t=kt, w=w) for x in (0.99 * cs, cs, 1.01 * cs)]
    assert f[1] < f[0] and f[1] < f[2]


def test_spectral_metrics_equal_a_long_time_domain_run():
    v, dx = 20.0, 0.02
    road = iso8608.generate_road("C", 4000.0, dx=dx, seed=3, lead_in=0.0, taper=0.0)
    t = road.x / v
    r = simulate(EV, t, road=road.z, hold="foh")
    after = t > 5.0  # past the start-up transient (the slowest mode, ~1 Hz, has decayed)
    measured = np.array([
        iso2631.comfort_metrics(np.asarray(r["seat_acc"]), v / dx, window=after).a_w,
        np.sqrt(np.mean(np.asarray(r["tyre_force"])[after] ** 2)) / EV.static_tyre_load,
        np.sqrt(np.mean(np.asarray(r["susp_defl"])[after] ** 2)),
    ])
    # 3%: an RMS over ~195 s of a ~10 Hz-wide random signal scatters by about
    # 1 / sqrt(2 x 10 Hz x 195 s) = 1.6% (measured 0.1-0.3% on this seed).
    np.testing.assert_allclose(measured, ev_linear.spectral_metrics(EV, [v])[0], rtol=0.03)


def test_ratios_to_the_ice_are_the_same_on_every_road_class():
    speeds = [10.0, 25.0]
    ratios = [ev_linear.spectral_metrics(EV, speeds, road_class=c) / ev_linear.spectral_metrics(ICE, speeds, road_class=c)
              for c in ("B", "C", "D")]
    np.testing.assert_allclose(ratios[0], ratios[1], rtol=1e-12)  # round-off only: every metric is ~ sqrt(Gd(n0))
    np.testing.assert_allclose(ratios[2], ratios[1], rtol=1e-12)


def test_working_space_close_to_the_two_dof_form():
    # The EV's seat rides on the body and its tyre damping is small: the 3-DOF working
    # space is within 5% of the 2-DOF closed form (measured 2.2% low: the ISO band's lower
    # edge cuts the longest waves the white-velocity form includes).
    v = 20.0
    w = ev_linear.road_intensity(iso8608.ROAD_CLASSES["C"], iso8608.N0, v)
    gm = np.sqrt(ev_linear.travel_variance(m_s=EV.m_seat + EV.m_body, m_u=EV.m_wheel, c=EV.c_susp, w=w))
    assert ev_linear.spectral_metrics(EV, [v])[0, 2] == pytest.approx(gm, rel=0.05)


def test_pareto_3d_keeps_exactly_the_non_dominated():
    pts = np.array([[1, 1, 1], [2, 2, 2], [0.5, 3, 1], [1, 1, 1.5], [3, 0.2, 5]])
    assert list(ev_linear.pareto_3d(pts)) == [0, 2, 4]
