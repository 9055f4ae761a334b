"""ISO 2631-1 whole-body vibration: frequency weighting Wk and ride-comfort metrics.

Wk (vertical, seated; ISO 2631-1:1997 Annex A) is the product of four analog factors, s = j 2 pi f:
  Hh(s) = s^2 / (s^2 + s w1/Q1 + w1^2),   Hl(s) = w2^2 / (s^2 + s w2/Q1 + w2^2)   (band limits)
  Ht(s) = (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)                (acceleration-velocity transition)
  Hs(s) = (1 + s/(Q5 w5) + s^2/w5^2) / (1 + s/(Q6 w6) + s^2/w6^2) * (w5/w6)^2         (upward step)
|Wk| is within 0.3% of Table 3 (0.418 at 0.5 Hz, 0.482 at 1, 0.967 at 4, 1.054 at 6.3).
``wk_filter`` "iir": bilinear biquads prewarped at each factor's frequency, causal: within 0.01%
below 8 Hz, 0.5% at 50 Hz, 3.3% at 100 Hz at fs = 1 kHz (2.1% at 50 Hz at 500 Hz, the lowest).
"fft": zero-padded by 10 s, times Wk(f) per bin: exact, the IIR's reference. Both start from
rest (transient ~1/(zeta1 w1) = 0.56 s). Clause 6: a_w (RMS), crest factor (above 9 VDV too)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.fft

# ISO 2631-1:1997 Table A.2, weighting Wk.
F1, F2, Q1 = 0.4, 100.0, 1.0 / math.sqrt(2.0)  # band limits [Hz], Butterworth Q
F3, F4, Q4 = 12.5, 12.5, 0.63  # acceleration-velocity transition [Hz]
F5, Q5, F6, Q6 = 2.37, 0.91, 3.35, 0.91  # upward step [Hz]

CREST_FACTOR_LIMIT = 9.0  # ISO 2631-1 6.2.1: above this, RMS alone underestimates
MIN_FS = {"iir": 500.0, "fft": 2.0 * F2}  # lowest sampling frequency per method [Hz]
_FFT_PAD = 10.0  # [s]: the slowest pole (f1, zeta 0.71) decays e^-17.8 in 10 s

# ISO 2631-1 Annex C: likely reactions to a_w [m/s^2] in public transport. The bands
# overlap; each is [lower, upper), the first open below and the last open above.
COMFORT_BANDS = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)


def _sections() -> list[tuple[list[float], list[float], float]]:
    """The four analog factors as (b, a, prewarp frequency [Hz]), polynomials in s."""
    w1, w2, w3, w4, w5, w6 = (2.0 * math.pi * f for f in (F1, F2, F3, F4, F5, F6))
    return [
        ([1.0, 0.0, 0.0], [1.0, w1 / Q1, w1**2], F1),  # Hh
        ([0.0, 0.0, w2**2], [1.0, w2 / Q1, w2**2], F2),  # Hl
        # Ht multiplied through by w4^2: (w4^2/w3 s + w4^2) / (s^2 + s w4/Q4 + w4^2)
        ([0.0, w4**2 / w3, w4**2], [1.0, w4 / Q4, w4**2], F4),
        # Hs with numerator and denominator times w6^2, which absorbs the (w5/w6)^2:
        # (s^2 + s w5/Q5 + w5^2) / (s^2 + s w6/Q6 + w6^2)
        ([1.0, w5 / Q5, w5**2], [1.0, w6 / Q6, w6**2], math.sqrt(F5 * F6)),
    ]


def _check_signal(acc, fs, method: str | None = None) -> tuple[np.ndarray, float]:
    acc = np.asarray(acc, dtype=float)
    if acc.ndim != 1 or acc.size < 2:
        raise ValueError(f"acc must be 1-D with at least 2 samples, got shape {acc.shape}")
    if not np.all(np.isfinite(acc)):
        raise ValueError("acc must be finite, got NaN or inf")
    try:
        fs = float(fs)
    except (TypeError, ValueError):
        raise ValueError(f"fs must be a positive number [Hz], got {fs!r}") from None
    if not (math.isfinite(fs) and fs > 0.0):
        raise ValueError(f"fs must be positive and finite [Hz], got {fs!r}")
    if method is not None:
        if method not in MIN_FS:
            raise ValueError(f"method must be one of {', '.join(MIN_FS)}, got {method!r}")
        if fs < MIN_FS[method]:
            raise ValueError(f"fs must be at least {MIN_FS[method]:g} Hz for method {method!r} (Wk extends "
                             f"to {F2:g} Hz), got {fs:g}; resample, or use method 'fft' from "
                             f"{MIN_FS['fft']:g} Hz")
    return acc, fs


def wk_response(freqs_hz) -> np.ndarray:
    """Complex analog response Wk(j 2 pi f) at frequencies freqs_hz [Hz] (any shape)."""
    f = np.asarray(freqs_hz, dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f < 0.0):
        raise ValueError("freqs_hz must be finite and >= 0 [Hz], got negative or non-finite values")
    s = 2j * np.pi * f
    h = np.ones_like(s)
    for b, a, _ in _sections():
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return h


def wk_magnitude(freqs_hz) -> np.ndarray:
    """|Wk| at frequencies freqs_hz [Hz] (any shape); 1 is unweighted."""
    return np.abs(wk_response(freqs_hz))


def wk_sos(fs: float) -> np.ndarray:
    """Second-order sections (4 x 6) of the digital Wk at fs [Hz], each factor prewarped at its
    own frequency so that each corner lands where the standard puts it."""
    _check_signal(np.zeros(2), fs, "iir")
    import scipy.signal  # here, not at import: scipy.signal costs ~0.5-2 s to import

    # Bilinear s = 2 k (z - 1)/(z + 1) with k chosen so f_warp maps onto itself.
    return np.array([np.concatenate(scipy.signal.bilinear(b, a, fs=2.0 * math.pi * f_warp
                                                          / (2.0 * math.tan(math.pi * f_warp / fs))))
                     for b, a, f_warp in _sections()])


def wk_filter(acc, fs: float, *, method: str = "iir") -> np.ndarray:
    """Wk-weighted acceleration (N,) [m/s^2] of acc (N,) [m/s^2] at fs [Hz] (zero before the
    first sample); fs >= 500 Hz for "iir", >= 200 Hz for "fft" (see the module docstring)."""
    acc, fs = _check_signal(acc, fs, method)
    if method == "iir":
        from scipy.signal import sosfilt  # here, not at import (see wk_sos)

        return sosfilt(wk_sos(fs), acc)
    npad = scipy.fft.next_fast_len(acc.size + int(math.ceil(_FFT_PAD * fs)), real=True)
    spectrum = scipy.fft.rfft(acc, n=npad)
    weights = wk_response(scipy.fft.rfftfreq(npad, d=1.0 / fs))
    return scipy.fft.irfft(spectrum * weights, n=npad)[: acc.size]


def comfort_reaction(a_w: float) -> tuple[str, ...]:
    """Annex C reactions whose [lower, upper) band holds a_w [m/s^2], mildest first: one or
    two, as the bands overlap (0.55 is "a little" and "fairly uncomfortable")."""
    try:
        a_w = float(a_w)
    except (TypeError, ValueError):
        raise ValueError(f"a_w must be a number [m/s^2], got {a_w!r}") from None
    if not (math.isfinite(a_w) and a_w >= 0.0):
        raise ValueError(f"a_w must be finite and >= 0 [m/s^2], got {a_w!r}")
    return tuple(phrase for lo, hi, phrase in COMFORT_BANDS if lo <= a_w < hi)


@dataclass(frozen=True)
class ComfortMetrics:
    """a_w [m/s^2], crest_factor (NaN for an all-zero record), vdv [m/s^1.75], vdv_needed
    (crest factor above 9), reaction (Annex C phrases), duration [s] of the window."""

    a_w: float
    crest_factor: float
    vdv: float
    vdv_needed: bool
    reaction: tuple[str, ...]
    duration: float


def comfort_metrics(acc, fs: float, *, method: str = "iir", window=None, weighted: bool = False
                    ) -> ComfortMetrics:
    """ComfortMetrics of acc (N,) [m/s^2] at fs [Hz] (weighted=True: wk_filter's output already),
    weighted once over the whole record from rest, then measured over window, an (N,) bool mask
    (None: all); a window starting after the 0.56 s transient measures the steady weighting."""
    aw, fs = _check_signal(acc, fs) if weighted else (wk_filter(acc, fs, method=method), float(fs))
    if window is not None:
        mask = np.asarray(window)
        if mask.dtype != bool or mask.shape != aw.shape:
            raise ValueError(f"window must be a bool mask of shape {aw.shape}, got {mask.dtype} of shape "
                             f"{mask.shape}")
        if np.count_nonzero(mask) < 2:
            raise ValueError(f"window must hold at least 2 samples, got {np.count_nonzero(mask)}")
        aw = aw[mask]
    a_w = float(np.sqrt(np.mean(aw**2)))
    cf = float(np.max(np.abs(aw)) / a_w) if a_w > 0.0 else math.nan
    return ComfortMetrics(a_w=a_w, crest_factor=cf, vdv=float((np.sum(aw**4) / fs) ** 0.25),
                          vdv_needed=bool(cf > CREST_FACTOR_LIMIT), reaction=comfort_reaction(a_w),
                          duration=aw.size / fs)
