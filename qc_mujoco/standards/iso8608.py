"""ISO 8608 road roughness: class PSDs, a seeded random road generator, classification.

A road's one-sided displacement PSD in spatial frequency n [cycle/m] is Gd(n) = Gd(n0)
(n / n0)^-w, n0 = 0.1 cycle/m, w = 2, Gd in m^3. Classes A..H have geometric-mean Gd(n0) a
factor 4 apart, each spanning a factor 2 either side (A 16e-6 m^3, band 8e-6 .. 32e-6; B 64e-6
...), A open below, H open above. Beware generators that take the class upper limit as its
value, or Gd(n0) in 1e-8 m^3 (100x too small). The generator sums sinusoids by one inverse
FFT: at n_i = i dn (dn = 1 / (N dx)) the amplitude sqrt(2 Gd(n_i) dn), a uniform random phase
(numpy.random.default_rng(seed)); so the variance is sum(Gd(n_i) dn) exactly and the PSD
matches the class in expectation (one road's estimate scatters like any periodogram)."""

from __future__ import annotations

import math
import types
from dataclasses import dataclass

import numpy as np

N0 = 0.1  # reference spatial frequency [cycle/m], ISO 8608
WAVINESS = 2.0  # exponent w of the class PSD, ISO 8608
ISO_BAND = (0.011, 2.83)  # spatial-frequency range the standard covers [cycle/m]

# Geometric-mean Gd(n0) of each class [m^3]; each class is a factor 4 above the previous.
ROAD_CLASSES = types.MappingProxyType({letter: 16e-6 * 4**k for k, letter in enumerate("ABCDEFGH")})


@dataclass(frozen=True, eq=False)  # eq=False: comparing the arrays with == is ambiguous
class RoadProfile:
    """A road's height on a uniform grid from x = 0 (read-only arrays)."""

    x: np.ndarray  # (N,) [m], x[i] = i dx
    z: np.ndarray  # (N,) [m], zero on the flat lead-in, zero mean overall
    road_class: str
    seed: int
    n_band: tuple[float, float]  # [cycle/m] lowest and highest sinusoid used
    rough_start: float = 0.0  # [m] full roughness from here (lead-in + taper): the PSD's samples


def _check_class(road_class) -> float:
    if road_class not in ROAD_CLASSES:
        raise ValueError(f"road_class must be one of {', '.join(ROAD_CLASSES)}, got {road_class!r}")
    return ROAD_CLASSES[road_class]


def _check_positive(name: str, value, *, allow_zero: bool = False) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not (math.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0)):
        expected = "finite and >= 0" if allow_zero else "positive and finite"
        raise ValueError(f"{name} must be {expected}, got {value!r}")
    return value


def displacement_psd(n, road_class: str) -> np.ndarray:
    """Gd(n) [m^3] of a class at spatial frequencies n [cycle/m] > 0 (any shape)."""
    gd0 = _check_class(road_class)
    n = np.asarray(n, dtype=float)
    if not np.all(np.isfinite(n)) or np.any(n <= 0.0):
        raise ValueError("n must be positive and finite [cycle/m], got non-positive values")
    return gd0 * (n / N0) ** -WAVINESS


def generate_road(road_class: str, length: float, *, dx: float = 0.01, seed: int = 0,
                  n_min: float = ISO_BAND[0], n_max: float | None = None, lead_in: float = 5.0,
                  taper: float = 5.0) -> RoadProfile:
    """A seeded random road of class "A" .. "H", on x = 0, dx, .. <= length [m]. The same seed
    gives the same phases for every class and band (a class only scales the road, by 2 per
    class). n_min, n_max [cycle/m]: the band, n_max by default 2.83 cycle/m (0.35 m) or the
    Nyquist 1 / (2 dx) if lower; only multiples of 1 / (N dx) exist, so a road shorter than
    1 / n_min (91 m) starts at its first harmonic (see n_band). lead_in [m]: flat start, so a car
    at rest at x = 0 is in equilibrium; taper [m]: a raised-cosine fade-in (continuous height and
    slope). z is offset by a small constant to average zero overall."""
    gd0 = _check_class(road_class)
    length, dx = _check_positive("length", length), _check_positive("dx", dx)
    lead_in, taper = (_check_positive(name, value, allow_zero=True)
                      for name, value in (("lead_in", lead_in), ("taper", taper)))
    n_min = _check_positive("n_min", n_min)
    nyquist = 0.5 / dx
    n_max = min(ISO_BAND[1], nyquist) if n_max is None else _check_positive("n_max", n_max)
    if n_max > nyquist:
        raise ValueError(f"n_max must be at most the Nyquist frequency 1/(2 dx) = {nyquist:g}, got {n_max:g}")
    if not n_min < n_max:
        raise ValueError(f"n_min must be less than n_max = {n_max:g} cycle/m, got {n_min:g}")
    npts = int(math.floor(length / dx * (1.0 + 1e-12))) + 1  # tolerate length/dx = 99.999...
    if npts < 2:
        raise ValueError(f"length must be at least dx = {dx:g} m, got {length:g}")
    if lead_in + taper >= (npts - 1) * dx:
        raise ValueError(f"lead_in + taper must be shorter than the road ({(npts - 1) * dx:g} m), "
                         f"got {lead_in + taper:g} m")

    dn = 1.0 / (npts * dx)  # the profile is one period of npts samples
    n = np.arange(npts // 2 + 1) * dn  # rfft bin frequencies
    k_lo = max(1, math.ceil(n_min / dn - 1e-9))  # 1e-9: n_min on a bin counts as inside
    # Only bins strictly below Nyquist: the Nyquist bin of a real signal has no phase.
    k_hi = min(math.floor(n_max / dn + 1e-9), (npts - 1) // 2)
    if k_lo > k_hi:
        raise ValueError(f"no spatial frequency k / {npts * dx:g} m lies in [n_min, n_max] = "
                         f"[{n_min:g}, {n_max:g}] cycle/m; lengthen the road or widen the band")
    used = slice(k_lo, k_hi + 1)
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=n.size)  # one per bin, used or not
    amplitude = np.zeros_like(n)
    amplitude[used] = np.sqrt(2.0 * gd0 * (n[used] / N0) ** -WAVINESS * dn)
    # irfft(X)[j] = (1/N) (X0 + 2 Re sum_k X_k e^{2 pi i k j / N}) for bins below Nyquist,
    # so X_k = N/2 * A_k e^{i phi_k} gives sum_k A_k cos(2 pi n_k x_j + phi_k).
    rough = np.fft.irfft(0.5 * npts * amplitude * np.exp(1j * phase), n=npts)

    x = np.arange(npts) * dx
    s = np.clip((x - lead_in) / taper, 0.0, 1.0) if taper > 0 else (x >= lead_in).astype(float)
    window = 0.5 - 0.5 * np.cos(np.pi * s)
    offset = np.sum(window * rough) / np.sum(window)  # makes the windowed road zero-mean
    z = window * (rough - offset)
    x.flags.writeable = z.flags.writeable = False
    return RoadProfile(x=x, z=z, road_class=road_class, seed=seed, n_band=(float(n[k_lo]), float(n[k_hi])),
                       rough_start=lead_in + taper)


def estimate_psd(profile: RoadProfile, *, nperseg: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(n (M,) [cycle/m], Gd (M,) [m^3]): scipy.signal.welch (Hann, 50% overlap, constant
    detrend) of the samples x >= rough_start; nperseg default the largest power of 2 <= N / 4."""
    z = profile.z[profile.x >= profile.rough_start]
    if z.size < 16:
        raise ValueError(f"profile must have at least 16 rough samples, got {z.size}")
    if nperseg is None:  # ~7 half-overlapping Hann segments, a resolution of ~4 / length
        nperseg = max(16, 2 ** int(math.floor(math.log2(max(z.size / 4, 1)))))
    elif not (isinstance(nperseg, (int, np.integer)) and 2 <= nperseg <= z.size):
        raise ValueError(f"nperseg must be an integer in [2, {z.size}], got {nperseg!r}")
    import scipy.signal  # here, not at import: scipy.signal costs ~0.5-2 s to import

    return scipy.signal.welch(z, fs=1.0 / float(profile.x[1] - profile.x[0]), nperseg=int(nperseg))


def classify(profile: RoadProfile, *, nperseg: int | None = None) -> tuple[str, float]:
    """(letter, fitted Gd(n0) [m^3]): least squares on log Gd, slope fixed at -2, over the
    Welch bins in the profile's band less the first three (the Hann window's leakage from 0).
    log Gd is biased low by ~1/(2 K) for K segments: a few %, small against the factor 4."""
    n, gd = estimate_psd(profile, nperseg=nperseg)
    lo, hi = profile.n_band
    fit = (n >= max(lo, 3.0 * n[1])) & (n <= hi) & (gd > 0.0)
    if np.count_nonzero(fit) < 3:
        raise ValueError(f"profile must give at least 3 PSD bins in its band [{lo:g}, {hi:g}] cycle/m, "
                         f"got {np.count_nonzero(fit)}; use a longer road or a larger nperseg")
    gd0 = float(np.exp(np.mean(np.log(gd[fit]) + WAVINESS * np.log(n[fit] / N0))))
    return next((letter for letter, mean in ROAD_CLASSES.items() if gd0 < 2.0 * mean), "H"), gd0
