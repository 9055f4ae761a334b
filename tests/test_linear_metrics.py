"""Step metrics against closed forms."""

import math

import numpy as np
import pytest
import scipy.optimize

from linear_ref import ICE, ParameterError, step_metrics, step_metrics_table, step_response

DT = 1e-3  # [s] sample step; the metrics of sampled signals are good to about one step


def test_first_order_settling_time():
    tau = 0.2  # [s]
    t = np.arange(0, 3.0, DT)
    y = 1 - np.exp(-t / tau)
    m = step_metrics(t, y, final_value=1.0)
    # |y - 1| = exp(-t / tau) falls to 2% at tau ln 50.
    assert m.settling_time == pytest.approx(tau * math.log(50), abs=DT)
    assert m.criterion == "within 2% of final value 1"
    assert m.peak_time == pytest.approx(t[-1]) and m.overshoot < 0  # monotone: never exceeds 1
    wider = step_metrics(t, y, band=0.05, final_value=1.0)
    assert wider.settling_time == pytest.approx(tau * math.log(20), abs=DT)


def test_second_order_overshoot_and_peak_time():
    zeta, wn = 0.3, 2 * np.pi * 1.5  # [-], [rad/s]
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.arange(0, 6.0, DT)
    y = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    m = step_metrics(t, y, final_value=1.0)
    expected = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    # The sampled peak is within DT/2 of the true one, where y' = 0: the value error is
    # ~ y'' (DT/2)^2 / 2 ~ wn^2 * 1.4e-7 ~ 1.2e-5; 1e-4 covers it.
    assert m.overshoot == pytest.approx(expected, abs=1e-4)
    assert m.peak_time == pytest.approx(math.pi / wd, abs=DT)
    # Settling: no closed form for the oscillating error, so find the last 2% crossing of the
    # analytic signal by root finding, bracketed on a 10x finer grid.
    def excess(time):  # |y - 1| - 2%
        return np.abs(np.exp(-zeta * wn * time) * (np.cos(wd * time) + zeta / math.sqrt(1 - zeta**2)
                                                    * np.sin(wd * time))) - 0.02

    fine = np.arange(0, 6.0, DT / 10)
    k = np.flatnonzero(excess(fine) > 0)[-1]
    assert m.settling_time == pytest.approx(scipy.optimize.brentq(excess, fine[k], fine[k + 1]), abs=DT)


def test_zero_final_value_uses_peak_band():
    # y = t exp(-t / tau) (like a velocity after a step): peak tau / e at t = tau, returns to 0.
    tau = 0.1  # [s]
    t = np.arange(0, 2.0, DT)
    y = t * np.exp(-t / tau)
    m = step_metrics(t, y, final_value=0.0)
    assert m.peak == pytest.approx(tau / math.e, rel=1e-6)  # sampled on the peak: t = 0.1 is a sample
    assert m.peak_time == pytest.approx(tau, abs=DT)
    assert math.isnan(m.overshoot)
    settle = scipy.optimize.brentq(lambda s: s * math.exp(-s / tau) - 0.02 * tau / math.e, tau, 2.0)
    assert m.settling_time == pytest.approx(settle, abs=DT)
    assert m.criterion.startswith("within 2% of peak 0.03679 (final value 0)")
    # The default final value y[-1] ~ 2e-10 is below 1e-3 of the peak: also treated as zero.
    assert math.isnan(step_metrics(t, y).overshoot)


def test_never_leaves_band_and_never_settles():
    t = np.arange(0, 1.0, DT)
    assert step_metrics(t, 1 + 0.001 * np.sin(t), final_value=1.0).settling_time == 0.0  # 0.1% < 2%
    assert step_metrics(t, np.zeros_like(t)).settling_time == 0.0
    m = step_metrics(t, np.sin(2 * np.pi * 5 * t) + 0.5, final_value=0.5)
    assert math.isnan(m.settling_time)
    assert m.criterion == "not settled within 2% of final value 0.5 by t = 0.999"


def test_negative_step_overshoot_sign():
    t = np.arange(0, 3.0, DT)
    y = -(1 - np.exp(-2 * t) * np.cos(6 * t))  # overshoots below -1
    m = step_metrics(t, y, final_value=-1.0)
    assert m.peak < -1 and m.overshoot > 0  # overshoot measured in the step's direction


@pytest.mark.parametrize("band", [0.0, 1.0, -0.1, 1.5, True, "2%"])
def test_bad_band(band):
    with pytest.raises(ParameterError, match=r"band must be a fraction in \(0, 1\)"):
        step_metrics([0.0, 1.0], [0.0, 1.0], band=band)


def test_bad_signals():
    with pytest.raises(ParameterError, match="same length"):
        step_metrics([0.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ParameterError, match="strictly increasing"):
        step_metrics([0.0, 0.0], [0.0, 1.0])
    with pytest.raises(ParameterError, match="finite"):
        step_metrics([0.0, 1.0], [0.0, np.nan])


def test_table_on_a_response():
    t = np.arange(3001) * DT
    res = step_response(ICE, t)
    table = step_metrics_table(res, ["body_disp", "body_vel"], final_values={"body_disp": 1.0})
    assert table["body_disp"].final_value == 1.0
    direct = step_metrics(t, res["body_disp"], final_value=1.0)
    assert table["body_disp"].settling_time == direct.settling_time
    assert math.isnan(table["body_vel"].overshoot)  # y[-1] of a velocity is ~0
