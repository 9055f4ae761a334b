"""What would pass (qc_mujoco.analyses.advice): a failing run names a setting that passes when run on
its own, a pass names a cheaper setting only where one was run and passed, the order fit
against closed forms, and the ladder as frozen data through the API and the cache."""

import dataclasses
import math

import pytest

import qc_mujoco as qc
from qc_mujoco.analyses import advice
from qc_mujoco.analyses.advice import Ladder, Rung

# Issue 17's narrow pothole: EV, 0.079 m long, 0.063 m deep, 6.83 m/s, second order in the
# timestep at RK4 0.25 ms. Cut to 1 s (the pothole and the wheel's answer to it, measured
# 9.2% NRMSE at 0.25 ms, 2.3% at 0.125 ms): a fail whose ladder takes about a second. It
# passes at its default (qc_mujoco.scenario.defaults: Euler at 62.5 us), so the failing run
# is forced onto the previous default, RK4 at 0.25 ms.
NARROW = dict(speed=6.83, length=0.079, depth=0.063, duration=1.0)
FAILING = dict(integrator="RK4", timestep=2.5e-4)


@pytest.fixture(scope="module")
def failed():
    return qc.run("ev", "pothole", advice=True, **FAILING, **NARROW)


def test_a_failing_run_names_the_cheapest_setting_that_passes_it_run_on_its_own(failed):
    assert failed.verdict == "fail"
    ladder = failed.settings_advice
    best = ladder.cheapest_pass
    assert best is not None and best.passed and best in ladder.rungs
    # Every rung is a graded run: the advised setting, run alone, gives the same verdict and
    # the same NRMSE (the same deterministic simulation; 1e-12 leaves room for summation order).
    alone = qc.run("ev", "pothole", integrator=best.integrator, timestep=best.timestep, **NARROW)
    worst = alone.comparison.worst_displacement
    assert alone.verdict == "pass" and worst == best.worst
    assert alone.comparison.channels[worst].nrmse == pytest.approx(best.nrmse, rel=1e-12)
    # ...and it is the cheapest of the passing rungs measured.
    assert best.cost == min(r.cost for r in ladder.rungs if r.passed)
    # The findings and --json name it, with each rung's NRMSE and cost.
    text = failed.summary()
    assert f"--integrator {best.integrator} --timestep {best.timestep:g}" in text
    data = failed.to_dict()["settings_advice"]
    assert data["cheapest_pass"]["integrator"] == best.integrator
    assert data["cheapest_pass"]["timestep"] == best.timestep
    assert [(r["integrator"], r["nrmse"], r["cost_s_per_s"]) for r in data["rungs"]] == [
        (r.integrator, r.nrmse, r.cost) for r in ladder.rungs]


def test_the_failing_runs_order_is_fitted_from_its_own_error(failed):
    ladder = failed.settings_advice
    run, half = ladder.rungs[0], ladder.rungs[1]
    assert (run.role, half.role) == ("the run", "half the step") and half.timestep == run.timestep / 2
    # The issue measured second order on this pothole (4.06%, 1.03%, 0.26% at 0.25, 0.125,
    # 0.0625 ms); the fit is of this run's two NRMSEs, whatever they are.
    assert ladder.orders["RK4"] == pytest.approx(math.log2(run.nrmse / half.nrmse), rel=1e-12)
    assert 1.5 < ladder.orders["RK4"] < 2.5
    step = ladder.predicted["RK4"]
    predicted = [r for r in ladder.rungs if r.integrator == "RK4" and r.timestep == step]
    assert len(predicted) == 1 and predicted[0].verdict in ("pass", "fail")  # run, not extrapolated


@pytest.mark.parametrize("order", [1.0, 2.0, 4.0], ids=["first", "second", "fourth"])
def test_order_and_step_against_a_power_law(order):
    # e = C dt^p exactly: the fit returns p, and the predicted step reaches the target
    # (to the rounding down to two significant digits, at most 10% below).
    c, dt = 3.0e3, 2.5e-4
    error = lambda h: c * h**order  # noqa: E731
    assert advice.fitted_order(error(dt), error(dt / 2)) == pytest.approx(order, rel=1e-12)
    target = error(dt) / 10
    step = advice.predicted_step(dt, error(dt), order, target)
    exact = dt * 10 ** (-1 / order)
    assert 0.9 * exact <= step <= exact


def test_no_order_from_an_error_that_does_not_fall():
    assert math.isnan(advice.fitted_order(0.01, 0.02))
    assert math.isnan(advice.fitted_order(math.nan, 0.01))
    assert math.isnan(advice.predicted_step(1e-3, 0.04, math.nan, 0.01))


def _rung(integrator, timestep, verdict, cost, role="tried"):
    return Rung(integrator, timestep, role, verdict, nrmse=0.01, worst="body_disp", flights_agree=True, cost=cost)


def _ladder(*rungs):
    return Ladder("ev", "pothole", {}, 1.0, 0.02, 0.01, False, rungs)


def test_a_pass_names_a_cheaper_setting_only_where_one_was_run_and_passed():
    run = _rung("RK4", 2.5e-4, "pass", 0.07, "the run")
    assert _ladder(run, _rung("Euler", 5e-4, "fail", 0.01)).cheaper_pass is None  # cheaper, but failed
    assert _ladder(run, _rung("RK4", 1e-4, "pass", 0.2)).cheaper_pass is None  # passed, but dearer
    assert _ladder(run, Rung("Euler", 5e-4, "x", "diverged")).cheaper_pass is None  # never graded
    cheaper = _rung("Euler", 2.5e-4, "pass", 0.02)
    ladder = _ladder(run, _rung("Euler", 5e-4, "fail", 0.01), cheaper)
    assert ladder.cheaper_pass is cheaper is ladder.cheapest_pass


def test_a_passing_run_reports_a_cheaper_setting_that_passes_on_its_own():
    # At the previous default, RK4 at 0.25 ms (the default, Euler at 1 ms, is already the
    # cheapest the stiffness check allows here). The cheapest-looking setting, Euler at twice
    # the step (an eighth of RK4's work per simulated second), passes (measured 8e-5 NRMSE).
    result = qc.run("ev", "pothole", duration=2.0, advice=True, **FAILING)
    assert result.verdict == "pass"
    ladder = result.settings_advice
    cheaper = ladder.cheaper_pass
    assert cheaper is not None and cheaper in ladder.rungs[1:] and cheaper.passed and cheaper.cost < ladder.run.cost
    alone = qc.run("ev", "pothole", duration=2.0, integrator=cheaper.integrator, timestep=cheaper.timestep)
    assert alone.verdict == "pass"
    assert "a cheaper setting still passes: --integrator" in result.summary()


def test_advice_is_off_unless_asked_and_checked():
    result = qc.run("ev", "road_step", duration=0.5)
    assert result.settings_advice is None and result.to_dict()["settings_advice"] is None
    with pytest.raises(qc.QcError, match="advice must be True or False, got"):
        qc.run("ev", "road_step", duration=0.5, advice="yes")
    with pytest.raises(qc.QcError, match="takes qc.run's arguments but advice"):
        qc.find_settings("ev", "road_step", advice=True)


def test_find_settings_returns_the_ladder_as_frozen_data():
    ladder = qc.find_settings("ev", "pothole", workers=2, **FAILING, **NARROW)
    assert isinstance(ladder, Ladder) and ladder.full and all(isinstance(r, Rung) for r in ladder.rungs)
    with pytest.raises(dataclasses.FrozenInstanceError):
        ladder.tolerance = 1.0
    assert ladder.run.role == "the run" and ladder.run.verdict == "fail"
    # Every integrator graded at twice, once and half the run's step.
    for integrator in advice.INTEGRATORS:
        steps = {r.timestep for r in ladder.rungs if r.integrator == integrator}
        assert {5e-4, 2.5e-4, 1.25e-4} <= steps
    assert ladder.cheapest_pass is not None and ladder.cheapest_pass.passed
    front = ladder.front
    assert all(a.cost <= b.cost and a.nrmse > b.nrmse for a, b in zip(front, front[1:]))


def test_rungs_use_the_run_cache_when_the_run_does(tmp_path):
    first = qc.run("ev", "pothole", cache=tmp_path, advice=True, **NARROW)
    again = qc.run("ev", "pothole", cache=tmp_path, advice=True, **NARROW)
    assert not any(r.cached for r in first.settings_advice.rungs)
    assert all(r.cached for r in again.settings_advice.rungs)
    # Read back, every rung is the computed one: its NRMSE and its measured cost.
    strip = [dataclasses.replace(r, cached=False) for r in again.settings_advice.rungs]
    assert strip == list(first.settings_advice.rungs)
