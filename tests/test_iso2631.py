"""ISO 2631-1 Wk weighting and comfort metrics against the standard's defining formulas."""

import math

import numpy as np
import pytest

from qc_mujoco.standards import iso2631

FS = 1000.0  # [Hz]: a typical MuJoCo output rate (dt = 1 ms), well above the 100 Hz band limit


def _wk_reference(f):
    """|Wk| from ISO 2631-1 Annex A, written out as magnitudes of each factor in f/fc."""
    f = np.asarray(f, dtype=float)
    q1 = 1.0 / math.sqrt(2.0)

    def quad(r, q):  # |1 + j r/q - r^2| for r = f/fc
        return np.sqrt((1.0 - r**2) ** 2 + (r / q) ** 2)

    r1, r2 = f / 0.4, f / 100.0
    hh = r1**2 / quad(r1, q1)
    hl = 1.0 / quad(r2, q1)
    ht = np.sqrt(1.0 + (f / 12.5) ** 2) / quad(f / 12.5, 0.63)
    hs = quad(f / 2.37, 0.91) / quad(f / 3.35, 0.91) * (2.37 / 3.35) ** 2
    return hh * hl * ht * hs


def _sine(f, duration, amplitude=1.0, fs=FS):
    t = np.arange(int(round(duration * fs))) / fs
    return t, amplitude * np.sin(2.0 * np.pi * f * t)


# --- the analog weighting ---------------------------------------------------------------


@pytest.mark.parametrize("f", [0.05, 0.4, 1.0, 2.37, 3.35, 5.0, 12.5, 63.0, 100.0, 400.0])
def test_magnitude_equals_product_of_factors(f):
    # Same formula, different algebra (real magnitudes vs complex polynomials): agreement
    # to rounding, 1e-12.
    assert iso2631.wk_magnitude(f) == pytest.approx(_wk_reference(f), rel=1e-12)


def test_response_is_complex_and_shaped_like_input():
    f = np.array([[1.0, 2.0], [4.0, 8.0]])
    h = iso2631.wk_response(f)
    assert h.shape == f.shape and np.iscomplexobj(h)
    np.testing.assert_allclose(np.abs(h), iso2631.wk_magnitude(f))


# ISO 2631-1 Table 3, Wk factors x 1000 at nominal one-third-octave frequencies. The table
# gives three significant figures, so rounding alone reaches half a unit of the third
# figure, at most 0.5% (for an entry like 1xx); rel=0.5%.
@pytest.mark.parametrize(
    "f, table",
    [(0.5, 418), (1.0, 482), (2.0, 531), (4.0, 967), (8.0, 1036), (16.0, 768), (31.5, 405)],
)
def test_magnitude_matches_standard_table(f, table):
    assert 1000.0 * iso2631.wk_magnitude(f) == pytest.approx(table, rel=5e-3)


def test_low_frequency_asymptote():
    # Below f1 = 0.4 Hz the 2nd-order high-pass gives (f/f1)^2, times the upward step's
    # low-frequency gain (f5/f6)^2. At 1e-3 Hz the neglected terms are O((f/f1)^2) ~ 1e-5.
    f = 1e-3
    assert iso2631.wk_magnitude(f) == pytest.approx((f / 0.4) ** 2 * (2.37 / 3.35) ** 2, rel=1e-4)


def test_high_frequency_asymptote():
    # Above f2 = 100 Hz: low-pass (f2/f)^2 times the transition's f4^2/(f3 f), a -60 dB/decade
    # slope. At 10 kHz the neglected terms are O((f4/f)^2) ~ 2e-6.
    f = 1e4
    expected = (100.0 / f) ** 2 * 12.5**2 / (12.5 * f)
    assert iso2631.wk_magnitude(f) == pytest.approx(expected, rel=1e-4)
    ratio = iso2631.wk_magnitude(2 * f) / iso2631.wk_magnitude(f)
    assert ratio == pytest.approx(2.0**-3, rel=1e-4)


# --- the time-domain filter -------------------------------------------------------------

SINE_FREQS = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0]  # [Hz], ride range to the Wk tail
SETTLE = 10.0  # [s]: the slowest pole (0.4 Hz, zeta 0.71) has decayed by e^-17.8
MEASURE = 20.0  # [s]: a whole number of periods at every SINE_FREQS


@pytest.mark.parametrize("f", SINE_FREQS)
def test_iir_sine_gain_equals_analog_magnitude(f):
    _, x = _sine(f, SETTLE + MEASURE)
    y = iso2631.wk_filter(x, FS)[int(SETTLE * FS):]
    gain = math.sqrt(2.0 * np.mean(y**2))
    # The bilinear transform warps frequency by about (pi f/fs)^2 / 3 away from each
    # prewarp point; |Wk| has a log-slope of at most ~1.5 there, so the gain error is below
    # (pi f/fs)^2 / 2 (1.2% at 50 Hz, 1e-6 at 0.5 Hz), plus 1e-4 for the RMS estimate.
    rtol = 1e-4 + (math.pi * f / FS) ** 2 / 2.0
    assert gain == pytest.approx(iso2631.wk_magnitude(f), rel=rtol)


@pytest.mark.parametrize("f", SINE_FREQS)
def test_fft_sine_gain_is_exact(f):
    _, x = _sine(f, SETTLE + MEASURE)
    y = iso2631.wk_filter(x, FS, method="fft")[int(SETTLE * FS):]
    # Exact weighting at each DFT bin; left over is the e^-17.8 start-up transient: 1e-6.
    assert math.sqrt(2.0 * np.mean(y**2)) == pytest.approx(iso2631.wk_magnitude(f), rel=1e-6)


def test_iir_agrees_with_fft_on_broadband_signal():
    rng = np.random.default_rng(1)
    x = rng.standard_normal(int(30 * FS))  # 30 s of white noise up to 500 Hz
    a_iir = iso2631.comfort_metrics(x, FS).a_w
    a_fft = iso2631.comfort_metrics(x, FS, method="fft").a_w
    # White noise weights every frequency equally; the IIR's gain error is below 1% up to
    # 50 Hz and 3.3% at 100 Hz, where |Wk|^2 is already 100x smaller than at 5 Hz: 0.5%.
    assert a_iir == pytest.approx(a_fft, rel=5e-3)


def test_filter_is_linear_and_keeps_length():
    rng = np.random.default_rng(2)
    x1, x2 = rng.standard_normal((2, 2000))
    y = iso2631.wk_filter(2.0 * x1 - x2, FS)
    expected = 2.0 * iso2631.wk_filter(x1, FS) - iso2631.wk_filter(x2, FS)
    np.testing.assert_allclose(y, expected, atol=1e-12)
    assert y.shape == x1.shape


# --- metrics ------------------------------------------------------------------------------

METRIC_FREQS = [1.0, 4.0, 8.0, 16.0]  # [Hz], around the body and wheel-hop modes
LONG = 120.0  # [s]; the start-up transient (decay time 0.56 s) shifts a mean over LONG by
# at most about 0.56/120 = 0.47% of the steady power, hence rel=0.5% on filtered metrics.


@pytest.mark.parametrize("f", METRIC_FREQS)
def test_weighted_rms_of_sine(f):
    amplitude = 2.0  # [m/s^2]
    _, x = _sine(f, LONG, amplitude)
    expected = amplitude / math.sqrt(2.0) * _wk_reference(f)
    assert iso2631.comfort_metrics(x, FS).a_w == pytest.approx(expected, rel=5e-3)


@pytest.mark.parametrize("f", METRIC_FREQS)
def test_vdv_of_sine(f):
    amplitude = 2.0  # [m/s^2]
    _, x = _sine(f, LONG, amplitude)
    a_peak = amplitude * _wk_reference(f)
    # mean(sin^4) = 3/8, so integral a^4 dt = 3/8 A^4 T.
    expected = (3.0 / 8.0 * a_peak**4 * LONG) ** 0.25
    assert iso2631.comfort_metrics(x, FS).vdv == pytest.approx(expected, rel=5e-3)


def test_metrics_of_already_weighted_sine_are_exact():
    f, amplitude, duration = 5.0, 1.5, 10.0  # 50 periods; fs/(4 f) = 50 samples hit the peak
    _, aw = _sine(f, duration, amplitude)
    # Whole periods and 200 samples per period make the rectangle rule exact for sin^2 and
    # sin^4 (harmonics up to 4 f < fs/2): agreement to rounding.
    rms, dose = amplitude / math.sqrt(2.0), (3.0 / 8.0 * amplitude**4 * duration) ** 0.25
    m = iso2631.comfort_metrics(aw, FS, weighted=True)
    assert m.a_w == pytest.approx(rms, rel=1e-12)
    assert m.vdv == pytest.approx(dose, rel=1e-12)
    assert m.crest_factor == pytest.approx(math.sqrt(2.0), rel=1e-12)


def test_crest_factor_of_zero_record_is_nan():
    assert math.isnan(iso2631.comfort_metrics(np.zeros(100), FS, weighted=True).crest_factor)


@pytest.mark.parametrize(
    "a_w, phrases",
    [
        (0.0, ("not uncomfortable",)),
        (0.2, ("not uncomfortable",)),
        (0.315, ("a little uncomfortable",)),  # bands are [lower, upper)
        (0.4, ("a little uncomfortable",)),
        (0.55, ("a little uncomfortable", "fairly uncomfortable")),
        (0.63, ("fairly uncomfortable",)),
        (0.9, ("fairly uncomfortable", "uncomfortable")),
        (1.3, ("uncomfortable", "very uncomfortable")),
        (2.2, ("very uncomfortable", "extremely uncomfortable")),
        (2.5, ("extremely uncomfortable",)),
        (10.0, ("extremely uncomfortable",)),
    ],
)
def test_comfort_reaction_bands(a_w, phrases):
    assert iso2631.comfort_reaction(a_w) == phrases


def test_comfort_metrics_of_sine_and_of_shocks():
    _, x = _sine(5.0, 20.0, 1.0)
    m = iso2631.comfort_metrics(x, FS)
    aw = iso2631.wk_filter(x, FS)  # weighted once from rest, measured over the whole record
    assert m.a_w == pytest.approx(math.sqrt(np.mean(aw**2)), rel=1e-12)
    assert m.vdv == pytest.approx((np.sum(aw**4) / FS) ** 0.25, rel=1e-12)
    assert m.crest_factor == pytest.approx(np.max(np.abs(aw)) / m.a_w, rel=1e-12)
    assert not m.vdv_needed and m.duration == pytest.approx(20.0)
    assert m.reaction == iso2631.comfort_reaction(m.a_w)

    shocks = np.zeros(int(20 * FS))
    shocks[:: int(5 * FS)] = 100.0  # one 100 m/s^2 spike every 5 s: crest factor far above 9
    assert iso2631.comfort_metrics(shocks, FS).vdv_needed


def test_comfort_metrics_over_a_window():
    # A 5 Hz sine of amplitude 10 for 10 s, then of amplitude 0.1 for 20 s, measured over
    # the last 10 s only. The filter runs from rest over the whole record, so by then its
    # memory of the loud part and of the switch has decayed by e^-17.8 (SETTLE): 10 e^-17.8
    # is 2e-6 of the quiet amplitude. What remains is the quiet sine, whose IIR gain is
    # within 0.01% of |Wk| below 8 Hz; the mean of sin^2 over 50 whole periods is exactly
    # 1/2. rel=1e-3 covers the rest.
    t, x = _sine(5.0, 3 * SETTLE)
    x = np.where(t < SETTLE, 10.0, 0.1) * x
    window = t >= 2 * SETTLE
    m = iso2631.comfort_metrics(x, FS, window=window)
    assert m.a_w == pytest.approx(0.1 * float(iso2631.wk_magnitude(5.0)) / math.sqrt(2.0), rel=1e-3)
    assert m.crest_factor == pytest.approx(math.sqrt(2.0), rel=1e-3) and not m.vdv_needed  # a sine's crest
    assert m.duration == pytest.approx(SETTLE)
    # The whole record is dominated by the loud part: 100x the amplitude, a third of the time.
    whole = iso2631.comfort_metrics(x, FS)
    assert whole.a_w > 50 * m.a_w


@pytest.mark.parametrize(
    "window, match",
    [(np.ones(10, dtype=bool), "window must be a bool mask of shape"),
     (np.ones(100), "window must be a bool mask"),
     (np.zeros(100, dtype=bool), "window must hold at least 2 samples, got 0")],
)
def test_bad_comfort_window(window, match):
    with pytest.raises(ValueError, match=match):
        iso2631.comfort_metrics(np.zeros(100), FS, window=window)


# --- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"fs": 400.0}, "fs must be at least 500 Hz for method 'iir'"),
        ({"fs": 150.0, "method": "fft"}, "fs must be at least 200 Hz for method 'fft'"),
        ({"fs": -1.0}, "fs must be positive"),
        ({"fs": FS, "method": "fir"}, "method must be one of iir, fft, got 'fir'"),
    ],
)
def test_bad_filter_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        iso2631.wk_filter(np.zeros(100), **kwargs)


def test_bad_signals():
    with pytest.raises(ValueError, match=r"acc must be 1-D .* got shape \(2, 3\)"):
        iso2631.comfort_metrics(np.zeros((2, 3)), FS)
    with pytest.raises(ValueError, match="acc must be finite"):
        iso2631.comfort_metrics(np.array([0.0, np.nan, 1.0]), FS)
    with pytest.raises(ValueError, match="freqs_hz must be finite and >= 0"):
        iso2631.wk_magnitude([-1.0])
    with pytest.raises(ValueError, match="a_w must be finite and >= 0"):
        iso2631.comfort_reaction(-0.1)
