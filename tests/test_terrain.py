"""The rolling-wheel road input against closed forms of circle-over-corner geometry."""

import numpy as np
import pytest

from qc_mujoco.scenario import terrain
from qc_mujoco.errors import QcError

R = 0.3  # m, wheel radius used throughout


def test_flat_road_gives_zero_input():
    prof = terrain.flat(-5, 5)
    np.testing.assert_allclose(terrain.road_input(prof, np.linspace(-4, 4, 101), R), 0.0, atol=1e-15)


def test_narrow_sharp_pothole_depth_is_the_circle_sagitta():
    # A wheel over a sharp-edged pothole narrower than its chord rests on both edges: its
    # lowest point sinks by the sagitta R - sqrt(R^2 - (L/2)^2), at the middle.
    length, depth = 0.4, 0.2  # the circle over a 0.4 m gap sinks 0.0764 m < depth
    prof = terrain.pothole(depth=depth, length=length)
    sag = R - np.sqrt(R**2 - (length / 2) ** 2)
    assert terrain.road_input(prof, [length / 2], R)[0] == pytest.approx(-sag, abs=1e-12)
    # Over the edge: the wheel pivots on the corner at x = 0: z = sqrt(R^2 - x^2) - R.
    x = np.linspace(0.0, 0.15, 7)
    expected = np.sqrt(R**2 - x**2) - R
    np.testing.assert_allclose(terrain.road_input(prof, x, R), expected, atol=1e-12)


def test_wide_pothole_reaches_the_bottom():
    prof = terrain.pothole(depth=0.05, length=2.0)
    # The wheel touches the bottom once the edge corner is below the circle: centre more
    # than sqrt(R^2 - (R - d)^2) past the edge.
    reach = np.sqrt(R**2 - (R - 0.05) ** 2)
    x = np.array([reach + 0.01, 1.0, 2.0 - reach - 0.01])
    np.testing.assert_allclose(terrain.road_input(prof, x, R), -0.05, atol=1e-12)


def test_ramp_edge_follows_the_offset_line():
    # On a straight 45 degree ramp, away from its ends, the centre runs on the line offset
    # by R along the normal: z_c = z(x_c - R n_x) + R n_z, so the input is z(x) + R(sqrt2 - 1).
    prof = terrain.pothole(depth=1.0, length=4.0, ramp=1.0)
    x = np.array([0.5])  # middle of the down ramp; profile z = -x there
    n = np.array([1, 1]) / np.sqrt(2)  # upward normal of a ramp going down at 45 degrees
    zc = -(x - R * n[0]) + R * n[1]
    np.testing.assert_allclose(terrain.road_input(prof, x, R), zc - R, atol=1e-12)


def test_bump_input_is_smooth_and_peaks_near_height():
    prof = terrain.bump(height=0.08, length=3.7)
    x = np.linspace(-1, 4.7, 2001)
    z = terrain.road_input(prof, x, R)
    # The cosine's curvature radius at the top, L^2 / (2 pi^2 h) = 8.7 m, is far above R, so
    # the wheel touches the crest: the peak is the hump height, to the polyline's sagging.
    assert z.max() == pytest.approx(0.08, abs=2e-4)
    assert np.all(z >= -1e-15)


def test_uniform_bump_equals_polyline_bump_on_its_nodes():
    a = terrain.bump(height=0.08, length=3.7, x_min=-3, x_max=7)
    b = terrain.bump(height=0.08, length=3.7, x_min=-3, x_max=7, uniform=True)
    assert b.uniform and np.ptp(np.diff(b.x)) < 1e-12
    np.testing.assert_allclose(b.height(a.x[1:-1]), a.z[1:-1], atol=1e-12)


@pytest.mark.parametrize("kwargs, match", [
    (dict(depth=-0.1), "depth must be a finite number > 0 m"),
    (dict(length=float("nan")), "length must be a finite number > 0 m"),
    (dict(ramp=0.4), "ramp must be below half the pothole length"),
    # The one type rule of qc_mujoco.arguments: a str or a bool is not a depth.
    (dict(depth="0.1"), r"depth must be a number \[m\] \(int or float, not bool or str\)"),
    (dict(length=True), r"length must be a number \[m\]"),
])
def test_bad_pothole_raises(kwargs, match):
    with pytest.raises(QcError, match=match):
        terrain.pothole(**kwargs)


def test_a_long_bump_keeps_at_most_400_segments_within_its_chord_bound():
    h, length = 0.08, 50.0
    b = terrain.bump(height=h, length=length, x_min=-3, x_max=53)
    inside = (b.x > 0) & (b.x < length)
    assert inside.sum() + 1 == terrain.BUMP_SEGMENTS_MAX  # 400 segments, not 5000 of 1 cm
    # The polyline against the cosine, densely: within the chord's closed form h pi^2 / (4 n^2)
    # (the sag of a chord under curvature h/2 (2 pi / L)^2), here 1.5e-5 h = 1.2 um.
    x = np.linspace(0.0, length, 200_001)
    exact = 0.5 * h * (1 - np.cos(2 * np.pi * x / length))
    sag = np.max(np.abs(np.interp(x, b.x, b.z) - exact))
    bound = h * np.pi ** 2 / (4 * terrain.BUMP_SEGMENTS_MAX ** 2)
    assert 0.9 * bound < sag <= bound * (1 + 1e-6)
    short = terrain.bump(height=h, length=3.7, x_min=-3, x_max=7)  # 1 cm segments below the cap
    assert np.allclose(np.diff(short.x[1:-1]), 0.01, rtol=0.01)


def test_bad_bump_and_radius_raise():
    with pytest.raises(QcError, match="segment must be a finite number > 0 m"):
        terrain.bump(segment=0.0)
    with pytest.raises(QcError, match=r"radius must be a number \[m\]"):
        terrain.road_input(terrain.flat(-1, 1), [0.0], "0.3")


def test_wheel_off_the_road_raises():
    with pytest.raises(QcError, match="leave the road"):
        terrain.road_input(terrain.flat(0, 1), [0.1], R)


@pytest.mark.parametrize("prof", [
    terrain.pothole(depth=0.1, length=0.6),
    terrain.pothole(depth=0.1, length=0.6, ramp=0.1),
    terrain.bump(height=0.08, length=3.7, uniform=True),
], ids=["sharp pothole", "ramped pothole", "bump"])
def test_envelope_equals_brute_force_maximum(prof):
    # Independent: the highest point of the circle's lower arc over a dense sampling of the
    # profile; 1 um spacing bounds the sampling error far below the 1e-9 m tolerance
    # except at vertical walls, where the sampled profile misses the corner by < 1e-6 m in
    # x, which moves the circle by < R * 1e-6 / sqrt(R^2 - ...) ~ 1e-6 m: hence 2e-6.
    x = np.linspace(-0.5, 4.2, 57)
    got = terrain.wheel_centre_height(prof, x, R)
    for xi, gi in zip(x, got):
        xs = np.linspace(xi - R, xi + R, 600_001)
        brute = np.max(prof.height(xs) + np.sqrt(np.clip(R**2 - (xs - xi) ** 2, 0, None)))
        assert gi == pytest.approx(brute, abs=2e-6)
        assert gi >= brute - 1e-12  # the exact envelope is never below a sampled one
