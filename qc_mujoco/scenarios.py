"""Scenario definitions: what drives the quarter car, on which time grid, and how close
engine and reference must agree.

A :class:`Scenario` is plain data; :func:`make` builds one by name from keyword options,
checking every value; :meth:`Scenario.inputs` samples its inputs on a time grid for a given
wheel radius. Three kinds:

- kinematic road (``road_step``, ``sine``, ``chirp``): the road is moved under the tyre
  spring (a mocap body, held constant over each step), with no contact, so any difference
  from the reference is integration error alone;
- force steps (``force_step``) on the seat, body or wheel, on a kinematic flat road;
- terrain (``pothole``, ``bump``, ``iso_road``, ``road``): the tread drives over MuJoCo
  geometry at a held forward speed; the reference receives the rolling-wheel road input of
  the same geometry. ``road`` reads a measured profile from a CSV or OpenCRG file
  (qc_mujoco.roadfile).

Inputs the comparison cannot grade are refused before any work: :func:`check_wheel`
(the wheel's geometry), :func:`check_tyre` (the tyre compressed through its radius) and
the signal floors below.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field

import numpy as np

from qc_mujoco import arguments, terrain
from qc_mujoco.errors import QcError, UnknownNameError

TARGETS = ("seat", "body", "wheel")

# NRMSE tolerances per kind of scenario (verdict 'pass' when every displacement is within).
# Kinematic and force runs measure integration error alone: 1% of the response's range is a
# loose engineering bound that a sound integrator at a sensible step meets by orders of
# magnitude. Terrain runs add contact and the sampled road: the 2% bound.
TOLERANCE_KINEMATIC = 0.01
TOLERANCE_TERRAIN = 0.02

SETTLE_S = 3.0  # s after a terrain feature is passed: the slowest mode (~2 Hz, zeta ~0.3) has decayed e^-11
LEAD_S = 0.5  # s of flat road before the wheel reaches a terrain feature
MAX_DURATION_S = 600.0
MAX_STEPS = 10_000_000  # ~1 GB of state history; 10 s at 1 MHz
# The default step of the pothole and the bump, chosen against the exact contact reference
# (linear_ref.simulate_contact) over the map of ICE and EV, 0.5-10 m/s, depths 0.01-0.1 m,
# lengths 0.3-1.0 m (90 runs, sharp edges), and bumps of 0.04 and 0.08 m at 0.5-10 m/s:
#   1 ms:    worst displacement NRMSE 7.7% (pothole) and 17% (bump), 34 of 90 potholes fail;
#   0.5 ms:  worst 1.9%, 2 of 90 fail on flight times;
#   0.25 ms: worst 0.39% (pothole) and 0.59% (bump), none fails, no flight missed.
# Over a sharp edge the stiff contact lets go inside RK4's stages and the light tread falls
# under the tyre's preload for a step (~g_eff dt^2 / 2): the error is second order in dt.
# Measured by benchmarks/default_timesteps.py; it costs 4x the steps of 1 ms.
EDGE_TIMESTEP = 2.5e-4
ISO_ROAD_TAPER_M = 5.0  # m over which an iso_road's roughness fades in after its flat lead-in
# The smallest inputs graded. MuJoCo works with site positions of the order of 1 m and
# forces of the order of the static loads (~3e3 N), whose round-off is ~2e-16 m and
# ~7e-13 N; NRMSE of a smaller signal measures that round-off (--height 1e-300 gave
# 3e285%). At 1 um and 1 mN the round-off is below 1e-9 of the signal, seven orders under
# the tightest tolerance (1%), and no physical road or load of interest is smaller.
SIGNAL_FLOOR_M = 1e-6
SIGNAL_FLOOR_N = 1e-3
# A contact normal further than this from vertical is a wall the tread cannot climb: the
# angle at which a sharp pothole edge half a wheel radius deep meets the wheel (cos = 1/2),
# the limit check_wheel sets for pothole depths, applied to any road as the slope of the
# wheel centre's path.
MAX_CONTACT_ANGLE_DEG = 60.0
ROAD_DEFAULT_SPEED = 20.0  # m/s, as iso_road: measured roads are driven at road speeds
RADIUS_MAX = 0.5  # m, the largest wheel radius the road extents allow for (as _road_extent)


@dataclass(frozen=True)
class Scenario:
    """One scenario, fully specified (defaults filled in).

    Attributes:
      name: scenario name (one of SCENARIOS).
      kind: 'kinematic', 'force' or 'terrain'.
      duration: simulated time [s].
      options: the scenario's own settings, by name, in SI units (for reports).
      tolerance: NRMSE bound on every displacement for a 'pass'.
      speed: forward speed [m/s] (0 unless terrain).
      profile: the terrain (terrain scenarios only).
      representation: 'boxes' or 'heightfield' (terrain scenarios only).
      feature_start: x where the terrain feature begins [m] (terrain scenarios only).
      timestep: the MuJoCo timestep runs use unless told otherwise [s].
    """

    name: str
    kind: str
    duration: float
    options: dict = field(default_factory=dict)
    tolerance: float = TOLERANCE_KINEMATIC
    speed: float = 0.0
    profile: terrain.Profile | None = None
    representation: str = "boxes"
    feature_start: float = 0.0
    timestep: float = 1e-3  # s, the default MuJoCo step for this scenario (see make)

    @property
    def kinematic(self) -> bool:
        """True when the MuJoCo model uses the kinematic road (no tread, no contact)."""
        return self.kind != "terrain"

    @property
    def hold(self) -> str:
        """How the road input is held between samples, on both sides of the comparison:
        the mocap road is constant over each step ('zoh'); the terrain is continuous
        geometry, sampled finely enough to be linear between samples ('foh')."""
        return "foh" if self.kind == "terrain" else "zoh"

    def steps(self, timestep: float) -> int:
        """N = round(duration / timestep), checked: a timestep that is a real number (not
        bool, not str: qc_mujoco.arguments), finite, in (0, 0.1] s (as the model's own
        check) and 2 <= N <= MAX_STEPS."""
        timestep = arguments.real("timestep", timestep, "s")
        if not (math.isfinite(timestep) and 0 < timestep <= 0.1):
            raise QcError(f"timestep must be a finite number in (0, 0.1] s, got {timestep}")
        n = int(round(self.duration / timestep))
        if n < 2:
            raise QcError(f"duration {self.duration} s is shorter than two timesteps of {timestep} s")
        if n > MAX_STEPS:
            raise QcError(f"duration / timestep = {self.duration:g} / {timestep:g} = {n:.3g} steps; at most "
                          f"{MAX_STEPS:.0e}: use a larger --timestep or a shorter --duration")
        return n

    def time_grid(self, timestep: float) -> np.ndarray:
        """Uniform grid 0, dt, ..., N dt with N = round(duration / dt) (N + 1,) [s]."""
        return np.arange(self.steps(timestep) + 1) * timestep

    def start_x(self, radius: float) -> float:
        """Where the tread centre starts [m]: LEAD_S before the feature, and at least a
        wheel radius plus 0.1 m before it so that it starts on the flat road."""
        return self.feature_start - max(LEAD_S * self.speed, radius + 0.1)

    def inputs(self, t: np.ndarray, radius: float) -> "Inputs":
        """The scenario's inputs sampled on ``t`` for a wheel of ``radius`` [m]."""
        n = t.size
        road = np.zeros(n)
        forces = {}
        x = np.full(n, np.nan)
        o = self.options
        if self.name == "road_step":
            road[:] = o["height"]  # the step is already there at t = 0 (zero-order hold)
        elif self.name == "sine":
            road = o["amplitude"] * np.sin(2 * np.pi * o["frequency"] * t)
        elif self.name == "chirp":
            from scipy.signal import chirp  # scipy.signal takes ~0.5 s to import: only when needed

            road = o["amplitude"] * chirp(t, f0=o["f_start"], t1=t[-1], f1=o["f_end"], method="logarithmic", phi=-90)
        elif self.name == "force_step":
            forces = {o["target"]: np.full(n, o["force"])}
        elif self.kind == "terrain":
            x = self.start_x(radius) + self.speed * t
            road = terrain.road_input(self.profile, x, radius)
        return Inputs(t=t, road=road, forces=forces, x=x)


def check_wheel(scenario: Scenario, radius: float) -> None:
    """Refuse inputs the quarter car's geometry cannot take with a wheel of ``radius`` [m]:
    a kinematic road moving more than half the radius (the tyre spring, as long as the
    radius, would approach turning over), a pothole deeper than half the radius (its
    far edge is a wall the tread meets with an almost horizontal contact force, and cannot
    climb), and for a road file the same wall anywhere on it and a profile too short for
    the run."""
    o, limit = scenario.options, 0.5 * radius
    for key in ("height", "amplitude"):
        if scenario.kind == "kinematic" and key in o and abs(o[key]) > limit:
            raise QcError(f"{'height' if key == 'height' else 'height (amplitude)'} must be at most half the wheel "
                          f"radius, {limit:g} m for wheel_radius {radius:g} m, got {o[key]:g}")
    if scenario.name == "pothole" and o["depth"] > limit:
        raise QcError(f"depth must be at most half the wheel radius, {limit:g} m for wheel_radius {radius:g} m, "
                      f"got {o['depth']:g}: a deeper edge is a wall the tread cannot climb")
    if scenario.name == "road":
        from qc_mujoco import road_scenario

        road_scenario.check_wheel(scenario, radius)


def check_tyre(scenario: Scenario, params, *, timestep: float | None = None) -> None:
    """Refuse a run whose tyre the reference predicts compressed through the wheel's
    geometry: its total compression (static + the input's) beyond the wheel radius puts the
    rim on the road, and the tyre tendon's length, which is what is left of the radius,
    towards zero, where its force turns round (``--target wheel --force=-4e4`` reported a
    276% "integration error" there). The linear reference of the same inputs gives the
    compression exactly; it costs one reference run, ``timestep`` [s] the run's."""
    import linear_ref

    dt = scenario.timestep if timestep is None else timestep
    t = scenario.time_grid(dt)
    inputs = scenario.inputs(t, params.wheel_radius)
    ref = linear_ref.simulate(params, t, road=inputs.road, forces=inputs.forces or None, hold=scenario.hold)
    extra = -np.asarray(ref["tyre_defl"])  # tyre_defl = wheel - road: compression beyond the static one [m]
    k = int(np.argmax(extra))
    static = params.static_deflections["tyre"]
    if static + extra[k] >= params.wheel_radius:
        raise QcError(
            f"the tyre would be compressed by {static + extra[k]:.3g} m at t = {t[k]:.3g} s (static {static:.3g} m "
            f"+ {extra[k]:.3g} m), beyond the wheel radius {params.wheel_radius:g} m: the rim would be on the road "
            f"and the tyre spring turned inside out; use a smaller force or road height")


@dataclass(frozen=True)
class Inputs:
    """Sampled inputs: time (N,) [s], road displacement (N,) [m], forces {target: (N,) [N]},
    nominal tread-centre position along the road (N,) [m] (nan without terrain)."""

    t: np.ndarray
    road: np.ndarray
    forces: dict
    x: np.ndarray


def _num(name: str, value, unit: str, *, lo: float | None = None, hi: float | None = None,
         nonzero: bool = False, lo_open: bool = True, floor: float | None = None) -> float:
    """``value`` as a float: a real number (qc_mujoco.arguments: not bool, not str), finite,
    in the range given, or a QcError naming ``name``, the range and ``unit``."""
    value = arguments.real(name, value, unit)
    bad = not math.isfinite(value) or (nonzero and value == 0.0)
    if lo is not None:
        bad |= value <= lo if lo_open else value < lo
    if hi is not None:
        bad |= value > hi
    if bad:
        lo_s = "" if lo is None else (f"> {lo:g}" if lo_open else f">= {lo:g}")
        hi_s = "" if hi is None else f"<= {hi:g}"
        allowed = " and ".join(s for s in (lo_s, hi_s, "non-zero" if nonzero else "") if s) or "finite"
        raise QcError(f"{name} must be a finite number {allowed} {unit}, got {value:g}")
    if floor is not None and abs(value) < floor:
        raise QcError(f"{name} must be at least {floor:g} {unit} in magnitude, got {value:g}: below that the "
                      f"error measured is round-off over round-off")
    return value


# make()'s options by the kind of value they take (qc_mujoco.arguments); the rest are numbers.
NAME_OPTIONS = ("target", "representation", "road_class")
WHOLE_OPTIONS = ("seed",)
PATH_OPTIONS = ("road",)


def _check_types(given: dict) -> None:
    """QcError for the first given option whose value is not of its kind: a number where a
    number is taken (the ranges are checked where each is used)."""
    for key, value in given.items():
        if value is None or key in NAME_OPTIONS or key in WHOLE_OPTIONS:
            continue  # names are checked against their lists, seed with its range, below
        if key in PATH_OPTIONS:
            arguments.path(key, value)
        else:
            arguments.real(key, value, OPTION_UNITS.get(key, ""))


def _road_extent(start: float, end: float, speed: float, duration: float, radius_max: float = 0.5):
    """Road from well before the start to well past where the wheel gets to."""
    return start - 2.0 - radius_max, max(end, start + speed * duration) + 2.0 + radius_max


def make(name: str, *, speed: float | None = None, depth: float | None = None, length: float | None = None,
         height: float | None = None, target: str | None = None, force: float | None = None,
         frequency: float | None = None, duration: float | None = None, ramp: float | None = None,
         tolerance: float | None = None, representation: str | None = None, road_class: str | None = None,
         seed: int | None = None, road: str | None = None, road_offset: float | None = None) -> Scenario:
    """Build scenario ``name`` with its defaults; options that do not apply must be None.

    Every value is checked by one rule (qc_mujoco.arguments): numbers are real numbers
    (int, float, numpy reals; never bool or str), ``seed`` a whole number, ``target``,
    ``representation`` and ``road_class`` names (str), ``road`` a path; a bad one is a
    QcError naming the option and what it allows."""
    name = arguments.name("scenario", name, SCENARIOS)
    given = dict(speed=speed, depth=depth, length=length, height=height, target=target, force=force,
                 frequency=frequency, ramp=ramp, representation=representation, road_class=road_class, seed=seed,
                 road=road, road_offset=road_offset)
    allowed = SCENARIOS[name]
    unused = [k for k, v in given.items() if v is not None and k not in allowed]
    if unused:
        raise QcError(f"option(s) {', '.join(option_flag(u) for u in unused)} do not apply to scenario {name!r} "
                      f"(it takes: {', '.join(option_flag(a) for a in allowed) or 'none of them'})")
    _check_types(given)
    if duration is not None:
        duration = _num("duration", duration, "s", lo=0, hi=MAX_DURATION_S)
    tol = None if tolerance is None else _num("tolerance", tolerance, "", lo=0, hi=1)

    if name == "road_step":
        h = _num("height", 0.1 if height is None else height, "m", lo=-1, hi=1, nonzero=True, floor=SIGNAL_FLOOR_M)
        return Scenario(name, "kinematic", duration or 3.0, {"height": h}, tol or TOLERANCE_KINEMATIC)
    if name == "sine":
        a = _num("height (amplitude)", 0.02 if height is None else height, "m", lo=0, hi=1, floor=SIGNAL_FLOOR_M)
        f = _num("frequency", 1.5 if frequency is None else frequency, "Hz", lo=0, hi=200)
        return Scenario(name, "kinematic", duration or 5.0, {"amplitude": a, "frequency": f}, tol or TOLERANCE_KINEMATIC)
    if name == "chirp":
        a = _num("height (amplitude)", 0.01 if height is None else height, "m", lo=0, hi=1, floor=SIGNAL_FLOOR_M)
        return Scenario(name, "kinematic", duration or 20.0, {"amplitude": a, "f_start": 0.5, "f_end": 20.0},
                        tol or TOLERANCE_KINEMATIC)
    if name == "force_step":
        tgt = "body" if target is None else arguments.name("target", target, TARGETS)
        f = _num("force", -1000.0 if force is None else force, "N", lo=-1e6, hi=1e6, nonzero=True,
                 floor=SIGNAL_FLOOR_N)
        return Scenario(name, "force", duration or 3.0, {"target": tgt, "force": f}, tol or TOLERANCE_KINEMATIC)

    if name == "iso_road":
        return _iso_road(speed, road_class, seed, duration, tol)
    if representation is not None:
        arguments.name("terrain", representation, REPRESENTATIONS)
    if name == "road":
        from qc_mujoco import road_scenario

        return road_scenario.make(road, offset=road_offset, speed=speed, duration=duration, tolerance=tol,
                                  representation=representation)
    v = _num("speed", 0.5 if speed is None else speed, "m/s", lo=0, hi=60)
    rep = representation or ("boxes" if name == "pothole" else "heightfield")
    if name == "pothole":
        d = _num("depth", 0.1 if depth is None else depth, "m", lo=0, hi=0.5, floor=SIGNAL_FLOOR_M)
        length_ = _num("length", 0.6 if length is None else length, "m", lo=0, hi=20)
        r = _num("ramp", 0.0 if ramp is None else ramp, "m", lo=0, hi=length_ / 2, lo_open=False)
        feature = length_
        opts = {"speed": v, "depth": d, "length": length_, "ramp": r}
    else:  # bump
        h = _num("height", 0.08 if height is None else height, "m", lo=0, hi=0.5, floor=SIGNAL_FLOOR_M)
        length_ = _num("length", 3.7 if length is None else length, "m", lo=0, hi=50)
        feature = length_
        opts = {"speed": v, "height": h, "length": length_}
    dur = duration or (LEAD_S + max(1.0, (feature + 1.0) / v) + SETTLE_S)
    if v * dur > 5000:
        raise QcError(f"speed x duration = {v * dur:g} m of road; at most 5000 m")
    x_min, x_max = _road_extent(-max(LEAD_S * v, 0.6), feature, v, dur)
    if name == "pothole":
        prof = terrain.pothole(depth=d, length=length_, ramp=r, x_min=x_min, x_max=x_max)
    else:
        prof = terrain.bump(height=h, length=length_, x_min=x_min, x_max=x_max, uniform=(rep == "heightfield"))
    return Scenario(name, "terrain", dur, opts, tol or TOLERANCE_TERRAIN, speed=v, profile=prof,
                    representation=rep, timestep=EDGE_TIMESTEP)


def _iso_road(speed, road_class, seed, duration, tol) -> Scenario:
    """A seeded ISO 8608 random road on a 1 cm heightfield, flat where the car starts."""
    from qc_mujoco.standards import iso8608

    v = _num("speed", 20.0 if speed is None else speed, "m/s", lo=0, hi=60)
    if road_class is not None and not isinstance(road_class, str):
        raise UnknownNameError("road class", road_class, iso8608.ROAD_CLASSES)
    cls = "C" if road_class is None else road_class.upper()  # 'c' is class C
    if cls not in iso8608.ROAD_CLASSES:
        raise UnknownNameError("road class", cls, iso8608.ROAD_CLASSES)
    seed_ = 0 if seed is None else arguments.whole("seed", seed, lo=0)
    dur = duration or 10.0
    lead_in = LEAD_S * v + 3.0  # m of flat road: the start position and a wheel radius fit on it
    taper = ISO_ROAD_TAPER_M
    length = lead_in + taper + v * dur + 3.0
    if length > 5000:
        raise QcError(f"speed x duration = {v * dur:g} m of road; at most 5000 m")
    # 2 cm grid: 17 points on the shortest ISO wavelength (0.35 m), and a 0.3 m wheel
    # bridges everything shorter; a finer grid costs more per step for no change.
    try:
        road = iso8608.generate_road(cls, length, dx=0.02, seed=seed_, lead_in=lead_in, taper=taper)
    except ValueError as exc:
        raise QcError(f"cannot make the ISO 8608 road: {exc}") from None
    prof = terrain.sampled(road.x - lead_in, road.z, name=f"ISO 8608 class {cls} road, seed {seed_}")
    # 0.2 ms: at highway speed the wheel meets a corner of the polyline road every step, and
    # each time the stiff contact lets go for a step the light tread falls a0 dt^2 / 2 under
    # the tyre's preload (a0 ~ 3e4 m/s^2): 15 mm at 1 ms, 0.6 mm at 0.2 ms. Measured on
    # classes A-D at 20-30 m/s: displacement NRMSE 5-76% at 1 ms, 0.3-1.6% at 0.2 ms.
    return Scenario("iso_road", "terrain", dur, {"speed": v, "road_class": cls, "seed": seed_},
                    tol or TOLERANCE_TERRAIN, speed=v, profile=prof, representation="heightfield", timestep=2e-4)


REPRESENTATIONS = ("boxes", "heightfield")
# make()'s keyword -> the command line's option, where they differ; messages name the option.
OPTION_FLAGS = {"representation": "--terrain"}


def option_flag(keyword: str) -> str:
    """The command-line option for make()'s ``keyword`` ('road_class' -> '--road-class')."""
    return OPTION_FLAGS.get(keyword, "--" + keyword.replace("_", "-"))


# make()'s numeric keyword -> its unit, for messages.
OPTION_UNITS = {"speed": "m/s", "depth": "m", "length": "m", "height": "m", "force": "N", "frequency": "Hz",
                "ramp": "m", "road_offset": "m"}
# Every keyword of make(), in its order (api.make_scenario and api.run refuse any other).
OPTIONS = tuple(inspect.signature(make).parameters)[1:]

# Scenario name -> the options it takes.
SCENARIOS = {
    "road_step": ("height",),
    "sine": ("height", "frequency"),
    "chirp": ("height",),
    "force_step": ("target", "force"),
    "pothole": ("speed", "depth", "length", "ramp", "representation"),
    "bump": ("speed", "height", "length", "representation"),
    "iso_road": ("speed", "road_class", "seed"),
    "road": ("road", "road_offset", "speed", "representation"),
}
