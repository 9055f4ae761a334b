"""The ``road`` scenario: the car over a road file (scenario.roadfile) from a flat lead-in, by
default to its end. The file is moved to start at x = 0 (full float precision); its first distance
(a chainage: 730 m, 12 km) is the option ``road_start``, so that messages give the file's distances.
"""

from __future__ import annotations

import math

import numpy as np

from qc_mujoco.arguments import number
from qc_mujoco.fileio import resources
from qc_mujoco.scenario import defaults, roadfile, terrain
from qc_mujoco.errors import QcError
from qc_mujoco.scenario.base import (LEAD_S, MAX_CONTACT_ANGLE_DEG, MAX_DURATION_S, RADIUS_MAX, SIGNAL_FLOOR_M,
                                     TOLERANCE_TERRAIN, Builder, Scenario)

# Geometry, measured on ISO 8608 roads (4 s, EV, RK4 at 0.2 ms), both exact on a uniform
# polyline: class C at 20 m/s heightfield 1.13 s engine, body NRMSE 0.36%, boxes 4.34 s, 0.29%;
# class D at 10 m/s 0.83 s, 0.18% against 2.53 s, 0.17%; class C as a 2 cm CSV file 3.06 s,
# 0.27% against 15.9 s, 0.22%. So a uniform grid gets the heightfield (a fifth to a third of the
# cost); a non-uniform CSV profile boxes, which carry any polyline (resampling changes the road).
DEFAULT_SPEED = 20.0  # m/s, as iso_road: measured roads are driven at road speeds
END_MARGIN_M = 0.01  # m of profile left past the wheel at the end of a default-length run


def make(*, road=None, road_offset=None, speed=None, duration=None, tolerance=None, representation=None) -> Scenario:
    """The road scenario over the file ``road`` (``road_offset`` [m] for OpenCRG)."""
    if road is None:
        raise QcError("scenario 'road' needs a road file: --road FILE (.csv: distance [m], height [m]; or .crg)")
    road = roadfile.load(road, offset=road_offset)
    v = number("speed", DEFAULT_SPEED if speed is None else speed, "m/s", lo=0, hi=60)
    terrain.check_no_zero_width_spike(road.profile, what=f"road file {road.path!r}")  # distances as in the file
    x = road.profile.x - road.start  # the file's first sample at x = 0 (a uniform grid stays one)
    x[0] = 0.0
    make_profile = terrain.sampled if road.profile.uniform else terrain.Profile
    profile = make_profile(x, road.profile.z, name=road.profile.name)
    span = float(np.ptp(profile.z))
    if span < SIGNAL_FLOOR_M:
        raise QcError(f"road file {road.path!r} is flat within {SIGNAL_FLOOR_M:g} m (heights span "
                      f"{span:g} m): below that the error measured is round-off over round-off")
    rep = representation or ("heightfield" if profile.uniform else "boxes")
    if rep == "heightfield" and not profile.uniform:
        raise QcError(f"--terrain heightfield needs a road on a uniform distance grid; {road.path!r} is not "
                      f"(a repeated distance or a varying spacing): use --terrain boxes")
    lead = max(LEAD_S * v, RADIUS_MAX + 0.1) + RADIUS_MAX + 2.0
    _check_samples(road, profile, lead)
    profile = _with_lead_in(profile, lead)
    if rep == "boxes":
        terrain.check_boxes(profile, what=f"road file {road.path!r}", distance_offset=road.start)
    if duration is None:
        # Until the far side of any wheel up to RADIUS_MAX reaches the file's end.
        duration = (road.length - RADIUS_MAX - END_MARGIN_M + LEAD_S * v) / v
        if duration <= 0:
            raise QcError(f"road file {road.path!r} covers {road.length:g} m, too short for any run: the wheel "
                          f"needs at least {RADIUS_MAX + END_MARGIN_M:g} m")
        duration = min(duration, MAX_DURATION_S)
    else:
        duration = number("duration", duration, "s", lo=0, hi=MAX_DURATION_S)
    crg = {"road_offset": road.offset} if road.format == "crg" else {}
    options = {"road": road.path, "speed": v, **crg, "road_start": road.start}
    return defaults.with_default_setting(Scenario("road", "terrain", duration, options, tolerance or TOLERANCE_TERRAIN,
                                                  speed=v, profile=profile, representation=rep))


def _check_samples(road: roadfile.RoadFile, profile: terrain.Profile, lead: float) -> None:
    """Refuse, before allocating them, more terrain samples than the --max-memory budget holds."""
    n = profile.x.size
    extra = math.ceil(lead / (profile.x[1] - profile.x[0])) if profile.uniform else 1
    need = resources.ROAD_BYTES_PER_SAMPLE * (n + extra)
    room = resources.road_limit_bytes() - resources.BASE_BYTES
    if need > room:
        spacing = f" at its {profile.x[1] - profile.x[0]:.3g} m spacing" if profile.uniform else ""
        raise QcError(f"road file {road.path!r}: its {n:,} samples and the {lead:.3g} m lead-in{spacing} make "
                      f"{n + extra:.4g} terrain samples, about {need / resources.GB:.2g} GB, more than the "
                      f"{resources.road_limit_bytes() / resources.GB:g} GB allowed: give a coarser or shorter road, "
                      f"or raise --max-memory")


def _with_lead_in(profile: terrain.Profile, lead: float) -> terrain.Profile:
    """The profile after ``lead`` [m] of flat road at z = 0 (on its grid where uniform)."""
    x, z = profile.x, profile.z
    if profile.uniform:
        dx = x[1] - x[0]
        k = math.ceil(lead / dx)
        xs = x[0] + dx * np.arange(-k, x.size)
        return terrain.sampled(xs, np.concatenate([np.zeros(k), z]), name=profile.name)
    return terrain.Profile(np.concatenate([[x[0] - lead], x]), np.concatenate([[0.0], z]), name=profile.name)


def check_wheel(scenario: Scenario, radius: float) -> None:
    """The profile covers the run, with no wall steeper than MAX_CONTACT_ANGLE_DEG for ``radius`` [m]."""
    path = scenario.options["road"]
    start_in_file = scenario.options.get("road_start", 0.0)  # file distance = profile x + this
    start = scenario.start_x(radius)
    end = start + scenario.speed * scenario.duration
    x_end = scenario.profile.x_range[1]
    if end + radius > x_end:
        covered = x_end - scenario.feature_start
        need = end + radius - scenario.feature_start
        raise QcError(f"road file {path!r} covers {covered:g} m; at {scenario.speed:g} m/s for {scenario.duration:g} s "
                      f"the wheel needs {need:.4g} m of it (speed x duration - lead-in {scenario.feature_start - start:g} m "
                      f"+ wheel radius {radius:g} m): use a shorter --duration or a lower --speed")
    # The wheel centre's path over the driven part: its slope is the tangent of the normal's angle.
    step = min(radius / 100.0, 0.005)
    xq = np.arange(start, end + step, step)
    xq = xq[xq <= x_end - radius]
    zc = terrain.wheel_centre_height(scenario.profile, xq, radius)
    slope = np.abs(np.diff(zc)) / step
    k = int(np.argmax(slope))
    if slope[k] > math.tan(math.radians(MAX_CONTACT_ANGLE_DEG)):
        angle = math.degrees(math.atan(slope[k]))
        raise QcError(f"road file {path!r} has a wall near distance {xq[k] + start_in_file:.3f} m that a "
                      f"wheel of radius {radius:g} m meets {angle:.0f} degrees from vertical (at most "
                      f"{MAX_CONTACT_ANGLE_DEG:g}, as at a step of half the wheel radius, {radius / 2:g} m): "
                      f"the tread cannot climb it")


BUILDER = Builder("road", ("road", "road_offset", "speed", "representation"), make, check_wheel)
