"""The ``road`` scenario: the quarter car over a measured road profile read from a file.

MuJoCo drives the tread over the file's profile as terrain geometry; the reference gets the
rolling-wheel (enveloped) input of the same profile (terrain.road_input), as for every
terrain scenario. The car starts on a flat lead-in before the file's first sample, at the
first sample's height (heights are relative to the road's start, see qc_mujoco.roadfile),
and by default drives until its wheel reaches the end of the file.

Built by ``scenarios.make("road", road=FILE, road_offset=V, speed=..., duration=...)``;
its checks against the wheel's geometry run from ``scenarios.check_wheel``.
"""

from __future__ import annotations

import math

import numpy as np

from qc_mujoco import roadfile, scenarios, terrain
from qc_mujoco.errors import QcError

# Terrain geometry for a road file, measured on ISO 8608 roads (4 s, EV, RK4 at 0.2 ms) as
# both representations carry a uniform polyline exactly:
#   class C at 20 m/s (5051 vertices): heightfield engine 1.13 s, body NRMSE 0.36%;
#                                      boxes 4.34 s, 0.29%
#   class D at 10 m/s (2801 vertices): heightfield 0.83 s, 0.18%; boxes 2.53 s, 0.17%
# and as a road file: class C, seed 1, written to CSV (2 cm, 6 digits), 20 m/s for 4 s
# (6626 vertices, the machine busier): heightfield 3.06 s, 0.27%; boxes 15.9 s, 0.22%.
# The heightfield costs a fifth to a third of the boxes for agreement within 0.07
# percentage points (both far inside the 2% tolerance), so it is the default on a uniform
# grid (every OpenCRG file, most CSV files). A non-uniform CSV profile (a vertical step is a
# repeated distance) gets boxes, which carry any polyline exactly; resampling it onto a
# grid would change the road.
DEFAULT_TIMESTEP = 2e-4  # s: a measured road is rough; see scenarios._iso_road for why 1 ms is not enough
END_MARGIN_M = 0.01  # m of profile left past the wheel at the end of a default-length run


def make(path, *, offset=None, speed=None, duration=None, tolerance=None, representation=None) -> scenarios.Scenario:
    """The road scenario over the profile in ``path`` (see the module docstring)."""
    if path is None:
        raise QcError("scenario 'road' needs a road file: --road FILE (.csv: distance [m], height [m]; or .crg)")
    road = roadfile.load(path, offset=offset)
    v = scenarios._num("speed", scenarios.ROAD_DEFAULT_SPEED if speed is None else speed, "m/s", lo=0, hi=60)
    profile = road.profile
    span = float(np.ptp(profile.z))
    if span < scenarios.SIGNAL_FLOOR_M:
        raise QcError(f"road file {road.path!r} is flat within {scenarios.SIGNAL_FLOOR_M:g} m (heights span "
                      f"{span:g} m): below that the error measured is round-off over round-off")
    rep = representation or ("heightfield" if profile.uniform else "boxes")
    if rep == "heightfield" and not profile.uniform:
        raise QcError(f"--terrain heightfield needs a road on a uniform distance grid; {road.path!r} is not "
                      f"(a repeated distance or a varying spacing): use --terrain boxes")
    lead = max(scenarios.LEAD_S * v, scenarios.RADIUS_MAX + 0.1) + scenarios.RADIUS_MAX + 2.0
    x0 = profile.x_range[0]
    if duration is None:
        # Until the wheel's far side reaches the file's end, for any wheel up to RADIUS_MAX
        # (start_x puts the wheel at least LEAD_S * v before the file; see check_wheel).
        duration = (road.length - scenarios.RADIUS_MAX - END_MARGIN_M + scenarios.LEAD_S * v) / v
        if duration <= 0:
            raise QcError(f"road file {road.path!r} covers {road.length:g} m, too short for any run: the wheel "
                          f"needs at least {scenarios.RADIUS_MAX + END_MARGIN_M:g} m")
        duration = min(duration, scenarios.MAX_DURATION_S)
    else:
        duration = scenarios._num("duration", duration, "s", lo=0, hi=scenarios.MAX_DURATION_S)
    options = {"road": road.path, "speed": v}
    if road.format == "crg":
        options["road_offset"] = road.offset
    return scenarios.Scenario("road", "terrain", duration, options, tolerance or scenarios.TOLERANCE_TERRAIN,
                              speed=v, profile=_with_lead_in(profile, lead), representation=rep,
                              feature_start=x0, timestep=DEFAULT_TIMESTEP)


def _with_lead_in(profile: terrain.Profile, lead: float) -> terrain.Profile:
    """The profile with ``lead`` metres of flat road at z = 0 before its first sample (on
    its own grid where it is uniform, so that a heightfield still carries it exactly)."""
    x, z = profile.x, profile.z
    if profile.uniform:
        dx = x[1] - x[0]
        k = math.ceil(lead / dx)
        xs = x[0] + dx * np.arange(-k, x.size)
        return terrain.sampled(xs, np.concatenate([np.zeros(k), z]), name=profile.name)
    return terrain.Profile(np.concatenate([[x[0] - lead], x]), np.concatenate([[0.0], z]), name=profile.name)


def check_wheel(scenario: scenarios.Scenario, radius: float) -> None:
    """The road scenario's geometry checks for a wheel of ``radius`` [m]: the profile covers
    the run, and nowhere is a wall the tread cannot climb (its contact normal more than
    MAX_CONTACT_ANGLE_DEG from vertical, as at a pothole edge deeper than half the radius)."""
    path = scenario.options["road"]
    start = scenario.start_x(radius)
    end = start + scenario.speed * scenario.duration
    x_end = scenario.profile.x_range[1]
    if end + radius > x_end:
        covered = x_end - scenario.feature_start
        need = end + radius - scenario.feature_start
        raise QcError(f"road file {path!r} covers {covered:g} m; at {scenario.speed:g} m/s for {scenario.duration:g} s "
                      f"the wheel needs {need:.4g} m of it (speed x duration - lead-in {scenario.feature_start - start:g} m "
                      f"+ wheel radius {radius:g} m): use a shorter --duration or a lower --speed")
    # The wheel centre's path, finely sampled over the driven part: its slope is the
    # tangent of the contact normal's angle from vertical.
    step = min(radius / 100.0, 0.005)
    xq = np.arange(start, end + step, step)
    xq = xq[xq <= x_end - radius]
    zc = terrain.wheel_centre_height(scenario.profile, xq, radius)
    slope = np.abs(np.diff(zc)) / step
    k = int(np.argmax(slope))
    limit = math.tan(math.radians(scenarios.MAX_CONTACT_ANGLE_DEG))
    if slope[k] > limit:
        angle = math.degrees(math.atan(slope[k]))
        raise QcError(f"road file {path!r} has a wall near distance {xq[k]:.3f} m that a wheel of radius {radius:g} m "
                      f"meets {angle:.0f} degrees from vertical (at most {scenarios.MAX_CONTACT_ANGLE_DEG:g}, as at a "
                      f"step of half the wheel radius, {radius / 2:g} m): the tread cannot climb it")
