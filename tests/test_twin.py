"""The kinematic twin from MuJoCo's integrators as linear maps (qc_mujoco.sim.twin) against a real
MuJoCo twin, and the error budget a terrain run reports with it, from one rollout."""

import numpy as np
import pytest

import linear_ref
from qc_mujoco.sim import engine, twin
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.grading.compare import DISPLACEMENTS

INTEGRATORS = ["RK4", "Euler", "implicit", "implicitfast", "discrete"]
# 1e-12 of the 0.1 m pothole: the map and MuJoCo's rollout differ by round-off alone
# (measured <= 3e-15 m over 26,800 steps at 0.25 ms, 2e-16 m at 1 ms). At 1 ms RK4's own
# integration error on this road is 2e-9 m and the first-order ones' 2-6 mm, so a map that
# is not MuJoCo's (the exact discretisation, implicit's full damping matrix) fails by far.
ATOL_M = 1e-13


def _rolled_out(prepared):
    return engine.run_batch([twin.twin_run(prepared)], nthread=1)[0].channels


def _exact_zoh(prepared):
    """The exact linear response to the twin's held road: what the integration share is against."""
    return linear_ref.simulate(prepared.built.params, prepared.inputs.t, road=twin.mid_step_road(prepared), hold="zoh")


@pytest.mark.parametrize("vehicle, overrides", [
    ("ev", None), ("ice", None),
    ("ev", {"c_tyre": 300.0}),  # a tyre damper: the twin's mocap road has no velocity
    ("ice", {"bump_clearance": 0.1, "rebound_clearance": 0.1, "k_stop": 1e5}),  # stops, never reached here
], ids=["ev", "ice", "ev-tyre-damper", "ice-stops-unreached"])
@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_the_map_is_mujocos_twin_to_round_off(vehicle, overrides, integrator):
    params = runner.resolve_params(vehicle, overrides)
    prepared = runner.prepare(vehicle, scenarios.make("pothole", speed=5.0), params=params,
                              integrator=integrator, timestep=1e-3)
    exact = twin.exact_displacements(prepared)
    assert exact is not None, "the map should hold for every MuJoCo integrator"
    rolled, zoh = _rolled_out(prepared), _exact_zoh(prepared)
    for name in DISPLACEMENTS:
        np.testing.assert_allclose(exact[name], rolled[name], rtol=0, atol=ATOL_M, err_msg=name)
    # The test has power: the integrator's own error is far above the tolerance.
    assert max(np.abs(rolled[n] - zoh[n]).max() for n in DISPLACEMENTS) > 1e4 * ATOL_M


def test_a_terrain_run_rolls_out_once_with_the_same_budget(monkeypatch):
    sc = scenarios.make("pothole", speed=5.0)
    prepared = runner.prepare("ice", sc, integrator="Euler")
    batches = []
    real = engine.run_batch

    def spy(runs, *, nthread=None):
        batches.append(len(runs))
        return real(runs, nthread=nthread)

    monkeypatch.setattr(engine, "run_batch", spy)
    result = runner.execute("ice", sc, prepared, threads=2)
    assert batches == [1]  # the terrain run alone: no twin rollout
    monkeypatch.setattr(engine, "run_batch", real)
    with_rollout = runner.run_prepared("ice", sc, prepared, eng=result.engine, twin=_rolled_out(prepared))
    for name in DISPLACEMENTS:
        new, old = result.comparison.budget[name], with_rollout.comparison.budget[name]
        # Euler's share here is 4e-4: the two twins' round-off (1e-15 m) moves it by ~1e-12.
        assert new.integration == pytest.approx(old.integration, rel=1e-9), name
        assert new.contact == pytest.approx(old.contact, rel=1e-9), name
        assert new.linearisation == old.linearisation, name
    assert result.comparison.findings == with_rollout.comparison.findings


def test_a_twin_that_reaches_a_stop_is_rolled_out():
    # 1 cm of clearance each way: the EV's suspension moves about 6 cm on this pothole, so
    # the twin meets its stops and is no longer linear; MuJoCo's twin is used instead.
    params = runner.resolve_params("ev", {"bump_clearance": 0.01, "rebound_clearance": 0.01, "k_stop": 1e5})
    sc = scenarios.make("pothole", speed=5.0, duration=1.0)
    prepared = runner.prepare("ev", sc, params=params)
    assert twin.exact_displacements(prepared) is None
    rolled = _rolled_out(prepared)
    result = runner.execute("ev", sc, prepared)
    again = runner.run_prepared("ev", sc, prepared, eng=result.engine, twin=rolled)
    alone = runner.run_prepared("ev", sc, prepared, eng=result.engine)  # rolls the twin out itself
    assert result.comparison.budget == again.comparison.budget == alone.comparison.budget
    assert result.provenance["error_budget_twin"] == alone.provenance["error_budget_twin"] == "mujoco"
    assert result.comparison.budget["body_disp"].integration > 0.01  # the stops' force, not the integrator's


def test_a_map_that_is_not_mujocos_step_is_refused(monkeypatch):
    # implicit stepped as discrete (the full damping matrix and the springs implicit): how
    # MuJoCo 4.1 does not step it; the check against MuJoCo's own step must catch it.
    real = twin.step_map

    def wrong(params, integrator, timestep):
        return real(params, "discrete" if integrator == "implicit" else integrator, timestep)

    twin._matches_mujoco.cache_clear()
    monkeypatch.setattr(twin, "step_map", wrong)
    prepared = runner.prepare("ev", scenarios.make("pothole", duration=0.5), integrator="implicit")
    try:
        assert twin.exact_displacements(prepared) is None
        ok = runner.prepare("ev", scenarios.make("pothole", duration=0.5), integrator="RK4")
        assert twin.exact_displacements(ok) is not None  # the other integrators' maps still hold
    finally:
        twin._matches_mujoco.cache_clear()


def test_step_maps_are_the_textbook_forms():
    # Independent of MuJoCo: RK4's map is the 4th-order Taylor polynomial of exp(hA), whose
    # gap to the exact one-step map is (hA)^5 / 120; Euler's the semi-implicit step.
    params, h = linear_ref.EV, 1e-3
    ss = linear_ref.state_space(params)
    phi, gamma = twin.step_map(params, "RK4", h)
    exact_phi, exact_gamma, _ = linear_ref.discretise(ss.A, ss.B[:, :1], h, hold="zoh")
    ha = h * np.asarray(ss.A)
    gap = np.linalg.matrix_power(ha, 5) / 120  # the next terms are hA / 6 of it (||hA|| ~ 0.1 here)
    np.testing.assert_allclose(phi - exact_phi, -gap, rtol=0.1, atol=0.02 * np.abs(gap).max())
    gap_b = h * np.linalg.matrix_power(ha, 4) @ ss.B[:, 0] / 120
    np.testing.assert_allclose(gamma - exact_gamma[:, 0], -gap_b, rtol=0.1, atol=0.02 * np.abs(gap_b).max())
    phi_e, gamma_e = twin.step_map(params, "Euler", h)
    v_new = np.eye(3, 6, 3) + h * np.asarray(ss.A)[3:]
    np.testing.assert_allclose(phi_e[3:], v_new, rtol=0, atol=1e-15)
    np.testing.assert_allclose(phi_e[:3], np.eye(3, 6) + h * v_new, rtol=0, atol=1e-15)
    np.testing.assert_allclose(gamma_e, h * np.concatenate([h * ss.B[3:, 0], ss.B[3:, 0]]), rtol=0, atol=1e-18)
