"""A spec's runs (the grid's combinations times the Latin hypercube's samples), each a :class:`RunConfig`
checked before any work, its ``run_id`` a hash of its configuration (a road file by its SHA-256)."""

from __future__ import annotations

import functools
import hashlib
import itertools
import json
from dataclasses import dataclass

import numpy as np

from linear_ref import ParameterError
from qc_mujoco.fileio import files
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


@dataclass(frozen=True, slots=True)  # slots: a spec of 10^6 runs holds 10^6 of these
class RunConfig:
    """One run of a sweep, as plain data (what is sent to a worker)."""

    index: int  # position in the spec's expansion (grid order, then sample order)
    run_id: str  # 16 hex digits of the SHA-256 of its full configuration
    scenario: str
    vehicle: str
    options: tuple  # ((name, value), ...) scenario options [SI]
    params: tuple  # ((name, value), ...) QuarterCarParams overrides [SI]
    engine: settings.EngineSettings
    axes: tuple  # ((name, value), ...) every value the spec sets for it, in spec order (the row's columns)
    extras: tuple = ()
    nstep: int = 0  # its steps (its cost)
    road_sha256: str = ""  # the road file's SHA-256 where it drives one (the worker checks it)


def resolve(config: RunConfig):
    """(QuarterCarParams, Scenario) of ``config`` (the wheel is checked by runner.prepare)."""
    params = runner.resolve_params(config.vehicle, dict(config.params))
    return params, scenarios.make(config.scenario, **dict(config.options))


def file_sha256(path: str) -> str:
    """SHA-256 (hex) of the regular file ``path`` (a FIFO is never waited on); else QcError."""
    return hashlib.sha256(files.read_input(path, what="road file")).hexdigest()


def expand(spec: SweepSpec, *, progress: bool = False) -> tuple[RunConfig, ...]:
    """Every run of ``spec``, in order, checked (QcError naming the run's values, or two runs alike)."""
    axes = [[(name, v) for v in values] for name, values in spec.grid]  # (name, value) pairs shared by the runs
    samples = [[]]  # [(name, value), ...] per sample of [random]
    if (r := spec.random) is not None:
        from scipy.stats import qmc  # only for [random]: its import cost 1.4 s of start-up (load 3.5)

        unit = qmc.LatinHypercube(d=len(r.ranges), rng=np.random.default_rng(r.seed)).random(r.samples)
        points = qmc.scale(unit, *np.array([b for _, b in r.ranges]).T)
        samples = [[(name, float(p[j])) for j, (name, _) in enumerate(r.ranges)] for p in points]
    from tqdm import tqdm  # shown for PROGRESS_MIN_RUNS runs or more; disabled, it does nothing

    checker, configs, ids = _Checker(spec), [], {}
    with tqdm(total=spec.size, unit="run", desc="checking the spec's runs", smoothing=0.1, dynamic_ncols=True,
              mininterval=0.5, disable=not (progress and spec.size >= PROGRESS_MIN_RUNS)) as bar:
        for combo, sample in itertools.product(itertools.product(*axes), samples):
            values = [*combo, *sample, *spec.fixed]
            try:
                config = checker.config(len(configs), values)
            except QcError as exc:
                raise QcError(f"{spec.origin}: {exc}") from None
            if config.run_id in ids:
                raise QcError(f"{spec.origin}: runs {ids[config.run_id]} and {config.index} have the same "
                              f"configuration ({_describe(values)})")
            ids[config.run_id] = config.index
            configs.append(config)
            if len(configs) % _PROGRESS_EVERY == 0:
                bar.update(_PROGRESS_EVERY)
        bar.update(len(configs) - bar.n)
    return tuple(configs)


def _describe(values) -> str:
    return ", ".join(f"{n}={v}" for n, v in values)


def _json(value) -> str:
    return json.dumps(value, sort_keys=True, default=str)


class _Checker:
    """Builds and checks one spec's runs, each distinct road, scenario, parameter set, wheel, engine
    setting and stiffness check once. The run_id hashes ``json.dumps(canonical, sort_keys=True,
    default=str)``, assembled from its parts' cached JSON (the same text: items joined by ', ')."""

    def __init__(self, spec: SweepSpec):
        self.spec = spec
        self.kinds = {name: name_kind(spec.scenario, name) for name in (*spec.axes, *dict(spec.fixed))}
        self.extras = _json(list(spec.extras)) if spec.extras else None
        self.sha256 = functools.cache(file_sha256)
        self.scenario = functools.cache(self._scenario)  # options -> (scenario, {key: json}, road sha256)
        self.params = functools.cache(self._params)  # (vehicle, overrides) -> (params, json)
        self.wheel = functools.cache(  # (options, wheel radius) -> None, once checked
            lambda opts, radius: scenarios.check_wheel(self.scenario(opts)[0], radius))
        self.engine = functools.cache(self._engine)  # (EngineSettings, options) -> (json, timestep)
        self.stiffness = functools.cache(check_stiffness)

    def config(self, index: int, values: list) -> RunConfig:
        given: dict = {"vehicle": {}, "scenario": {}, "params": {}, "engine": {}}  # by name_kind
        for name, value in values:
            given[self.kinds[name]][name] = self.spec.path(value) if name in PATHS else value
        vehicle = given["vehicle"].get("vehicle", DEFAULT_VEHICLE)
        opts, pars = tuple(sorted(given["scenario"].items())), tuple(sorted(given["params"].items()))
        s = settings.EngineSettings(**given["engine"])
        tread = model.TREAD_MASS if s.tread_mass in (None, settings.TESTBED) else s.tread_mass
        try:
            scenario, parts, road_sha = self.scenario(opts)
            p, params_json = self.params(vehicle, pars)
            self.wheel(opts, p.wheel_radius)
            settings.check(s, scenario, p)
            engine_json, timestep = self.engine(s, opts)
            self.stiffness(p, integrator=s.integrator or scenario.integrator, timestep=timestep,
                           kinematic=scenario.kinematic, duration=scenario.duration,
                           tread_mass=tread)
        except (QcError, ParameterError) as exc:
            raise QcError(f"run {index} ({_describe(values)}): {exc}") from None
        text = dict(parts, engine=engine_json, params=params_json, vehicle=_json(vehicle))
        if self.extras is not None:  # a run with more columns is another row (kept out of the hash otherwise)
            text["extras"] = self.extras
        canonical = "{" + ", ".join(f'"{k}": {text[k]}' for k in sorted(text)) + "}"  # keys: plain ASCII
        return RunConfig(index=index, run_id=hashlib.sha256(canonical.encode()).hexdigest()[:16],
                         scenario=self.spec.scenario, vehicle=vehicle, options=opts, params=pars, engine=s,
                         axes=tuple(values), extras=tuple(self.spec.extras),
                         nstep=int(round(scenario.duration / timestep)), road_sha256=road_sha)

    def _scenario(self, opts: tuple):
        options = dict(opts)
        road_sha = self.sha256(options["road"]) if "road" in options else ""
        scenario = scenarios.make(self.spec.scenario, **options)
        shown = dict(scenario.options)
        if road_sha:  # the road by its bytes, not where it lies
            shown["road"] = f"sha256:{road_sha}"
        parts = {"scenario": _json(scenario.name), "kind": _json(scenario.kind),
                 "duration": _json(scenario.duration), "tolerance": _json(scenario.tolerance),
                 "options": _json(shown), "representation": _json(scenario.representation)}
        return scenario, parts, road_sha

    def _params(self, vehicle: str, pars: tuple):
        p = runner.resolve_params(vehicle, dict(pars))
        return p, _json(p.to_dict())

    def _engine(self, s: settings.EngineSettings, opts: tuple):
        c = settings.canonical(s, self.scenario(opts)[0])
        return _json(c), c["timestep"]
