"""A sweep's spec file (TOML; README: Sweeps), checked before any work: every name is ``vehicle``,
a scenario option (``duration``, ``tolerance`` included), a ``QuarterCarParams`` field or an engine
setting (ENGINE_SETTINGS); [random] is ``samples``, ``seed`` and ``[random.ranges]`` of name = [lo,
hi], each Latin hypercube sample combined with every grid point. A road file is relative to the
spec's folder. A problem is a one-line QcError naming the key."""

from __future__ import annotations

import math
import os
import tomllib
from dataclasses import dataclass
from pathlib import Path

from linear_ref import QuarterCarParams
from qc_mujoco.fileio import files
from qc_mujoco.grading import ride
from qc_mujoco.sim import engines, model
from qc_mujoco.sim.model import TESTBED
from qc_mujoco.scenario import scenarios
from qc_mujoco.errors import QcError

__all__ = ["SweepSpec", "RandomSection", "parse_spec", "load_spec", "name_kind", "ENGINE_SETTINGS", "PATHS",
           "EXTRAS"]

# Engine settings a sweep can vary (settings.EngineSettings). 'representation' is a scenario
# option where the scenario takes it (pothole, bump), else the engine's terrain geometry.
ENGINE_SETTINGS = ("integrator", "timestep", "solref", "solimp", "tread_mass", "representation", "terrain_dx",
                   "engine", "precision")
SCENARIO_COMMON = ("duration", "tolerance")  # options every scenario takes
TOP_LEVEL = ("scenario", "description", "extras", "grid", "fixed", "random")
RANDOM_KEYS = ("samples", "seed", "ranges")
MAX_RUNS = 1_000_000  # a spec expanding beyond this is a typo, not a study
MAX_SPEC_BYTES = 16_000_000  # a spec file larger than this is not a spec
# Extra metric sets a spec can ask for (extras = ["ride"]), computed on the worker from the graded
# RunResult: ride_a_w [m/s^2], ride_dlc [-], ride_sws_rms and ride_sws_peak [m], and ref_<name>.
EXTRAS = {"ride": ride.columns}

# Options whose values are not real numbers: name -> type.
_TEXT = {"vehicle", "integrator", "representation", "road_class", "target", "road", "engine", "precision"}
PATHS = {"road"}  # text options that name a file: relative to the spec's folder
_INTEGER = {"seed"}
_VECTOR = {"solref": (2,), "solimp": (3, 5)}  # allowed lengths


@dataclass(frozen=True)
class RandomSection:
    """A Latin hypercube of ``samples`` points over ``ranges``, ((name, (lo, hi)), ...) [SI]."""

    samples: int
    seed: int
    ranges: tuple


@dataclass(frozen=True)
class SweepSpec:
    """A parsed, checked sweep spec."""

    scenario: str
    grid: tuple = ()  # ((name, (value, ...)), ...): every combination is a run
    fixed: tuple = ()  # ((name, value), ...)
    random: RandomSection | None = None
    description: str = ""
    extras: tuple = ()  # EXTRAS' names
    source: str = ""  # the TOML text (stored beside the results)
    origin: str = "spec"  # its path, for messages
    base: str = ""  # the folder relative file names are relative to ('' the working one)

    def path(self, name: str) -> str:
        """The file ``name`` made absolute, relative to :attr:`base`."""
        return os.path.abspath(os.path.join(self.base, os.path.expanduser(name)))

    @property
    def axes(self) -> tuple[str, ...]:
        """The grid's names, then the random ranges'."""
        return tuple(n for n, _ in self.grid) + (tuple(n for n, _ in self.random.ranges) if self.random else ())

    @property
    def size(self) -> int:
        return math.prod(len(v) for _, v in self.grid) * (self.random.samples if self.random else 1)


def name_kind(scenario: str, name: str) -> str:
    """'vehicle', 'scenario', 'params' or 'engine' for ``name``; QcError if it is none."""
    kinds = {"vehicle": ("vehicle",), "scenario": (*scenarios.SCENARIOS.get(scenario, ()), *SCENARIO_COMMON),
             "params": QuarterCarParams.field_names(), "engine": ENGINE_SETTINGS}
    for kind, names in kinds.items():
        if name in names:
            return kind
    raise QcError(f"unknown name; available: {', '.join(n for names in kinds.values() for n in names)}")


def load_spec(path: str | Path) -> SweepSpec:
    """Read and check the spec file at ``path`` (a regular file: a FIFO is never waited on)."""
    name = os.fspath(path)
    size = files.input_size(name, what="the sweep spec")
    if size > MAX_SPEC_BYTES:
        raise QcError(f"the sweep spec {name!r} is {size / 1e6:.4g} MB; a spec is at most {MAX_SPEC_BYTES / 1e6:g} MB")
    data = files.read_input(name, what="the sweep spec")
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise QcError(f"the sweep spec {name!r} is not UTF-8 text (byte {exc.start}); TOML files are UTF-8") from None
    return parse_spec(text, origin=name, base=os.path.dirname(os.path.abspath(name)))


def parse_spec(text: str, *, origin: str = "spec", base: str = "") -> SweepSpec:
    """Parse and check a spec's TOML ``text``; errors name ``origin`` and the key."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise QcError(f"{origin}: not valid TOML: {exc}") from None
    try:
        return _parse(data, text, origin, base)
    except QcError as exc:
        raise QcError(f"{origin}: {exc}") from None


def _parse(data: dict, text: str, origin: str, base: str = "") -> SweepSpec:
    _known_keys(data, TOP_LEVEL)
    scenario = data.get("scenario")
    if scenario is None:
        raise QcError(f"scenario: missing; one of: {', '.join(scenarios.SCENARIOS)}")
    if scenario not in scenarios.SCENARIOS:
        raise QcError(f"scenario: unknown scenario {scenario!r}; available: {', '.join(scenarios.SCENARIOS)}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise QcError("description: must be a string")
    extras = data.get("extras", [])
    if not isinstance(extras, list) or not all(isinstance(e, str) and e in EXTRAS for e in extras):
        raise QcError(f"extras: expected a list of names from: {', '.join(EXTRAS)}; got {extras!r}")

    seen: dict[str, str] = {}

    def claim(section: str, name: str) -> None:
        key = f"{section}.{name}"
        try:
            name_kind(scenario, name)
        except QcError as exc:
            raise QcError(f"{key}: {exc}") from None
        if name in seen:
            raise QcError(f"{key}: {name!r} is already set in [{seen[name]}]")
        seen[name] = section

    grid = []
    for name, values in _table(data, "grid").items():
        claim("grid", name)
        key = f"grid.{name}"
        if not isinstance(values, list):
            raise QcError(f"{key}: expected a list of values, got {values!r}")
        if not values:
            raise QcError(f"{key}: empty axis (give at least one value)")
        checked = tuple(_value(key, name, v) for v in values)
        if len(set(checked)) != len(checked):
            raise QcError(f"{key}: repeated value (each combination would run twice)")
        grid.append((name, checked))

    fixed = []
    for name, value in _table(data, "fixed").items():
        claim("fixed", name)
        fixed.append((name, _value(f"fixed.{name}", name, value)))

    random = _random(_table(data, "random"), claim) if "random" in data else None
    spec = SweepSpec(scenario=scenario, grid=tuple(grid), fixed=tuple(fixed), random=random,
                     description=description, extras=tuple(extras), source=text, origin=origin, base=base)
    if spec.size > MAX_RUNS:
        raise QcError(f"grid/random: the spec expands to {spec.size} runs; at most {MAX_RUNS}")
    return spec


def _table(data: dict, key: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise QcError(f"{key}: must be a table ([{key}]), got {value!r}")
    return value


def _known_keys(data: dict, allowed: tuple, prefix: str = "") -> None:
    unknown = next((key for key in data if key not in allowed), None)
    if unknown is not None:
        raise QcError(f"{prefix}{unknown}: unknown key; allowed: {', '.join(allowed)}")


def _random(section: dict, claim) -> RandomSection:
    _known_keys(section, RANDOM_KEYS, "random.")
    samples = section.get("samples")
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
        raise QcError(f"random.samples: must be a positive integer, got {samples!r}")
    seed = section.get("seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise QcError(f"random.seed: must be a non-negative integer, got {seed!r}")
    ranges = section.get("ranges")
    if not isinstance(ranges, dict) or not ranges:
        raise QcError("random.ranges: missing or empty (give name = [lo, hi])")
    out = []
    for name, bounds in ranges.items():
        key = f"random.ranges.{name}"
        claim("random.ranges", name)
        if name in _TEXT or name in _INTEGER or name in _VECTOR:
            raise QcError(f"{key}: ranges apply to real-valued names only; put {name!r} in [grid] or [fixed]")
        if (not isinstance(bounds, list) or len(bounds) != 2
                or not all(_is_real(b) for b in bounds)):
            raise QcError(f"{key}: expected [lo, hi], two finite numbers, got {bounds!r}")
        lo, hi = float(bounds[0]), float(bounds[1])
        if not lo < hi:
            raise QcError(f"{key}: needs lo < hi, got [{lo:g}, {hi:g}]")
        out.append((name, (lo, hi)))
    return RandomSection(samples=samples, seed=seed, ranges=tuple(out))


def _is_real(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _value(key: str, name: str, v):
    """One value of ``name`` in its canonical type (float, int, str or a tuple of floats)."""
    if name in _TEXT:
        if not isinstance(v, str):
            what = "a file name (a string, relative to the spec's folder)" if name in PATHS else "a string"
            raise QcError(f"{key}: expected {what}, got {v!r}")
        if name in PATHS and not v.strip():
            raise QcError(f"{key}: empty file name; give a road file (.csv or .crg)")
        allowed = {"vehicle": model.VEHICLES, "integrator": tuple(model.INTEGRATORS),
                   "engine": tuple(engines.ENGINES), "precision": engines.PRECISIONS}.get(name)
        if allowed is not None and v not in allowed:
            raise QcError(f"{key}: unknown {name} {v!r}; available: {', '.join(allowed)}")
        return v
    if name in _INTEGER:
        if not isinstance(v, int) or isinstance(v, bool):
            raise QcError(f"{key}: expected an integer, got {v!r}")
        return v
    if name in _VECTOR:
        if v == TESTBED:
            return v
        lengths = _VECTOR[name]
        if not isinstance(v, list) or len(v) not in lengths or not all(_is_real(x) for x in v):
            raise QcError(f"{key}: expected {' or '.join(map(str, lengths))} finite numbers or {TESTBED!r}, got {v!r}")
        return tuple(float(x) for x in v)
    if not _is_real(v):
        raise QcError(f"{key}: expected a finite number, got {v!r}")
    return float(v)
