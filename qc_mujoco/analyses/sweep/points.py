"""A spec's runs: the grid's combinations times the Latin hypercube's samples, each a
:class:`RunConfig` checked before any work, its ``run_id`` a hash of its full configuration (a
road file by its bytes' SHA-256: the same road anywhere is the same run). Checked in bulk: each
distinct scenario and parameter set of 10^6 runs is built and checked once (:class:`_Checker`).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
import stat
from dataclasses import dataclass

import numpy as np

from linear_ref import ParameterError
from qc_mujoco.sim import model
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.errors import QcError
from qc_mujoco.sim.stiffness import check_stiffness
from qc_mujoco.analyses.sweep import settings
from qc_mujoco.analyses.sweep.spec import PATHS, SweepSpec, name_kind

__all__ = ["RunConfig", "expand", "resolve", "file_sha256", "PROGRESS_MIN_RUNS"]

DEFAULT_VEHICLE = "ev"  # as `qc-mujoco run`
PROGRESS_MIN_RUNS = 20_000  # a spec this large shows a progress bar while its runs are checked
_PROGRESS_EVERY = 1000  # runs between progress bar updates
_HASH_BLOCK = 1 << 20  # bytes read at a time when hashing a road file


@dataclass(frozen=True, slots=True)  # slots: a spec of 10^6 runs holds 10^6 of these
class RunConfig:
    """One run of a sweep, as plain data (what is sent to a worker).

    Attributes:
      index: position in the spec's expansion (grid order, then sample order).
      run_id: 16 hex digits of the SHA-256 of its full configuration.
      options, params: ((name, value), ...) scenario options, QuarterCarParams overrides [SI].
      engine: the engine settings; axes: ((name, value), ...) every value the spec sets for
        it, in spec order (the row's axis columns); nstep: its steps (its cost).
      road_sha256: the road file's SHA-256 where it drives one (the worker checks it), else ''.
    """

    index: int
    run_id: str
    scenario: str
    vehicle: str
    options: tuple
    params: tuple
    engine: settings.EngineSettings
    axes: tuple
    extras: tuple = ()
    nstep: int = 0
    road_sha256: str = ""


def resolve(config: RunConfig):
    """(QuarterCarParams, Scenario) of ``config``, checked."""
    params = runner.resolve_params(config.vehicle, dict(config.params))
    scenario = scenarios.make(config.scenario, **dict(config.options))
    scenarios.check_wheel(scenario, params.wheel_radius)
    return params, scenario


def file_sha256(path: str) -> str:
    """SHA-256 (hex) of the regular file ``path`` (a FIFO is never waited on); else QcError."""
    from qc_mujoco.fileio import files

    files.input_size(path, what="road file")
    digest = hashlib.sha256()
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
        with os.fdopen(fd, "rb") as f:
            if not stat.S_ISREG(os.fstat(f.fileno()).st_mode):
                raise QcError(f"cannot read road file {path!r}: it is not a regular file; give a regular file")
            while block := f.read(_HASH_BLOCK):
                digest.update(block)
    except OSError as exc:
        raise QcError(f"cannot read road file {path!r}: {exc.strerror or exc}") from None
    return digest.hexdigest()


def expand(spec: SweepSpec, *, progress: bool = False) -> tuple[RunConfig, ...]:
    """Every run of ``spec``, in order, each checked (a QcError naming the run's values; also
    where two runs are the same); a progress bar for PROGRESS_MIN_RUNS runs or more."""
    axes = [[(name, v) for v in values] for name, values in spec.grid]  # (name, value) pairs shared by the runs
    samples = _latin_hypercube(spec)
    checker = _Checker(spec)
    configs, ids = [], {}
    bar = _bar(spec.size) if progress and spec.size >= PROGRESS_MIN_RUNS else None
    try:
        fixed = list(spec.fixed)
        for combo in itertools.product(*axes):
            for sample in samples:
                values = [*combo, *sample, *fixed]
                try:
                    config = checker.config(len(configs), values)
                except QcError as exc:
                    raise QcError(f"{spec.origin}: {exc}") from None
                if config.run_id in ids:
                    raise QcError(f"{spec.origin}: runs {ids[config.run_id]} and {config.index} have the same "
                                  f"configuration ({_describe(values)})")
                ids[config.run_id] = config.index
                configs.append(config)
                if bar is not None and len(configs) % _PROGRESS_EVERY == 0:
                    bar.update(_PROGRESS_EVERY)
        if bar is not None:
            bar.update(len(configs) - bar.n)
    finally:
        if bar is not None:
            bar.close()
    return tuple(configs)


def _bar(total: int):
    from tqdm import tqdm

    return tqdm(total=total, unit="run", desc="checking the spec's runs", smoothing=0.1, dynamic_ncols=True,
                mininterval=0.5)


def _latin_hypercube(spec: SweepSpec) -> list[list]:
    """[(name, value), ...] per sample; one empty sample when the spec has no [random]."""
    if spec.random is None:
        return [[]]
    r = spec.random
    from scipy.stats import qmc  # only for [random]: its import cost 1.4 s of start-up (load 3.5)

    unit = qmc.LatinHypercube(d=len(r.ranges), rng=np.random.default_rng(r.seed)).random(r.samples)
    points = qmc.scale(unit, *np.array([b for _, b in r.ranges]).T)
    return [[(name, float(p[j])) for j, (name, _) in enumerate(r.ranges)] for p in points]


def _describe(values) -> str:
    return ", ".join(f"{n}={v}" for n, v in values)


def _json(value) -> str:
    return json.dumps(value, sort_keys=True, default=str)


class _Checker:
    """Builds and checks the runs of one spec, each distinct scenario, parameter set, wheel
    check and engine setting once. The run_id hashes ``json.dumps(canonical, sort_keys=True,
    default=str)`` of the run's configuration, assembled from the cached JSON of its parts
    (byte for byte the same text: json.dumps joins a dict's sorted items by ', ')."""

    def __init__(self, spec: SweepSpec):
        self.spec = spec
        self.kinds = {name: name_kind(spec.scenario, name) for name in spec.names}
        self.scenarios: dict = {}  # options -> (scenario, {canonical key: json}, road_sha256)
        self.params: dict = {}  # (vehicle, overrides) -> (QuarterCarParams, json of params)
        self.wheels: set = set()  # (options, wheel radius) checked
        self.stiffness: set = set()  # stiffness checks passed
        self.engines: dict = {}  # (EngineSettings, options) -> (json of engine, timestep)
        self.hashes: dict = {}  # road file path -> sha256
        self.extras = _json(list(spec.extras)) if spec.extras else None

    def config(self, index: int, values: list) -> RunConfig:
        given: dict = {"vehicle": {}, "scenario": {}, "params": {}, "engine": {}}  # by name_kind
        for name, value in values:
            given[self.kinds[name]][name] = self.spec.path(value) if name in PATHS else value
        vehicle = given["vehicle"].get("vehicle", DEFAULT_VEHICLE)
        opts, pars = tuple(sorted(given["scenario"].items())), tuple(sorted(given["params"].items()))
        engine_settings = settings.EngineSettings(**given["engine"])
        try:
            scenario, parts, road_sha = self._scenario(opts)
            p, params_json = self._params(vehicle, pars)
            if (opts, p.wheel_radius) not in self.wheels:
                scenarios.check_wheel(scenario, p.wheel_radius)
                self.wheels.add((opts, p.wheel_radius))
            settings.check(engine_settings, scenario, p)
            engine_json, timestep = self._engine(engine_settings, opts, scenario)
            tread = engine_settings.tread_mass
            stiff = (vehicle, pars, engine_settings.integrator, timestep, scenario.kinematic, scenario.duration, tread)
            if stiff not in self.stiffness:  # each distinct spring set and step is checked once
                check_stiffness(p, integrator=engine_settings.integrator or scenario.integrator,
                                timestep=timestep, kinematic=scenario.kinematic, duration=scenario.duration,
                                tread_mass=model.TREAD_MASS if tread in (None, settings.TESTBED) else tread)
                self.stiffness.add(stiff)
        except (QcError, ParameterError) as exc:
            raise QcError(f"run {index} ({_describe(values)}): {exc}") from None
        text = dict(parts, engine=engine_json, params=params_json, vehicle=_json(vehicle))
        if self.extras is not None:  # a run with more columns is another row (kept out of the hash otherwise)
            text["extras"] = self.extras
        canonical = "{" + ", ".join(f'"{k}": {text[k]}' for k in sorted(text)) + "}"  # keys: plain ASCII
        digest = hashlib.sha256(canonical.encode()).hexdigest()[:16]
        nstep = int(round(scenario.duration / timestep))
        return RunConfig(index=index, run_id=digest, scenario=self.spec.scenario, vehicle=vehicle, options=opts,
                         params=pars, engine=engine_settings, axes=tuple(values), extras=tuple(self.spec.extras),
                         nstep=nstep, road_sha256=road_sha)

    def _scenario(self, opts: tuple):
        got = self.scenarios.get(opts)
        if got is None:
            options = dict(opts)
            road_sha = ""
            if "road" in options:
                path = options["road"]
                if path not in self.hashes:
                    self.hashes[path] = file_sha256(path)
                road_sha = self.hashes[path]
            scenario = scenarios.make(self.spec.scenario, **options)
            shown = dict(scenario.options)
            if road_sha:  # the road by its bytes, not where it lies
                shown["road"] = f"sha256:{road_sha}"
            parts = {"scenario": _json(scenario.name), "kind": _json(scenario.kind),
                     "duration": _json(scenario.duration), "tolerance": _json(scenario.tolerance),
                     "options": _json(shown), "representation": _json(scenario.representation)}
            got = self.scenarios[opts] = (scenario, parts, road_sha)
        return got

    def _params(self, vehicle: str, pars: tuple):
        key = (vehicle, pars)
        got = self.params.get(key)
        if got is None:
            p = runner.resolve_params(vehicle, dict(pars))
            got = self.params[key] = (p, _json(p.to_dict()))
        return got

    def _engine(self, s: settings.EngineSettings, opts: tuple, scenario):
        key = (s, opts)
        got = self.engines.get(key)
        if got is None:
            c = settings.canonical(s, scenario)
            got = self.engines[key] = (_json(c), c["timestep"])
        return got
