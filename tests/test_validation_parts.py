"""``qc_mujoco.analyses.validation``: its parts on small inputs, each against something independent."""

import dataclasses

import mujoco
import numpy as np
import pytest
from scipy import signal

import linear_ref
from qc_mujoco.sim import linearise, model
from qc_mujoco.analyses import validation
from qc_mujoco.fileio.jsonable import to_json
from qc_mujoco.analyses.validation import grading
from qc_mujoco.analyses.validation.config import RunLog
from qc_mujoco.analyses.validation.sanity import Sanity, StaticDrift, TyreDeflection

GRADED = [i for i in model.INTEGRATORS if i != "RK4"]  # what mjd_transitionFD linearises

# A matrix small enough for a test: one car, a 5 s multisine period.
TINY = validation.QUICK.replace(name="tiny", vehicles=("ice",), fr_period_s=5.0, fr_periods=1)


@pytest.mark.parametrize("order", [1.0, 2.0, 4.0])
def test_order_fit_recovers_a_known_slope_and_skips_the_floor(order):
    dt = 2e-3 / 2.0 ** np.arange(8)
    errors = 0.3 * (dt / 1e-3) ** order
    floor = errors < 1e-11
    # Below round-off the error stops falling and scatters: those points must not count.
    errors[floor] = 3e-13 * (1 + np.arange(floor.sum()) % 3)
    fit = validation.fit_order(dt, errors)
    assert fit.order == pytest.approx(order, rel=1e-9)  # exact power law on the points used
    np.testing.assert_array_equal(fit.used, ~floor)


def test_order_fit_needs_three_points_above_the_floor():
    fit = validation.fit_order([2e-3, 1e-3, 5e-4], [1e-10, 1e-12, 1e-13])
    assert np.isnan(fit.order) and fit.used.sum() == 1


def test_mjd_transition_fd_refuses_rk4():
    built = model.build("ice", kinematic=True, integrator="RK4", timestep=1e-3)
    with pytest.raises(mujoco.FatalError, match="RK4"):
        linearise.transition_fd(built)


def test_step_differences_reproduce_mjd_transition_fd():
    # The plain implementation (differences of mj_step) against MuJoCo's own.
    built = model.build("ev", kinematic=True, integrator="Euler", timestep=1e-3)
    np.testing.assert_allclose(linearise.transition_by_steps(built), linearise.transition_fd(built),
                               atol=1e-8)  # both centred, eps 1e-6: exact for this linear model up to round-off


@pytest.mark.parametrize("integrator", GRADED)
@pytest.mark.parametrize("vehicle", ["ice", "ev"])
def test_modes_from_mjd_transition_fd_at_10us_match_the_reference(vehicle, integrator):
    built = model.build(vehicle, kinematic=True, integrator=integrator, timestep=1e-5)
    found, method, _ = linearise.linearised_modes(built)
    ref = linear_ref.modes(linear_ref.PRESETS[vehicle])
    assert method == "mjd_transitionFD"
    assert sorted(found.labels) == sorted(ref.labels)
    order = [found.labels.index(label) for label in ref.labels]
    # First-order integrators are off by ~(omega dt): 0.06% at worst here; the bound is 0.2%.
    np.testing.assert_allclose(found.freqs_hz[order], ref.freqs_hz, rtol=2e-3)
    np.testing.assert_allclose(found.damping_ratios[order], ref.damping_ratios, rtol=2e-3)


def test_transfer_estimate_of_a_known_filter():
    # A second-order low-pass (2 Hz, zeta 0.3) driven by the multisine: the estimate at the
    # excited lines is its exact response (periodic input, rectangular window, no leakage).
    dt, period = 1e-3, 5.0
    t, u, lines = validation.multisine(period_s=period, periods=2, timestep=dt, band_hz=(0.5, 20.0), rms_m=1.0)
    wn, zeta = 2 * np.pi * 2.0, 0.3
    system = signal.dlti(*signal.cont2discrete(([wn**2], [1, 2 * zeta * wn, wn**2]), dt, method="bilinear")[:2],
                         dt=dt)
    _, y = signal.dlsim(system, u)
    n = round(period / dt)
    tf = validation.estimate_transfer(u[n:3 * n], {"y": y[n:3 * n, 0]}, fs=1 / dt, nperseg=n)
    band = np.isin(np.round(tf.freqs_hz, 9), np.round(lines, 9))
    _, exact = signal.dfreqresp(system, 2 * np.pi * tf.freqs_hz[band] * dt)
    err_db = 20 * np.log10(np.abs(tf.H["y"][band] / exact))
    assert band.sum() == lines.size
    assert np.abs(err_db).max() < 1e-6  # dB: what is left of the start-up transient after one period
    assert tf.coherence["y"][band].min() > 0.999


def test_engine_transfer_estimate_within_half_a_db_where_coherent():
    freq = validation.frequency_response(TINY)
    assert freq.max_error_db < 0.5
    for name in validation.BODE_OUTPUTS:
        tr = freq.transfer("ice", name)
        assert tr.coherence.min() > 0.95
        # The whole residual is the road's zero-order hold in the engine (sinc(f dt)).
        np.testing.assert_allclose(tr.error_db, freq.hold_db, atol=1e-4)



def _sanity(drift_m: float) -> Sanity:
    """A Sanity of two static runs, the larger moving ``drift_m``, and two tyre deflections."""
    drifts = (StaticDrift("ice", "contact", "RK4", 1e-9), StaticDrift("ev", "kinematic", "Euler", drift_m))
    tyres = (TyreDeflection("ice", 0.0189, 0.0188), TyreDeflection("ev", 0.0235, 0.0236))
    return Sanity(drifts, tyres, True, "EV pothole: all channels identical")


def test_a_check_keeps_its_value_and_bound_as_numbers_and_renders_them_in_one_template():
    drift, tyre, determinism = grading.grade_sanity(TINY, _sanity(3e-7))
    assert (drift.value, drift.bound, drift.comparison, drift.unit) == (3e-7, TINY.static_drift_m, "<=", "m")
    assert drift.passed == (3e-7 <= TINY.static_drift_m)
    assert drift.detail == "largest 3e-07 m (ev kinematic Euler), 2 runs: ICE x contact/kinematic x 2 integrators"
    # The detail is rendered from the numbers, not kept as text: another value, another detail.
    assert dataclasses.replace(drift, value=2e-6).detail.startswith("largest 2e-06 m (ev")
    # The largest relative error of the two cars (computed here from their millimetres).
    assert tyre.value == pytest.approx(max(abs(0.0189 / 0.0188 - 1), abs(0.0235 / 0.0236 - 1)), rel=1e-12)
    assert (tyre.bound, tyre.unit) == (TINY.tyre_deflection_rtol, "%")
    assert tyre.detail.startswith("largest error 0.532%: ICE 18.900 mm vs 18.800 mm (+0.532%), EV 23.500 mm")
    assert (determinism.value, determinism.detail) == (None, "EV pothole: all channels identical")


def test_a_blown_up_static_run_fails_its_check():
    drift = grading.grade_sanity(TINY, _sanity(float("nan")))[0]
    assert not drift.passed and drift.value == float("inf")  # a NaN counts as infinitely far


def test_validate_json_gives_each_check_its_numbers_beside_the_detail():
    log = RunLog()
    log.add("a", {})
    log.add("b", {"mjWARN_BADQACC": 2})
    check = grading.grade_warnings(log)
    assert not check.passed and check.detail == "1 of 2 runs warned, e.g. b: {'mjWARN_BADQACC': 2}"
    assert to_json(check) == {"name": "no MuJoCo warnings", "passed": False, "measures": "", "value": 1, "bound": 0,
                              "comparison": "==", "unit": "", "detail": check.detail}


@pytest.mark.parametrize("in_worker, threads", [(False, None), (True, 1)])
def test_a_batch_takes_one_thread_in_a_forked_worker(monkeypatch, in_worker, threads):
    from qc_mujoco.analyses.validation import config
    from qc_mujoco.pipeline import forked
    from qc_mujoco.sim import engine

    given = []
    monkeypatch.setattr(forked, "_IN_WORKER", in_worker)
    monkeypatch.setattr(engine, "run_isolated", lambda runs, *, nthread=None: given.append(nthread) or [])
    config.run_batch([], [], config.RunLog())
    assert given == [threads]
