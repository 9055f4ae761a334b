"""Comparison metrics and contact diagnostics on hand-made signals with known answers."""

import numpy as np
import pytest

from linear_ref import Flight
from qc_mujoco.grading import compare, flights

T = np.arange(0, 1.0001, 1e-3)  # 1001 samples, 1 ms


def test_channel_metrics_of_a_known_offset():
    ref = np.sin(2 * np.pi * T)
    m = compare.channel_metrics(T, ref + 0.01, ref, "m")
    assert m.max_abs_error == pytest.approx(0.01)
    assert m.rms_error == pytest.approx(0.01)
    assert m.nrmse == pytest.approx(0.01 / 2.0, rel=1e-6)  # peak-to-peak of a unit sine is 2
    assert m.peak_time_reference == pytest.approx(0.25, abs=1e-3)


def _diag(in_contact, gap):
    return compare.contact_diagnostics(T, in_contact=in_contact, contact_force=np.where(in_contact, 1000.0, 0.0),
                                       gap=gap, reference_tyre_force=np.zeros_like(T), static_load=2000.0)


def test_flight_above_the_threshold_is_lift_off_and_chatter_is_not():
    in_contact = np.ones(T.size, bool)
    gap = np.zeros(T.size)
    in_contact[100:103] = False  # chatter: 3 samples, 20 um
    gap[100:103] = 20e-6
    in_contact[500:550] = False  # a real flight: 50 samples, up to 5 mm
    gap[500:550] = np.linspace(0, 5e-3, 50)
    d = _diag(in_contact, gap)
    assert d.lift_off and d.airborne_phases == 1
    assert d.first_lift_off_s == pytest.approx(0.5)
    assert d.airborne_time_s == pytest.approx(0.050)
    assert d.max_gap_m == pytest.approx(5e-3)
    assert d.chatter_phases == 1 and d.chatter_max_gap_m == pytest.approx(20e-6)


def test_only_chatter_means_the_tyre_stayed_on_the_road():
    in_contact = np.ones(T.size, bool)
    in_contact[::7] = False
    gap = np.where(in_contact, 0.0, 10e-6)
    d = _diag(in_contact, gap)
    assert not d.lift_off and d.airborne_time_s == 0.0 and d.first_lift_off_s is None
    assert d.chatter_phases == in_contact.size - in_contact.sum()


def test_reference_predicts_lift_off_when_its_tyre_would_pull():
    tyre = -2500.0 * np.sin(np.pi * T)  # dips to -2500 N against a 2000 N static load
    d = compare.contact_diagnostics(T, in_contact=None, contact_force=None, gap=None,
                                    reference_tyre_force=tyre, static_load=2000.0)
    assert d.reference_predicts_lift_off and d.reference_min_tyre_force_n == pytest.approx(-500.0, abs=1e-3)
    assert not d.applicable and not d.lift_off


def test_verdicts():
    ref = {n: np.sin(2 * np.pi * T) for n in compare.CHANNEL_UNITS}
    on_road = _diag(np.ones(T.size, bool), np.zeros(T.size))
    close = {n: v + 1e-3 for n, v in ref.items()}
    far = {n: v + 0.1 for n, v in ref.items()}
    assert compare.compare(T, close, ref, on_road, tolerance=0.01).verdict == "pass"
    assert compare.compare(T, far, ref, on_road, tolerance=0.01).verdict == "fail"
    # Against the exact contact reference a run with lift-off is graded too: close channels
    # pass when the flights agree and fail when the engine missed one.
    flying = np.ones(T.size, bool)
    flying[10:40] = False
    lifted = _diag(flying, np.where(flying, 0.0, 1e-3))
    seen = flights.agreement(T, flying, np.where(flying, 0.0, 1e-3), (Flight(0.0101, 0.0398, 1.1e-3),))
    missed = flights.agreement(T, np.ones(T.size, bool), np.zeros(T.size), (Flight(0.0101, 0.0398, 1.1e-3),))
    graded = compare.compare(T, close, ref, lifted, tolerance=0.01, flights=seen, reference_model="contact")
    assert graded.verdict == "pass" and "the 1 graded flight(s) agree" in graded.verdict_reason
    failed = compare.compare(T, close, ref, on_road, tolerance=0.01, flights=missed, reference_model="contact")
    assert failed.verdict == "fail" and "missed 1 flight(s)" in failed.verdict_reason


# Exact over the 1001 samples of T (one period of sin 2 pi t, both ends included): the sums
# of sin^2 and cos^2 over k = 0..1000 are 500 and 501, and the peak-to-peak of sin is 2.
# RMS / peak-to-peak, for an error of amplitude a:
CLOSED_FORMS = {"gain": (lambda ref, a: (1 + a) * ref, np.sqrt(500 / 1001) / 2),
                "quadrature": (lambda ref, a: ref + a * np.cos(2 * np.pi * T), np.sqrt(501 / 1001) / 2)}


@pytest.mark.parametrize("name", CLOSED_FORMS)
def test_nrmse_and_the_verdict_at_its_closed_form(name):
    engine_of, per_amplitude = CLOSED_FORMS[name]
    ref = np.sin(2 * np.pi * T)
    a = 0.02
    expected = a * per_amplitude  # 0.7068% (gain), 0.7075% (quadrature)
    assert compare.channel_metrics(T, engine_of(ref, a), ref).nrmse == pytest.approx(expected, rel=1e-12)  # rounding
    # The verdict is that NRMSE on every displacement against the tolerance (1% either side).
    on_road = _diag(np.ones(T.size, bool), np.zeros(T.size))
    channels = {n: ref for n in compare.CHANNEL_UNITS}
    engine = {n: engine_of(ref, a) for n in compare.CHANNEL_UNITS}
    assert compare.compare(T, engine, channels, on_road, tolerance=1.01 * expected).verdict == "pass"
    assert compare.compare(T, engine, channels, on_road, tolerance=0.99 * expected).verdict == "fail"


def test_linear_model_check_grades_the_linear_model_against_the_exact_one():
    exact = {n: np.sin(2 * np.pi * T) for n in compare.CHANNEL_UNITS}
    off = {n: v + 0.05 for n, v in exact.items()}  # 0.05 / 2 = 2.5% NRMSE on every channel
    off["tyre_force"] = -2500.0 * np.sin(np.pi * T)  # pulls: dips 500 N below a 2000 N static load
    lm = compare.linear_model_check(T, off, exact, static_load=2000.0, tolerance=0.02)
    assert not lm.valid and lm.channels["body_disp"] == pytest.approx(0.025, rel=1e-9)
    assert lm.tyre_pulls and lm.min_tyre_force_n == pytest.approx(-500.0, abs=1e-3)
    assert lm.first_pull_s == pytest.approx(np.arcsin(0.8) / np.pi, abs=1e-3)
    assert compare.linear_model_check(T, off, exact, static_load=2000.0, tolerance=0.03).valid
    # Kinematic: the linear model is the reference, valid while its tyre need not pull.
    kin = compare.linear_model_check(T, off, None, static_load=2000.0, tolerance=0.02)
    assert kin.channels == {} and not kin.valid and kin.tyre_pulls
