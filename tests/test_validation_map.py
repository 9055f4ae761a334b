"""The agreement map: graded against the exact contact reference at the default settings,
the linear model's own error as a second map, the stops cells, and the map's check."""

import dataclasses

import numpy as np
import pytest

import linear_ref
from qc_mujoco.grading import compare, flights
from qc_mujoco.sim import engine
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses.validation import FULL, QUICK, agreement, agreement_summary, grading
from qc_mujoco.analyses.validation.config import STOPS_5_M_S
from qc_mujoco.analyses.validation.convergence import _flights

# The lift-off pothole of issue 9 (0.1 m deep, 0.6 m long, 5 m/s): the exact reference's
# tyre flies, the linear model's pulls on the road.
LIFT_OFF = dict(speed=5.0, depth=0.1, length=0.6)
ONE_CELL = QUICK.replace(name="one", vehicles=("ice",), map_speeds=(LIFT_OFF["speed"],),
                         map_depths=(LIFT_OFF["depth"],), map_lengths=(LIFT_OFF["length"],), map_stops=())


def _nrmse(a, b) -> float:
    """RMS of a - b over the peak-to-peak of b: the NRMSE written out here, apart from compare."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.sqrt(np.mean((a - b) ** 2)) / np.ptp(b))


@pytest.fixture(scope="module")
def one_cell():
    return agreement.agreement_map(ONE_CELL)


def test_the_map_runs_at_the_default_step_and_grades_against_the_exact_reference(one_cell):
    sc = scenarios.make("pothole", **LIFT_OFF)
    # the scenario's default (qc_mujoco.scenario.defaults), not a forced 1 ms
    assert one_cell.timestep_range == (sc.timestep, sc.timestep) and one_cell.integrator == sc.integrator
    assert set(one_cell.verdict.ravel()) <= set(compare.VERDICTS)
    # Independently: the engine run and the exact contact reference on the same road samples.
    prepared = runner.prepare("ice", sc)
    eng = engine.run_batch([prepared], nthread=1)[0]
    t, road = prepared.inputs.t, prepared.inputs.road
    params = prepared.built.params
    exact = linear_ref.simulate_contact(params, t, road=road)
    linear = linear_ref.simulate(params, t, road=road, hold=sc.hold)
    names = compare.DISPLACEMENTS
    # The same deterministic runs (determinism is checked bit for bit by sanity): only the
    # order of floating-point sums may differ, ~1e-16 relative.
    assert one_cell.nrmse[0, 0, 0, 0] == pytest.approx(max(_nrmse(eng.channels[n], exact[n]) for n in names),
                                                       rel=1e-9)
    assert one_cell.linear_model_nrmse[0, 0, 0, 0] == pytest.approx(
        max(_nrmse(linear[n], exact[n]) for n in names), rel=1e-9)
    # The exact reference flies here and the engine sees it; the linear model is outside
    # the tolerance (issue 9 measured 8-16% on the 0.1 m potholes), MuJoCo within it.
    assert one_cell.reference_flights[0, 0, 0, 0] == len(exact.flights) >= 1
    assert one_cell.missed_flights[0, 0, 0, 0] == 0 and one_cell.lift_off[0, 0, 0, 0]
    assert one_cell.reference_lift_off[0, 0, 0, 0]
    assert one_cell.verdict[0, 0, 0, 0] == "pass" and one_cell.nrmse[0, 0, 0, 0] <= one_cell.tolerance
    assert one_cell.linear_model_nrmse[0, 0, 0, 0] > one_cell.tolerance
    assert not one_cell.linear_model_valid[0, 0, 0, 0]
    s = agreement_summary(one_cell)
    assert s.all_pass and s.linear_model_invalid == 1
    assert s.worst_linear_model_cell.nrmse == one_cell.linear_model_nrmse[0, 0, 0, 0]


def _synthetic(verdicts, missed, nrmse, linear):
    """A 1 x 1 x 1 x n map with the given cells (everything else as in a run without flights)."""
    n = len(verdicts)

    def arr(values, dtype=None):
        return np.asarray(values, dtype=dtype).reshape(1, 1, 1, n)

    zeros, false = arr([0] * n), arr([False] * n)
    nan = arr([np.nan] * n)
    return agreement.AgreementMap(
        ("ice",), np.array([0.3]), np.array([0.05]), np.arange(1.0, n + 1), nrmse=arr(nrmse), integration_nrmse=nan,
        worst_channel=arr(["wheel_disp"] * n, object), verdict=arr(verdicts, object),
        verdict_reason=arr([""] * n, object), lift_off=false, reference_lift_off=false, min_tyre_force_n=nan,
        reference_min_tyre_force_n=nan, linear_model_nrmse=arr(linear),
        linear_model_valid=arr([x <= 0.02 for x in linear]), reference_flights=arr(missed),
        missed_flights=arr(missed), spurious_flights=zeros, lift_off_time_error_s=nan, landing_time_error_s=nan,
        timestep_s=arr([2.5e-4] * n), tolerance=0.02, integrator="RK4", flight_time_tolerance_s=1e-3)


def test_summary_counts_and_the_map_check():
    good = _synthetic(["pass", "pass", "pass"], [0, 0, 0], [0.001, 0.004, 0.002], [0.0, 0.15, 0.03])
    s = agreement_summary(good)
    assert (s.passed, s.failed, s.missed_flights, s.linear_model_invalid) == (3, 0, 0, 2)
    assert s.worst_cell.speed_m_s == 2.0 and s.worst_cell.nrmse == 0.004
    assert s.worst_linear_model_cell.speed_m_s == 2.0 and s.worst_linear_model_cell.nrmse == 0.15
    assert s.all_pass
    assert [c.passed for c in grading.grade_agreement(QUICK, good)] == [True]
    # One failing cell, or one missed flight (even in a cell whose NRMSE passes), fails it.
    failing = _synthetic(["pass", "fail", "pass"], [0, 0, 0], [0.001, 0.03, 0.002], [0.0, 0.15, 0.03])
    missed = _synthetic(["pass", "pass", "pass"], [0, 1, 0], [0.001, 0.004, 0.002], [0.0, 0.15, 0.03])
    diverged = _synthetic(["pass", "diverged", "pass"], [0, 0, 0], [0.001, np.nan, 0.002], [0.0, np.nan, 0.03])
    for amap in (failing, missed, diverged):
        assert not agreement_summary(amap).all_pass
        assert [c.passed for c in grading.grade_agreement(QUICK, amap)] == [False]


def test_full_covers_the_issue_range_and_both_sizes_grade_the_map():
    for cfg in (QUICK, FULL):
        assert set(cfg.vehicles) == {"ice", "ev"}
        assert cfg.map_stops  # a stops row in both
    assert (min(FULL.map_speeds), max(FULL.map_speeds)) == (0.5, 10.0)
    assert (min(FULL.map_depths), max(FULL.map_depths)) == (0.01, 0.1)
    assert (min(FULL.map_lengths), max(FULL.map_lengths)) == (0.3, 1.0)
    assert len(FULL.map_speeds) > len(QUICK.map_speeds) and len(FULL.map_depths) > len(QUICK.map_depths)


@pytest.fixture(scope="module")
def stop_cell():
    cfg = QUICK.replace(name="stops", vehicles=("ice",), map_stops=(STOPS_5_M_S,))
    (cell,) = agreement.stop_cells(cfg)
    return cell


def test_the_stops_cell_reaches_both_stops_and_passes(stop_cell):
    assert stop_cell.engaged
    engaged = dict(stop_cell.reference_engagements)
    assert engaged["bump"] >= 1 and engaged["rebound"] >= 1
    assert stop_cell.run.verdict == "pass" and stop_cell.run.missed_flights == 0
    # The exact reference's stop contacts (located inside the sample interval) against the
    # travel read off its samples: the sampled maximum is at most the exact one, and the
    # suspension is nearly at rest at the turning point, so within a micrometre at 0.25 ms.
    params = runner.resolve_params("ice", STOPS_5_M_S.overrides)
    sc = scenarios.make("pothole", speed=STOPS_5_M_S.speed_m_s, depth=STOPS_5_M_S.depth_m,
                        length=STOPS_5_M_S.length_m)
    prepared = runner.prepare("ice", sc, params=params)
    exact = linear_ref.simulate_contact(params, prepared.inputs.t, road=prepared.inputs.road)
    ref = dict(stop_cell.reference_max_travel_m)
    for stop in agreement.STOPS:
        located = max(c.max_travel_m for c in exact.stop_contacts if c.stop == stop)
        assert ref[stop] <= located + 1e-12 and ref[stop] == pytest.approx(located, abs=1e-6)
    # The stops matter, and the engine has them: without stops the reference travels more
    # than 1 mm further past the bump clearance; the engine follows the stopped reference
    # within 0.5 mm (5% of the ~9 mm travel; its displacement NRMSE is ~0.1% of a ~0.1 m
    # range, ~0.1 mm).
    free = linear_ref.simulate_contact(runner.resolve_params("ice"), prepared.inputs.t, road=prepared.inputs.road)
    free_bump = float(np.max(-np.asarray(free["susp_defl"]))) - STOPS_5_M_S.bump_clearance_m
    assert free_bump > ref["bump"] + 1e-3
    for stop, travel in stop_cell.engine_max_travel_m:
        assert travel == pytest.approx(ref[stop], abs=5e-4)
    # The linear model has no stops and no lift-off: far outside, MuJoCo far inside.
    assert stop_cell.run.linear_model_nrmse > 10 * stop_cell.run.nrmse


def test_contact_convergence_reads_flights_as_the_runner_does():
    # At 1 ms (the coarsest contact step) the flights are the hardest to match: the two
    # readings must still be identical, record for record.
    sc = scenarios.make("pothole", **LIFT_OFF)
    res = runner.run("ev", sc, timestep=1e-3)
    mine = _flights(sc, res.params, res.engine, res.reference)
    theirs = res.comparison.flights
    assert isinstance(mine, flights.FlightAgreement)
    assert mine.engine_flights == theirs.engine_flights and len(mine.engine_flights) >= 1
    assert mine.missed_flights == theirs.missed_flights
    assert mine.lift_off_time_error_s == theirs.lift_off_time_error_s


def test_a_diverged_cell_is_marked_and_fails_the_check(monkeypatch):
    from qc_mujoco.errors import DivergenceError

    def diverge(*args, **kwargs):
        raise DivergenceError("diverged (test)")

    monkeypatch.setattr(runner, "run", diverge)
    amap = agreement.agreement_map(dataclasses.replace(ONE_CELL, map_speeds=(1.0, 2.0)))
    assert list(amap.verdict.ravel()) == ["diverged", "diverged"] and np.all(np.isnan(amap.nrmse))
    assert agreement_summary(amap).diverged == 2
    assert [c.passed for c in grading.grade_agreement(ONE_CELL, amap)] == [False]
