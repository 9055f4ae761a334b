"""Road profiles and the reference's road input: a piecewise-linear z(x) [m] extruded across y,
x non-decreasing (two vertices at one x make a vertical wall), z = 0 before any feature. sim.model
makes MuJoCo boxes or a heightfield of it; :func:`road_input` is the path of the lowest point of
a wheel of radius R rolling over it (the envelope of circles of radius R, minus R).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from qc_mujoco.arguments import number
from qc_mujoco.errors import QcError


@dataclass(frozen=True)
class Profile:
    """Vertices x (n,) [m] non-decreasing and z (n,) [m]; ``uniform``: x a uniform grid."""

    x: np.ndarray
    z: np.ndarray
    name: str = "road"
    uniform: bool = field(default=False)

    def __post_init__(self):
        x, z = (np.asarray(a, dtype=float) for a in (self.x, self.z))
        if x.ndim != 1 or x.shape != z.shape or x.size < 2:
            raise QcError(f"profile needs matching 1-D x and z with at least 2 vertices, got {x.shape} and {z.shape}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
            raise QcError("profile vertices must be finite")
        if np.any(np.diff(x) < 0):
            raise QcError("profile x must be non-decreasing")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "z", z)

    def height(self, xq) -> np.ndarray:
        """Surface height at xq [m] (at a vertical wall the last vertex there)."""
        return np.interp(xq, self.x, self.z)

    @property
    def x_range(self) -> tuple[float, float]:
        return float(self.x[0]), float(self.x[-1])


def flat(x_min: float, x_max: float) -> Profile:
    return Profile(np.array([x_min, x_max]), np.zeros(2), name="flat road")


def _check_inside(what: str, start: float, end: float, x_min: float, x_max: float) -> None:
    if not x_min < start or not end < x_max:
        raise QcError(f"{what} [{start}, {end}] m must lie inside the road [{x_min}, {x_max}] m")


def pothole(*, start: float = 0.0, depth: float = 0.1, length: float = 0.6, ramp: float = 0.0,
            x_min: float = -10.0, x_max: float = 10.0) -> Profile:
    """A pothole from ``start``, ``length`` open at road level, each edge's run ``ramp`` (0: walls) [m]."""
    depth = number("depth", depth, "m", lo=0)
    length = number("length", length, "m", lo=0)
    ramp = number("ramp", ramp, "m", lo=0, lo_open=False)
    if 2 * ramp >= length:
        raise QcError(f"ramp must be below half the pothole length ({length / 2} m), got {ramp}")
    end = start + length
    _check_inside("pothole", start, end, x_min, x_max)
    x = [x_min, start, start + ramp, end - ramp, end, x_max]
    z = [0.0, 0.0, -depth, -depth, 0.0, 0.0]
    return Profile(np.array(x), np.array(z), name=f"pothole depth {depth:g} m, length {length:g} m, ramp {ramp:g} m")


# At most this many segments over a bump: the chord of a cosine hump departs from it by at most
# h pi^2 / (4 n^2), 1.5e-5 of its height, while MuJoCo's boxes cost a step in proportion to their
# number (a 50 m bump at 10 m/s: 110 us a step on 5000 boxes of 1 cm, 11 us on 400 of 12.5 cm).
BUMP_SEGMENTS_MAX = 400


def bump(*, start: float = 0.0, height: float = 0.08, length: float = 3.7, segment: float = 0.01,
         x_min: float = -10.0, x_max: float = 10.0, uniform: bool = False) -> Profile:
    """A hump z = h/2 (1 - cos(2 pi (x - start) / length)) on segments of ``segment`` [m] (at most
    BUMP_SEGMENTS_MAX of them); ``uniform``: one grid (a heightfield)."""
    height = number("height", height, "m", lo=0)
    length = number("length", length, "m", lo=0)
    segment = number("segment", segment, "m", lo=0)
    end = start + length
    _check_inside("bump", start, end, x_min, x_max)
    name = f"cosine bump height {height:g} m, length {length:g} m"
    n = min(max(int(np.ceil(length / segment)), 4), BUMP_SEGMENTS_MAX)
    if uniform:
        step = length / n
        x = start + step * np.arange(np.floor((x_min - start) / step), np.ceil((x_max - start) / step) + 1)
    else:
        x = np.concatenate([[x_min], np.linspace(start, end, n + 1), [x_max]])
    hump = 0.5 * height * (1.0 - np.cos(2.0 * np.pi * (x - start) / length))
    z = np.where((x >= start) & (x <= end), hump, 0.0)
    return Profile(x, z, name=name, uniform=uniform)


# "x is a uniform grid": every x within this fraction of the spacing from x0 + k dx (relative, so
# it holds at 12 km, where a 1 mm grid carries ~2e-9 of round-off); 1e-4 admits CSV files with 6
# significant digits, far below the contact's static penetration (31-39 um). Such a grid is
# snapped onto x0 + k dx, what a heightfield carries, so engine and reference see one road.
UNIFORM_RTOL = 1e-4


def uniform_grid(x, *, rtol: float = UNIFORM_RTOL) -> np.ndarray | None:
    """``x`` (n,) [m] snapped onto x0 + k dx where each sample is within ``rtol`` dx of it, else None."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 2 or not np.all(np.isfinite(x)):
        return None
    dx = np.diff(x)
    if np.any(dx <= 0):
        return None
    if np.ptp(dx) <= 1e-9 * dx.mean():
        return x
    step = (x[-1] - x[0]) / (x.size - 1)
    grid = x[0] + step * np.arange(x.size)
    grid[-1] = x[-1]
    return grid if np.max(np.abs(x - grid)) <= rtol * step else None


def sampled(x: np.ndarray, z: np.ndarray, *, name: str = "sampled road") -> Profile:
    grid = uniform_grid(x)
    if grid is None:
        raise QcError("a sampled road needs a uniform, increasing x grid "
                      f"(every x within {UNIFORM_RTOL:g} of the spacing from x0 + k dx)")
    return Profile(grid, z, name=name, uniform=True)


def zero_width_spikes(profile: Profile) -> np.ndarray:
    """Distances [m] of vertices at a repeated x rising above both ends there (``5,0 / 5,0.05 / 5,0``)."""
    x, z = profile.x, profile.z
    same = np.diff(x) == 0.0
    if x.size < 3 or not np.any(same[:-1] & same[1:]):
        return np.empty(0)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], same.astype(np.int8), [0]])))  # runs of equal x
    return np.asarray([x[a] for a, b in zip(edges[::2], edges[1::2])
                       if b - a >= 2 and z[a + 1:b].max() > max(z[a], z[b])], dtype=float)


def check_no_zero_width_spike(profile: Profile, *, what: str = "the road") -> None:
    spikes = zero_width_spikes(profile)
    if spikes.size:
        raise QcError(f"{what} has a spike of zero width at distance {spikes[0]:g} m (vertices at one distance "
                      f"going up and back down): MuJoCo's solid terrain cannot carry a feature of no width, "
                      f"so the engine would not see what the reference rolls over; give it a width "
                      f"(distinct distances for its sides)")


def corners(profile: Profile) -> tuple[np.ndarray, np.ndarray]:
    """The vertices less those inside a straight run (one box per straight run)."""
    x, z = profile.x, profile.z
    dx, dz = np.diff(x), np.diff(z)
    turn = dx[:-1] * dz[1:] - dz[:-1] * dx[1:]  # cross product: zero where the slope does not change
    lengths = np.hypot(dx, dz)
    keep = np.concatenate([[True], np.abs(turn) > 1e-12 * lengths[:-1] * lengths[1:], [True]])
    return x[keep], z[keep]


def wheel_centre_height(profile: Profile, xq, radius: float) -> np.ndarray:
    """Height (m,) [m] of the centre of a wheel of ``radius`` on the profile at xq (m,) [m], exactly."""
    radius = number("radius", radius, "m", lo=0)
    xq = np.atleast_1d(np.asarray(xq, dtype=float))
    lo, hi = profile.x_range
    if xq.size and (xq.min() < lo + radius or xq.max() > hi - radius):
        raise QcError(
            f"wheel positions [{xq.min():.3f}, {xq.max():.3f}] m leave the road [{lo:.3f}, {hi:.3f}] m "
            f"(less the wheel radius {radius} m)"
        )
    x, z = profile.x, profile.z
    # Vertices within one radius, padded by one each side to catch the segments crossing it:
    # candidates from the w-th of them for every query at once (1-D work arrays that stay in cache).
    first = np.clip(np.searchsorted(x, xq - radius, side="left") - 1, 0, x.size - 2)
    last = np.clip(np.searchsorted(x, xq + radius, side="right"), 1, x.size - 1)
    sx_all, sz_all = np.diff(x), np.diff(z)
    with np.errstate(invalid="ignore", divide="ignore"):
        seg_len = np.hypot(sx_all, sz_all)
        nx_all, nz_all = -sz_all / seg_len, sx_all / seg_len  # upward unit normals of the segments
    out = np.full(xq.shape, -np.inf)
    for w in range(int((last - first).max()) + 1 if xq.size else 0):
        idx = np.minimum(first + w, x.size - 1)
        dxv = xq - x[idx]  # (a) circles about the vertices
        np.maximum(out, np.where(np.abs(dxv) <= radius, z[idx] + np.sqrt(np.clip(radius**2 - dxv**2, 0.0, None)),
                                 -np.inf), out=out)
        j0 = np.minimum(idx, x.size - 2)  # (b) offset segments idx -> idx + 1, non-vertical ones
        x0, z0, sx, sz, nx, nz = x[j0], z[j0], sx_all[j0], sz_all[j0], nx_all[j0], nz_all[j0]
        with np.errstate(invalid="ignore", divide="ignore"):
            s = (xq - x0 - radius * nx) / sx  # where on the segment the normal's foot lies
            zc = z0 + s * sz + radius * nz
        np.maximum(out, np.where((sx > 0) & (s >= 0.0) & (s <= 1.0), zc, -np.inf), out=out)
    return out


def road_input(profile: Profile, xq, radius: float) -> np.ndarray:
    """The reference's road displacement: wheel_centre_height - radius [m] (0 on the flat road)."""
    return wheel_centre_height(profile, xq, radius) - radius


TERRAIN_THICKNESS = 0.5  # m: MuJoCo's road boxes' depth, deeper than any pothole, so vertical walls are box faces


def check_boxes(profile: Profile, *, what: str | None = None, distance_offset: float = 0.0) -> None:
    """QcError unless MuJoCo's boxes (one per sloped segment, TERRAIN_THICKNESS deep) carry
    ``profile`` exactly: no zero-width spike, no box's bottom corner above the road (to 1e-9 m);
    under ``5,0 / 5.0001,0.05 / 5.0002,0`` a box would stand out (body NRMSE 30%)."""
    what = what or f"the road ({profile.name})"
    check_no_zero_width_spike(profile, what=what)
    x, z = corners(profile)
    dx, dz = np.diff(x), np.diff(z)
    sloped = dx > 0
    if not np.any(sloped):
        return
    x0, z0, x1, z1, dx, dz = (a[sloped] for a in (x[:-1], z[:-1], x[1:], z[1:], dx, dz))
    length = np.hypot(dx, dz)
    nx, nz = -dz / length, dx / length  # upward normal
    lo, hi = profile.x_range
    for ex, ez in ((x0, z0), (x1, z1)):
        bx, bz = ex - TERRAIN_THICKNESS * nx, ez - TERRAIN_THICKNESS * nz  # a bottom corner
        above = np.where((bx >= lo) & (bx <= hi), bz - np.interp(bx, profile.x, profile.z), -np.inf)
        k = int(np.argmax(above))
        if above[k] > 1e-9:
            raise QcError(
                f"{what} has a feature too narrow for MuJoCo's terrain boxes near distance "
                f"{ex[k] + distance_offset:.4g} m: the box under its steep side there ({TERRAIN_THICKNESS:g} m deep "
                f"along its normal) would stand {above[k]:.3g} m above the road at {bx[k] + distance_offset:.4g} m, "
                f"where the reference rolls over none; give its sides vertical walls (a repeated distance) "
                f"or make it wider, or give the road on a uniform grid (a heightfield carries any shape)")
