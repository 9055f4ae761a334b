"""Road profiles, and the road input the linear reference receives from them.

A road is a piecewise-linear profile z(x), extruded across y: vertices (x_i, z_i) with x
non-decreasing (two vertices at the same x make a vertical wall, as at a sharp pothole
edge). This one description feeds both sides of the comparison:

- qc_mujoco.sim.model turns it into MuJoCo geometry, boxes (one per sloped or flat segment)
  or a heightfield (uniform grid, exactly the same polyline), and
- :func:`road_input` turns it into the reference's road displacement: the path of the
  lowest point of a wheel of radius R rolling over the profile, i.e. the envelope of the
  circles of radius R touching the profile, minus R. A wheel cannot follow a sharp edge;
  it pivots on the corner, and this is what the engine's tread sphere does too.

Units: metres throughout. The road level before any feature is z = 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from qc_mujoco.arguments import number
from qc_mujoco.errors import QcError


@dataclass(frozen=True)
class Profile:
    """A piecewise-linear road profile.

    Attributes:
      x: vertex positions along the road (n,) [m], non-decreasing.
      z: vertex heights (n,) [m].
      name: what it is, for reports ("pothole depth 0.1 m, length 0.6 m").
      uniform: True when x is a uniform grid (a heightfield can carry it exactly).
    """

    x: np.ndarray
    z: np.ndarray
    name: str = "road"
    uniform: bool = field(default=False)

    def __post_init__(self):
        x = np.asarray(self.x, dtype=float)
        z = np.asarray(self.z, dtype=float)
        if x.ndim != 1 or x.shape != z.shape or x.size < 2:
            raise QcError(f"profile needs matching 1-D x and z with at least 2 vertices, got {x.shape} and {z.shape}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(z))):
            raise QcError("profile vertices must be finite")
        if np.any(np.diff(x) < 0):
            raise QcError("profile x must be non-decreasing")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "z", z)

    def height(self, xq) -> np.ndarray:
        """Surface height at xq [m] (at a vertical wall, the lower side's value is not defined:
        np.interp takes the last vertex at that x)."""
        return np.interp(xq, self.x, self.z)

    @property
    def x_range(self) -> tuple[float, float]:
        return float(self.x[0]), float(self.x[-1])


def flat(x_min: float, x_max: float) -> Profile:
    """A flat road at z = 0 from x_min to x_max."""
    return Profile(np.array([x_min, x_max]), np.zeros(2), name="flat road")


def pothole(*, start: float = 0.0, depth: float = 0.1, length: float = 0.6, ramp: float = 0.0,
            x_min: float = -10.0, x_max: float = 10.0) -> Profile:
    """A pothole: flat road, an edge down, a flat bottom, an edge up, flat road.

    Args:
      start: x of the leading edge at road level [m].
      depth: depth below the road [m].
      length: opening at road level [m].
      ramp: horizontal run of each edge [m]; 0 gives vertical walls (a sharp pothole).
      x_min, x_max: extent of the road [m].
    """
    depth = number("depth", depth, "m", lo=0)
    length = number("length", length, "m", lo=0)
    ramp = number("ramp", ramp, "m", lo=0, lo_open=False)
    if 2 * ramp >= length:
        raise QcError(f"ramp must be below half the pothole length ({length / 2} m), got {ramp}")
    end = start + length
    if not x_min < start or not end < x_max:
        raise QcError(f"pothole [{start}, {end}] m must lie inside the road [{x_min}, {x_max}] m")
    x = [x_min, start, start + ramp, end - ramp, end, x_max]
    z = [0.0, 0.0, -depth, -depth, 0.0, 0.0]
    return Profile(np.array(x), np.array(z), name=f"pothole depth {depth:g} m, length {length:g} m, ramp {ramp:g} m")


def bump(*, start: float = 0.0, height: float = 0.08, length: float = 3.7, segment: float = 0.01,
         x_min: float = -10.0, x_max: float = 10.0, uniform: bool = False) -> Profile:
    """A speed hump of cosine shape, z = h/2 (1 - cos(2 pi (x - start) / length)).

    The cosine is smooth and starts and ends with zero slope, a common idealisation of a
    road hump. It is represented by straight segments of about ``segment`` metres (the
    profile is exactly that polyline on both sides of the comparison). With ``uniform``
    the whole road is on one grid of that spacing (for a heightfield), the hump's ends on
    grid nodes.
    """
    height = number("height", height, "m", lo=0)
    length = number("length", length, "m", lo=0)
    segment = number("segment", segment, "m", lo=0)
    end = start + length
    if not x_min < start or not end < x_max:
        raise QcError(f"bump [{start}, {end}] m must lie inside the road [{x_min}, {x_max}] m")
    name = f"cosine bump height {height:g} m, length {length:g} m"
    n = max(int(np.ceil(length / segment)), 4)
    if uniform:
        step = length / n
        k = np.arange(np.floor((x_min - start) / step), np.ceil((x_max - start) / step) + 1)
        x = start + k * step
        inside = (x >= start) & (x <= end)
        z = np.where(inside, 0.5 * height * (1.0 - np.cos(2.0 * np.pi * (x - start) / length)), 0.0)
        return Profile(x, z, name=name, uniform=True)
    xs = np.linspace(start, end, n + 1)
    zs = 0.5 * height * (1.0 - np.cos(2.0 * np.pi * (xs - start) / length))
    x = np.concatenate([[x_min], xs, [x_max]])
    z = np.concatenate([[0.0], zs, [0.0]])
    return Profile(x, z, name=name)


# The one rule for "this x is a uniform grid", for every reader: each x lies within this
# fraction of the spacing from x0 + k dx. Relative to the spacing, not to x, so that it
# holds wherever the distances start (a 1 mm grid at 12 km carries float64 round-off of
# ~2e-12 m, 2e-9 of its spacing); 1e-4 admits CSV files written with 6 significant digits
# (a sample moved by ~1e-6 of a 1 cm spacing), far below the tyre contact's own static
# penetration (31-39 um). A grid within it is snapped onto x0 + k dx, which is what a
# heightfield carries, so that the engine and the reference see the same road.
UNIFORM_RTOL = 1e-4


def uniform_grid(x, *, rtol: float = UNIFORM_RTOL) -> np.ndarray | None:
    """``x`` (n,) [m] snapped onto x0 + k dx, dx = (x[-1] - x[0]) / (n - 1), when every
    sample lies within ``rtol`` dx of it and x increases; else None. An x that is already a
    grid to round-off (spacings equal within 1e-9 of each other) is returned unchanged."""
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
    """A profile on a uniform grid (a heightfield carries it exactly): x within
    UNIFORM_RTOL of its spacing from a grid (see :func:`uniform_grid`), snapped onto it."""
    grid = uniform_grid(x)
    if grid is None:
        raise QcError("a sampled road needs a uniform, increasing x grid "
                      f"(every x within {UNIFORM_RTOL:g} of the spacing from x0 + k dx)")
    return Profile(grid, z, name=name, uniform=True)


def zero_width_spikes(profile: Profile) -> np.ndarray:
    """Distances [m] of the profile's zero-width spikes: vertices at a repeated x that rise
    above both the first and the last vertex at that x (``5,0 / 5,0.05 / 5,0``). Solid
    terrain cannot carry them (a box or heightfield has no zero-width part), while the
    rolling wheel's envelope would climb their tip; a zero-width crack (a vertex below
    both ends) is harmless: no wheel reaches into it, on either side of the comparison."""
    x, z = profile.x, profile.z
    same = np.diff(x) == 0.0
    if x.size < 3 or not np.any(same[:-1] & same[1:]):
        return np.empty(0)
    # Runs of equal x with at least three vertices: [start, end] index pairs.
    edges = np.flatnonzero(np.diff(np.concatenate([[0], same.astype(np.int8), [0]])))
    out = []
    for a, b in zip(edges[::2], edges[1::2]):  # vertices a..b share one x
        if b - a >= 2 and z[a + 1:b].max() > max(z[a], z[b]):
            out.append(x[a])
    return np.asarray(out, dtype=float)


def check_no_zero_width_spike(profile: Profile, *, what: str = "the road") -> None:
    """QcError naming the first zero-width spike of ``profile`` (see :func:`zero_width_spikes`)."""
    spikes = zero_width_spikes(profile)
    if spikes.size:
        raise QcError(f"{what} has a spike of zero width at distance {spikes[0]:g} m (vertices at one distance "
                      f"going up and back down): MuJoCo's solid terrain cannot carry a feature of no width, "
                      f"so the engine would not see what the reference rolls over; give it a width "
                      f"(distinct distances for its sides)")


def corners(profile: Profile) -> tuple[np.ndarray, np.ndarray]:
    """The profile's vertices less those inside a straight run (one box per straight run)."""
    x, z = profile.x, profile.z
    dx, dz = np.diff(x), np.diff(z)
    # Cross product of consecutive segment directions: zero where the slope does not change.
    turn = dx[:-1] * dz[1:] - dz[:-1] * dx[1:]
    lengths = np.hypot(dx, dz)
    keep = np.concatenate([[True], np.abs(turn) > 1e-12 * lengths[:-1] * lengths[1:], [True]])
    return x[keep], z[keep]


def wheel_centre_height(profile: Profile, xq, radius: float) -> np.ndarray:
    """Height of the centre of a wheel of ``radius`` resting on the profile at xq [m].

    The maximum, over everything within reach, of (a) the circle about each vertex and
    (b) each segment offset by ``radius`` along its upward normal, where the foot of the
    normal lies on the segment. Exact for the polyline; vertical walls contribute through
    their end vertices.

    Args:
      profile: the road.
      xq: wheel-centre positions along the road (m,) [m]; all within the profile's range
        shrunk by the radius.
      radius: wheel radius [m].
    Returns:
      (m,) wheel-centre heights [m].
    """
    radius = number("radius", radius, "m", lo=0)
    xq = np.atleast_1d(np.asarray(xq, dtype=float))
    lo, hi = profile.x_range
    if xq.size and (xq.min() < lo + radius or xq.max() > hi - radius):
        raise QcError(
            f"wheel positions [{xq.min():.3f}, {xq.max():.3f}] m leave the road [{lo:.3f}, {hi:.3f}] m "
            f"(less the wheel radius {radius} m)"
        )
    x, z = profile.x, profile.z
    out = np.empty_like(xq)
    # Vertices that can touch the wheel lie within one radius; their index window is at
    # most `width` long, padded by one on each side to catch the segments that cross it.
    first = np.clip(np.searchsorted(x, xq - radius, side="left") - 1, 0, x.size - 2)
    last = np.clip(np.searchsorted(x, xq + radius, side="right"), 1, x.size - 1)
    width = int((last - first).max()) + 1
    chunk = max(1, 2_000_000 // width)  # bounds the (chunk x width) work arrays to ~16 MB each
    for a in range(0, xq.size, chunk):
        out[a:a + chunk] = _envelope(x, z, xq[a:a + chunk], first[a:a + chunk], width, radius)
    return out


def _envelope(x, z, xq, first, width, radius):
    idx = np.minimum(first[:, None] + np.arange(width)[None, :], x.size - 1)  # (m, width)
    # (a) circles about the vertices.
    dxv = xq[:, None] - x[idx]
    reach = np.abs(dxv) <= radius
    cand = np.where(reach, z[idx] + np.sqrt(np.clip(radius**2 - dxv**2, 0.0, None)), -np.inf)
    best = cand.max(axis=1)
    # (b) offset segments idx -> idx + 1 (non-vertical ones only).
    j0 = np.minimum(idx, x.size - 2)
    x0, z0, x1, z1 = x[j0], z[j0], x[j0 + 1], z[j0 + 1]
    sx, sz = x1 - x0, z1 - z0
    seg_len = np.hypot(sx, sz)
    sloped = sx > 0
    with np.errstate(invalid="ignore", divide="ignore"):
        nx, nz = -sz / seg_len, sx / seg_len  # upward unit normal
        s = (xq[:, None] - x0 - radius * nx) / sx  # where on the segment the normal's foot lies
        zc = z0 + s * sz + radius * nz
    ok = sloped & (s >= 0.0) & (s <= 1.0)
    best = np.maximum(best, np.where(ok, zc, -np.inf).max(axis=1))
    return best


def road_input(profile: Profile, xq, radius: float) -> np.ndarray:
    """The road displacement the linear reference receives: the path of the lowest point
    of the rolling wheel, wheel_centre_height - radius [m] (0 on the flat road)."""
    return wheel_centre_height(profile, xq, radius) - radius


TERRAIN_THICKNESS = 0.5  # m: MuJoCo's road boxes' depth, deeper than any pothole, so vertical walls are box faces


def check_boxes(profile: Profile, *, what: str | None = None, distance_offset: float = 0.0) -> None:
    """QcError unless MuJoCo's terrain boxes (one per sloped segment, sim.model_terrain) carry ``profile`` exactly: no
    zero-width spike (terrain.zero_width_spikes), and no box standing above the road. A box
    is TERRAIN_THICKNESS deep along its segment's normal, so under a steep side its depth
    runs sideways: a narrow steep feature (``5,0 / 5.0001,0.05 / 5.0002,0``) would get a
    0.05 m block 0.5 m long beside it that the reference does not roll over (measured: body
    NRMSE 30%). Every box's bottom corners must lie at or below the road (to 1e-9 m).
    ``what`` names the road in the message; ``distance_offset`` [m] is added to the
    distances it gives (a road file's own distances)."""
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
        inside = (bx >= lo) & (bx <= hi)
        above = np.where(inside, bz - np.interp(bx, profile.x, profile.z), -np.inf)
        k = int(np.argmax(above))
        if above[k] > 1e-9:
            raise QcError(
                f"{what} has a feature too narrow for MuJoCo's terrain boxes near distance "
                f"{ex[k] + distance_offset:.4g} m: the box under its steep side there ({TERRAIN_THICKNESS:g} m deep "
                f"along its normal) would stand {above[k]:.3g} m above the road at {bx[k] + distance_offset:.4g} m, "
                f"where the reference rolls over none; give its sides vertical walls (a repeated distance) "
                f"or make it wider, or give the road on a uniform grid (a heightfield carries any shape)")
