"""The road in MuJoCo: a terrain.Profile as geoms (boxes, or one heightfield), and the
checks that those geoms are the profile the reference rolls over, no more and no less.

Used by qc_mujoco.sim.model (which re-exports set_terrain, check_boxes and the constants); the
boxes' geometry check itself is numpy alone (scenario.terrain.check_boxes), so that a road file
is checked without MuJoCo.
Units: metres.
"""

from __future__ import annotations

import mujoco
import numpy as np

from qc_mujoco.errors import QcError, UnknownNameError
from qc_mujoco.scenario.terrain import TERRAIN_THICKNESS, Profile, check_boxes, road_input
from qc_mujoco.scenario.terrain import corners as terrain_corners  # one box per straight run

TERRAIN_WIDTH = 2.0  # m across y
ROAD_RGBA = (0.28, 0.28, 0.30, 1.0)  # the colour of the road geoms build adds
# m: the road under the wheel at rest must be at z = 0 to this (round-off of the envelope
# over a road moved to the origin, ~1e-15 m), far below the static sink (31-39 um).
ROAD_LEVEL_TOL = 1e-9


def set_terrain(spec: mujoco.MjSpec, profile: Profile, *, representation: str = "boxes") -> None:
    """Make ``profile`` the road: replaces any road there is (geoms named terrain_*, heightfields).

    representation 'boxes': one box per non-vertical segment, its top face exactly the
    segment (cheap, exact for few segments); 'heightfield': one heightfield over a uniform
    grid (the profile must be uniform), two rows across y, so every cell is planar and the
    surface is exactly the polyline.
    """
    for geom in list(spec.geoms):
        if geom.name.startswith("terrain_"):
            spec.delete(geom)
    for hfield in list(spec.hfields):
        spec.delete(hfield)
    if representation == "boxes":
        _add_boxes(spec, profile)
    elif representation == "heightfield":
        _add_heightfield(spec, profile)
    else:
        raise UnknownNameError("terrain representation", representation, ("boxes", "heightfield"))


def terrain_geom(spec: mujoco.MjSpec, name: str, **kwargs):
    kwargs.setdefault("rgba", ROAD_RGBA)
    return spec.worldbody.add_geom(name=name, contype=0, conaffinity=1, **kwargs)


def _add_boxes(spec: mujoco.MjSpec, profile: Profile) -> None:
    check_boxes(profile)  # the boxes must be the profile, no more, no less
    t = TERRAIN_THICKNESS / 2
    count = 0
    x, z = terrain_corners(profile)
    for x0, z0, x1, z1 in zip(x[:-1], z[:-1], x[1:], z[1:]):
        if x1 <= x0:
            continue  # vertical wall: the neighbouring boxes' faces make it
        dx, dz = x1 - x0, z1 - z0
        length = np.hypot(dx, dz)
        nx, nz = -dz / length, dx / length  # upward normal
        theta = np.arctan2(dz, dx)
        # Rotation about y by -theta takes the box's x axis onto the segment.
        quat = [np.cos(-theta / 2), 0.0, np.sin(-theta / 2), 0.0]
        centre = [(x0 + x1) / 2 - t * nx, 0.0, (z0 + z1) / 2 - t * nz]
        terrain_geom(spec, f"terrain_{count}", type=mujoco.mjtGeom.mjGEOM_BOX,
                     size=[length / 2, TERRAIN_WIDTH / 2, t], pos=centre, quat=quat)
        count += 1


def _add_heightfield(spec: mujoco.MjSpec, profile: Profile) -> None:
    if not profile.uniform:
        raise QcError("a heightfield needs a profile on a uniform grid (terrain.sampled)")
    z = profile.z
    lo, hi = float(z.min()), float(z.max())
    elevation = max(hi - lo, 1e-9)  # MuJoCo normalises the data to [0, 1] at compile time
    x0, x1 = profile.x_range
    ncol = z.size
    data = np.tile((z - lo) / elevation, 2)  # row-major, nrow = 2 identical rows across y
    spec.add_hfield(name="terrain_hfield", nrow=2, ncol=ncol,
                    size=[(x1 - x0) / 2, TERRAIN_WIDTH / 2, elevation, TERRAIN_THICKNESS],
                    userdata=data.tolist())
    terrain_geom(spec, "terrain_hfield", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain_hfield",
                 pos=[(x0 + x1) / 2, 0.0, lo])


def check_rest_on_road(profile: Profile, radius: float, *, rest_x: float) -> None:
    """QcError unless the wheel (``radius`` [m]) at its rest position, x = rest_x,
    stands on the road at its level z = 0, where static_equilibrium finds the rest pose
    (every run's road starts flat at z = 0 there: see scenarios.Scenario.start_x): a road
    that does not reach under it (one whose distances start far from 0 m, not moved to the
    origin) would leave the tread touching nothing."""
    lo, hi = profile.x_range
    if not lo + radius <= rest_x <= hi - radius:
        raise QcError(f"the road ({profile.name}) spans x = {lo:g} to {hi:g} m, not under the wheel at its rest "
                      f"position x = {rest_x:g} m (radius {radius:g} m): a road must reach from at least "
                      f"{rest_x - radius:g} to {rest_x + radius:g} m, at z = 0 (move its distances)")
    level = float(road_input(profile, [rest_x], radius)[0])
    if abs(level) > ROAD_LEVEL_TOL:
        raise QcError(f"the road ({profile.name}) is at z = {level:.3g} m under the wheel at its rest position "
                      f"x = {rest_x:g} m, not at the level 0 every run starts from: give it a flat lead-in "
                      f"at z = 0 there")
