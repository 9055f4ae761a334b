"""ISO 8608 road classes and the random road generator against the standard's PSD."""

import math

import numpy as np
import pytest

from qc_mujoco.standards import iso8608

LENGTH = 1000.0  # [m]: 1/LENGTH = 0.001 cycle/m, fine against the 0.011 cycle/m band start
DX = 0.05  # [m]: Nyquist 10 cycle/m, above the default 2.83 cycle/m band top; 20001 samples


def _road(road_class="C", seed=0, **kwargs):
    return iso8608.generate_road(road_class, LENGTH, dx=DX, seed=seed, **kwargs)


# --- class constants and PSD ------------------------------------------------------------


def test_class_means_are_the_standard_values_in_m3():
    # ISO 8608 Table 1, geometric means in 1e-6 m^3 (not the upper limits, not 1e-8 m^3).
    table = {"A": 16, "B": 64, "C": 256, "D": 1024, "E": 4096, "F": 16384, "G": 65536, "H": 262144}
    assert list(iso8608.ROAD_CLASSES) == list(table)
    for letter, value in table.items():
        assert iso8608.ROAD_CLASSES[letter] == pytest.approx(value * 1e-6, rel=1e-15)


@pytest.mark.parametrize("n", [0.011, 0.1, 0.5, 2.83])
def test_displacement_psd_formula(n):
    # Gd(n) = Gd(n0) (n/n0)^-2 with n0 = 0.1 cycle/m; class B, Gd(n0) = 64e-6 m^3.
    assert iso8608.displacement_psd(n, "B") == pytest.approx(64e-6 * (n / 0.1) ** -2, rel=1e-14)


# --- the generator ------------------------------------------------------------------------


def test_grid_and_band():
    road = _road()
    assert road.x[0] == 0.0 and road.x[-1] == pytest.approx(LENGTH)
    np.testing.assert_allclose(np.diff(road.x), DX, rtol=1e-9)
    lo, hi = road.n_band
    dn = 1.0 / (road.x.size * DX)  # component spacing of the periodic grid
    assert 0.011 <= lo < 0.011 + dn and 2.83 - dn < hi <= 2.83


def test_seed_reproducible_and_distinct():
    a, b, c = _road(seed=3), _road(seed=3), _road(seed=4)
    np.testing.assert_array_equal(a.z, b.z)
    # Independent phases: the correlation of two seeds is ~1/sqrt(components), far below 0.5.
    assert abs(np.corrcoef(a.z, c.z)[0, 1]) < 0.5


def test_class_scales_the_same_road():
    # Same seed, same phases: one class up multiplies Gd by 4, heights by 2.
    np.testing.assert_allclose(_road("D").z, 2.0 * _road("C").z, rtol=1e-12, atol=1e-15)


def test_zero_mean():
    for kwargs in ({}, {"lead_in": 0.0, "taper": 0.0}):
        road = _road(**kwargs)
        assert abs(np.mean(road.z)) < 1e-9 * np.std(road.z)  # rounding of 2e4 terms


def test_rms_equals_integral_of_psd():
    road = _road(lead_in=0.0, taper=0.0)
    dn = 1.0 / (road.x.size * DX)
    lo, hi = road.n_band
    # Component i carries variance Gd(n_i) dn: a midpoint rule for the integral of Gd over
    # [lo - dn/2, hi + dn/2]. For n^-2 its relative error is at most dn^2 / (4 lo^2) =
    # 1/(4 * 12^2) = 0.2% at the 12th harmonic, so rel=0.5%.
    gd0 = iso8608.ROAD_CLASSES["C"]
    variance = gd0 * 0.1**2 * (1.0 / (lo - dn / 2) - 1.0 / (hi + dn / 2))
    assert np.var(road.z) == pytest.approx(variance, rel=5e-3)


def test_lead_in_is_flat_and_blend_is_smooth():
    lead_in, taper = 5.0, 5.0  # [m], the defaults
    road, plain = _road(), _road(lead_in=0.0, taper=0.0)
    assert road.rough_start == lead_in + taper
    assert np.all(road.z[road.x <= lead_in] == 0.0)
    # Past the taper the road is the untapered one shifted by a constant (the zero-mean offset).
    full = road.x >= lead_in + taper
    diff = road.z[full] - plain.z[full]
    assert np.ptp(diff) < 1e-12
    assert abs(diff[0]) < 0.1 * np.std(plain.z)  # the offset is small against the roughness
    # Raised cosine: the first tapered sample is scaled by sin^2(pi dx / (2 taper)) ~ 2.5e-4.
    first = np.argmax(road.x > lead_in)
    scale = math.sin(math.pi * (road.x[first] - lead_in) / (2 * taper)) ** 2
    bound = scale * np.max(np.abs(plain.z - diff[0]))
    assert abs(road.z[first]) <= bound * (1 + 1e-9)


# --- PSD estimate and classification ------------------------------------------------------

SEEDS = range(4)  # four roads: Welch's scatter per bin falls by 2


def test_welch_psd_matches_class_in_band():
    road_class = "C"
    estimates = [iso8608.estimate_psd(_road(road_class, seed)) for seed in SEEDS]
    n = estimates[0][0]
    gd = np.mean([e[1] for e in estimates], axis=0)
    lo, hi = _road(road_class).n_band
    inside = (n >= 3 * n[1]) & (n <= hi)  # above the Hann window's leakage from n = 0
    ratio = gd[inside] / iso8608.displacement_psd(n[inside], road_class)
    # Geometric mean over ~600 bins: the log of a K = 8 segment Welch estimate is biased by
    # at most psi(K) - ln K = -0.064 (Gaussian case; smaller here, the amplitudes are fixed),
    # and its scatter averages down to < 0.01: rel=10%.
    assert math.exp(np.mean(np.log(ratio))) == pytest.approx(1.0, rel=0.1)
    # Octave bands from 0.022 cycle/m: each band average lies within the class limits (a
    # factor 2), and within 30% of the mean: the lowest band holds 5 bins of 4 roads whose
    # Gaussian relative scatter would be 0.36 / sqrt(4 * 5 / 2) = 0.11, so 30% is ~3 sigma.
    edges = 0.022 * 2.0 ** np.arange(8)
    for a, b in zip(edges[:-1], edges[1:]):
        band = ratio[(n[inside] >= a) & (n[inside] < min(b, hi))]
        assert 0.5 < np.mean(band) < 2.0
        assert np.mean(band) == pytest.approx(1.0, rel=0.3), f"octave {a:.3f}-{b:.3f} cycle/m"


@pytest.mark.parametrize("road_class", list("ABCDE"))
def test_classify_generated_roads(road_class):
    letter, gd0 = iso8608.classify(_road(road_class, seed=7))
    assert letter == road_class
    # The fitted Gd(n0) scatters by a few per cent (see above): 15% is well inside the
    # factor 2 class band and still catches a wrong slope or unit.
    assert gd0 == pytest.approx(iso8608.ROAD_CLASSES[road_class], rel=0.15)


def test_classify_open_ended_classes():
    road = _road("C")
    smoother = iso8608.RoadProfile(road.x, road.z / 100.0, "C", 0, road.n_band, road.rough_start)
    rougher = iso8608.RoadProfile(road.x, road.z * 100.0, "C", 0, road.n_band, road.rough_start)
    # 1/100 in height is 1e-4 in Gd: 2.6e-8 m^3, below A's lower limit 8e-6, still A.
    assert iso8608.classify(smoother)[0] == "A"
    # 1e4 in Gd: 2.6 m^3, above H's upper limit 0.52 m^3, still H.
    assert iso8608.classify(rougher)[0] == "H"


def test_classify_at_the_class_limits():
    # Class C spans 128e-6 .. 512e-6 m^3 (its mean 256e-6 over and times 2; each limit belongs
    # to the class above): scaling a road's height by sqrt(k) scales its fitted Gd(n0) by k.
    road = _road("C")
    gd0 = iso8608.classify(road)[1]
    for target, letter in ((0.99 * 128e-6, "B"), (1.01 * 128e-6, "C"), (0.99 * 512e-6, "C"),
                           (1.01 * 512e-6, "D")):
        z = road.z * math.sqrt(target / gd0)
        scaled = iso8608.RoadProfile(road.x, z, "C", 0, road.n_band, road.rough_start)
        assert iso8608.classify(scaled) == (letter, pytest.approx(target, rel=1e-12))


# --- sampling the road --------------------------------------------------------------------


def test_profile_is_read_only():
    road = _road()
    with pytest.raises(ValueError, match="read-only"):
        road.z[0] = 1.0


# --- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        (("I", 100.0), {}, "road_class must be one of A, B, C, D, E, F, G, H, got 'I'"),
        (("c", 100.0), {}, "road_class must be one of"),
        (("C", -1.0), {}, "length must be positive and finite, got -1.0"),
        (("C", math.inf), {}, "length must be positive and finite, got inf"),
        (("C", 100.0), {"dx": 0.0}, "dx must be positive and finite, got 0.0"),
        (("C", 100.0), {"n_min": 1.0, "n_max": 0.5}, "n_min must be less than n_max"),
        (("C", 100.0), {"n_max": 100.0}, "n_max must be at most the Nyquist"),
        (("C", 100.0), {"lead_in": -1.0}, "lead_in must be finite and >= 0, got -1.0"),
        (("C", 8.0), {}, r"lead_in \+ taper must be shorter than the road"),
        (("C", 20.0), {"n_min": 0.011, "n_max": 0.03}, "no spatial frequency"),
    ],
)
def test_generate_road_rejects(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        iso8608.generate_road(*args, **kwargs)


def test_displacement_psd_rejects():
    with pytest.raises(ValueError, match="n must be positive"):
        iso8608.displacement_psd([0.0, 0.1], "A")
    with pytest.raises(ValueError, match="road_class must be one of"):
        iso8608.displacement_psd(0.1, "Z")
