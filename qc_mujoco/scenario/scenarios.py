"""Scenarios by name (:func:`make`, through the registry :data:`BUILDERS`), every value checked:
kinematic roads (``road_step``, ``sine``, ``chirp``: a mocap road under the tyre spring, any error
the integrator's); ``force_step``; terrain (``pothole``, ``bump``, ``iso_road``, ``road``: the tread
over MuJoCo geometry, the reference on its rolling-wheel input). What cannot be graded is refused
before any work (:func:`check_wheel`, :func:`check_tyre`, signal floors).
"""

from __future__ import annotations

import functools
import inspect

import numpy as np

from qc_mujoco import arguments
from qc_mujoco.arguments import number
from qc_mujoco.scenario import defaults, road as road_scenario, terrain
from qc_mujoco.errors import QcError
from qc_mujoco.scenario.base import (  # noqa: F401 - Inputs, MAX_STEPS: re-exported
    LEAD_S, MAX_DURATION_S, MAX_STEPS, RADIUS_MAX, SIGNAL_FLOOR_M, SIGNAL_FLOOR_N, TOLERANCE_KINEMATIC,
    TOLERANCE_TERRAIN, Builder, Inputs, Scenario)

TARGETS = ("seat", "body", "wheel")
SETTLE_S = 3.0  # s after a terrain feature is passed: the slowest mode (~2 Hz, zeta ~0.3) has decayed e^-11
ISO_ROAD_TAPER_M = 5.0  # m over which an iso_road's roughness fades in after its flat lead-in
# m: an iso_road is its seed's road on a 2 cm grid (17 points on ISO 8608's shortest wavelength,
# 0.35 m), sampled for the heightfield at its spacing: 10 cm by default, which the 0.3 m wheel
# bridges (the exact reference moves by at most 0.112% NRMSE against the 2 cm grid on 51 roads) at
# about half the cost of a step (benchmarks/iso_road_grid.py); at most 0.17 m, two points on 0.35 m.
ISO_ROAD_GRID_M, ISO_ROAD_SPACING_M, ISO_ROAD_SPACING_MAX_M = 0.02, 0.1, 0.17
REPRESENTATIONS = ("boxes", "heightfield")


def check_wheel(scenario: Scenario, radius: float) -> None:
    """Refuse a kinematic road over half the ``radius`` [m] (the tyre nears turning over); Builder's."""
    o, limit = scenario.options, 0.5 * radius
    for key in ("height", "amplitude"):
        if scenario.kind == "kinematic" and key in o and abs(o[key]) > limit:
            raise QcError(f"{'height' if key == 'height' else 'height (amplitude)'} must be at most half the wheel "
                          f"radius, {limit:g} m for wheel_radius {radius:g} m, got {o[key]:g}")
    own = BUILDERS[scenario.name].check_wheel
    if own is not None:
        own(scenario, radius)


def _check_pothole_wheel(scenario: Scenario, radius: float) -> None:
    depth, limit = scenario.options["depth"], 0.5 * radius
    if depth > limit:
        raise QcError(f"depth must be at most half the wheel radius, {limit:g} m for wheel_radius {radius:g} m, "
                      f"got {depth:g}: a deeper edge is a wall the tread cannot climb")


def check_tyre(scenario: Scenario, params, inputs=None) -> None:
    """Refuse a tyre compressed beyond the wheel radius on ``inputs`` (None: at the scenario's timestep):
    its force turns round (``--force=-4e4``: 276%)."""
    import linear_ref

    inputs = scenario.inputs(scenario.time_grid(scenario.timestep), params.wheel_radius) if inputs is None else inputs
    ref = linear_ref.simulate(params, inputs.t, road=inputs.road, forces=inputs.forces or None, hold=scenario.hold)
    extra = -np.asarray(ref["tyre_defl"])  # tyre_defl = wheel - road: compression beyond the static one [m]
    k = int(np.argmax(extra))
    static = params.static_deflections["tyre"]
    if static + extra[k] >= params.wheel_radius:
        raise QcError(
            f"the tyre would be compressed by {static + extra[k]:.3g} m at t = {inputs.t[k]:.3g} s "
            f"(static {static:.3g} m + {extra[k]:.3g} m), beyond the wheel radius {params.wheel_radius:g} m: the rim "
            f"would be on the road and the tyre spring turned inside out; use a smaller force or road height")


def make(name: str, *, speed: float | None = None, depth: float | None = None, length: float | None = None,
         height: float | None = None, target: str | None = None, force: float | None = None,
         frequency: float | None = None, duration: float | None = None, ramp: float | None = None,
         tolerance: float | None = None, representation: str | None = None, road_class: str | None = None,
         seed: int | None = None, spacing: float | None = None, road: str | None = None,
         road_offset: float | None = None) -> Scenario:
    """Scenario ``name`` with its defaults, every option checked (those that do not apply: None)."""
    given = {k: v for k, v in locals().items() if k not in ("name", "duration", "tolerance")}
    name = arguments.name("scenario", name, SCENARIOS)
    allowed = BUILDERS[name].options
    unused = [k for k, v in given.items() if v is not None and k not in allowed]
    if unused:
        raise QcError(f"option(s) {', '.join(option_flag(u) for u in unused)} do not apply to scenario {name!r} "
                      f"(it takes: {', '.join(option_flag(a) for a in allowed) or 'none of them'})")
    for key, value in given.items():  # names are checked against their lists, seed with its range, later
        if key == "road" and value is not None:
            arguments.path(key, value)
        elif value is not None and key not in ("target", "representation", "road_class", "seed"):
            arguments.real(key, value, OPTION_UNITS.get(key, ""))
    if duration is not None:
        duration = number("duration", duration, "s", lo=0, hi=MAX_DURATION_S)
    tol = None if tolerance is None else number("tolerance", tolerance, "", lo=0, hi=1)
    if representation is not None:
        arguments.name("terrain", representation, REPRESENTATIONS)
    return BUILDERS[name].make(duration=duration, tolerance=tol, **{k: given[k] for k in allowed})


def _road_step(*, height, duration, tolerance) -> Scenario:
    h = number("height", 0.1 if height is None else height, "m", lo=-1, hi=1, nonzero=True, floor=SIGNAL_FLOOR_M)
    return Scenario("road_step", "kinematic", duration or 3.0, {"height": h}, tolerance or TOLERANCE_KINEMATIC)


def _sine(*, height, frequency, duration, tolerance) -> Scenario:
    a = number("height (amplitude)", 0.02 if height is None else height, "m", lo=0, hi=1, floor=SIGNAL_FLOOR_M)
    f = number("frequency", 1.5 if frequency is None else frequency, "Hz", lo=0, hi=200)
    return Scenario("sine", "kinematic", duration or 5.0, {"amplitude": a, "frequency": f},
                    tolerance or TOLERANCE_KINEMATIC)


def _chirp(*, height, duration, tolerance) -> Scenario:
    a = number("height (amplitude)", 0.01 if height is None else height, "m", lo=0, hi=1, floor=SIGNAL_FLOOR_M)
    return Scenario("chirp", "kinematic", duration or 20.0, {"amplitude": a, "f_start": 0.5, "f_end": 20.0},
                    tolerance or TOLERANCE_KINEMATIC)


def _force_step(*, target, force, duration, tolerance) -> Scenario:
    tgt = "body" if target is None else arguments.name("target", target, TARGETS)
    f = number("force", -1000.0 if force is None else force, "N", lo=-1e6, hi=1e6, nonzero=True,
               floor=SIGNAL_FLOOR_N)
    return Scenario("force_step", "force", duration or 3.0, {"target": tgt, "force": f},
                    tolerance or TOLERANCE_KINEMATIC)


def _pothole(*, speed, depth, length, ramp, representation, duration, tolerance) -> Scenario:
    v = number("speed", 0.5 if speed is None else speed, "m/s", lo=0, hi=60)
    d = number("depth", 0.1 if depth is None else depth, "m", lo=0, hi=0.5, floor=SIGNAL_FLOOR_M)
    length_ = number("length", 0.6 if length is None else length, "m", lo=0, hi=20)
    r = number("ramp", 0.0 if ramp is None else ramp, "m", lo=0, hi=length_ / 2, lo_open=False)
    return _feature("pothole", v, length_, {"speed": v, "depth": d, "length": length_, "ramp": r},
                    representation or "boxes", duration, tolerance,
                    functools.partial(terrain.pothole, depth=d, length=length_, ramp=r))


def _bump(*, speed, height, length, representation, duration, tolerance) -> Scenario:
    v = number("speed", 0.5 if speed is None else speed, "m/s", lo=0, hi=60)
    h = number("height", 0.08 if height is None else height, "m", lo=0, hi=0.5, floor=SIGNAL_FLOOR_M)
    length_ = number("length", 3.7 if length is None else length, "m", lo=0, hi=50)
    rep = representation or "boxes"  # the same polyline as a heightfield at 0.21x its cost (bump_terrain.py)
    return _feature("bump", v, length_, {"speed": v, "height": h, "length": length_}, rep, duration, tolerance,
                    functools.partial(terrain.bump, height=h, length=length_, uniform=(rep == "heightfield")))


def _feature(name, v, feature, opts, rep, duration, tolerance, profile) -> Scenario:
    """A terrain feature ``feature`` [m] long at ``v`` [m/s]; ``profile(x_min=, x_max=)`` its road."""
    dur = duration or (LEAD_S + max(1.0, (feature + 1.0) / v) + SETTLE_S)
    if v * dur > 5000:
        raise QcError(f"speed x duration = {v * dur:g} m of road; at most 5000 m")
    start = -max(LEAD_S * v, 0.6)
    x_min, x_max = start - 2.0 - RADIUS_MAX, max(feature, start + v * dur) + 2.0 + RADIUS_MAX
    return defaults.with_default_setting(Scenario(name, "terrain", dur, opts, tolerance or TOLERANCE_TERRAIN, speed=v,
                                                  profile=profile(x_min=x_min, x_max=x_max), representation=rep))


def _iso_road(*, speed, road_class, seed, spacing, duration, tolerance) -> Scenario:
    """A seeded ISO 8608 random road on a heightfield of ``spacing`` [m], flat where the car starts."""
    from qc_mujoco.standards import iso8608

    v = number("speed", 20.0 if speed is None else speed, "m/s", lo=0, hi=60)
    cls = "C" if road_class is None else road_class.upper() if isinstance(road_class, str) else road_class
    arguments.name("road class", cls, iso8608.ROAD_CLASSES)  # 'c' is class C
    seed_ = 0 if seed is None else arguments.whole("seed", seed, lo=0)
    dx = ISO_ROAD_SPACING_M if spacing is None else number("spacing", spacing, "m", lo=ISO_ROAD_GRID_M,
                                                            hi=ISO_ROAD_SPACING_MAX_M, lo_open=False)
    dur = duration or 10.0
    lead_in = LEAD_S * v + 3.0  # m of flat road: the start position and a wheel radius fit on it
    length = lead_in + ISO_ROAD_TAPER_M + v * dur + 3.0
    if length > 5000:
        raise QcError(f"speed x duration = {v * dur:g} m of road; at most 5000 m")
    try:
        road = iso8608.generate_road(cls, length, dx=ISO_ROAD_GRID_M, seed=seed_, lead_in=lead_in,
                                     taper=ISO_ROAD_TAPER_M)
    except ValueError as exc:
        raise QcError(f"cannot make the ISO 8608 road: {exc}") from None
    x = np.arange(int(road.x[-1] / dx + 1e-9) + 1) * dx  # the 2 cm polyline on the grid (10 cm: every 5th point)
    prof = terrain.sampled(x - lead_in, np.interp(x, road.x, road.z), name=f"ISO 8608 class {cls} road, seed {seed_}")
    opts = {"speed": v, "road_class": cls, "seed": seed_, "spacing": dx}
    return defaults.with_default_setting(Scenario("iso_road", "terrain", dur, opts,
                                                  tolerance or TOLERANCE_TERRAIN, speed=v, profile=prof,
                                                  representation="heightfield"))


def option_flag(keyword: str) -> str:  # 'road_class' -> '--road-class'
    return "--terrain" if keyword == "representation" else "--" + keyword.replace("_", "-")


# make()'s numeric keyword -> its unit, for messages.
OPTION_UNITS = {"speed": "m/s", "depth": "m", "length": "m", "height": "m", "force": "N", "frequency": "Hz",
                "ramp": "m", "road_offset": "m", "spacing": "m"}
OPTIONS = tuple(inspect.signature(make).parameters)[1:]  # api.make_scenario and api.run refuse any other

# The registry: scenario name -> its Builder, in the order scenarios are listed.
BUILDERS = {b.name: b for b in (
    Builder("road_step", ("height",), _road_step),
    Builder("sine", ("height", "frequency"), _sine),
    Builder("chirp", ("height",), _chirp),
    Builder("force_step", ("target", "force"), _force_step),
    Builder("pothole", ("speed", "depth", "length", "ramp", "representation"), _pothole, _check_pothole_wheel),
    Builder("bump", ("speed", "height", "length", "representation"), _bump),
    Builder("iso_road", ("speed", "road_class", "seed", "spacing"), _iso_road),
    road_scenario.BUILDER,
)}
SCENARIOS = {name: b.options for name, b in BUILDERS.items()}  # name -> the options it takes
