"""A spec's runs: the grid's combinations times the Latin hypercube's samples, each one a
:class:`RunConfig` checked (scenario, parameters, engine settings) before any work, with a
``run_id`` that hashes its full configuration.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from linear_ref import ParameterError
from qc_mujoco import runner, scenarios
from qc_mujoco.errors import QcError
from qc_mujoco.sweep import settings
from qc_mujoco.sweep.spec import SweepSpec, name_kind

__all__ = ["RunConfig", "expand", "resolve"]

DEFAULT_VEHICLE = "ev"  # as `qc-mujoco run`


@dataclass(frozen=True)
class RunConfig:
    """One run of a sweep, as plain data (what is sent to a worker).

    Attributes:
      index: position in the spec's expansion (grid order, then sample order).
      run_id: 16 hex digits of the SHA-256 of the run's full configuration (scenario with
        its defaults filled in, every parameter, integrator, timestep and contact).
      scenario: scenario name.
      vehicle: 'ice' or 'ev'.
      options: ((name, value), ...) scenario options given by the spec.
      params: ((name, value), ...) QuarterCarParams overrides given by the spec [SI].
      engine: the engine settings (integrator, timestep, contact).
      axes: ((name, value), ...) every value the spec sets for this run, in spec order
        (vectors as tuples): the row's axis columns.
      extras: names of extra metric sets to compute (sweep.extras).
      nstep: MuJoCo steps of the run (its cost, for chunking).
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


def resolve(config: RunConfig):
    """(QuarterCarParams, Scenario) of ``config``, checked."""
    params = runner.resolve_params(config.vehicle, dict(config.params))
    scenario = scenarios.make(config.scenario, **dict(config.options))
    scenarios.check_wheel(scenario, params.wheel_radius)
    return params, scenario


def expand(spec: SweepSpec) -> tuple[RunConfig, ...]:
    """Every run of ``spec``, in order, each checked; a problem with a run is a one-line
    QcError naming the run's values. Raises QcError if two runs are the same."""
    names = [n for n, _ in spec.grid]
    combos = list(itertools.product(*(v for _, v in spec.grid))) or [()]
    samples = _latin_hypercube(spec)
    configs, ids = [], {}
    for combo in combos:
        for sample in samples:
            values = list(zip(names, combo)) + list(sample) + list(spec.fixed)
            try:
                config = _config(spec.scenario, len(configs), values, spec.extras)
            except QcError as exc:
                raise QcError(f"{spec.origin}: {exc}") from None
            if config.run_id in ids:
                raise QcError(f"{spec.origin}: runs {ids[config.run_id]} and {config.index} have the same configuration "
                              f"({_describe(values)})")
            ids[config.run_id] = config.index
            configs.append(config)
    return tuple(configs)


def _latin_hypercube(spec: SweepSpec) -> list[list]:
    """[(name, value), ...] per sample; one empty sample when the spec has no [random]."""
    if spec.random is None:
        return [[]]
    r = spec.random
    unit = qmc.LatinHypercube(d=len(r.ranges), rng=np.random.default_rng(r.seed)).random(r.samples)
    lo = np.array([b[0] for _, b in r.ranges])
    hi = np.array([b[1] for _, b in r.ranges])
    points = qmc.scale(unit, lo, hi)
    return [[(name, float(p[j])) for j, (name, _) in enumerate(r.ranges)] for p in points]


def _describe(values) -> str:
    return ", ".join(f"{n}={v}" for n, v in values)


def _config(scenario_name: str, index: int, values: list, extras: tuple = ()) -> RunConfig:
    vehicle, options, params, eng = DEFAULT_VEHICLE, {}, {}, {}
    for name, value in values:
        kind = name_kind(scenario_name, name)
        if kind == "vehicle":
            vehicle = value
        elif kind == "scenario":
            options[name] = value
        elif kind == "params":
            params[name] = value
        else:
            eng[name] = value
    engine_settings = settings.EngineSettings(**eng)
    config = RunConfig(index=index, run_id="", scenario=scenario_name, vehicle=vehicle,
                       options=tuple(sorted(options.items())), params=tuple(sorted(params.items())),
                       engine=engine_settings, axes=tuple(values))
    try:
        p, scenario = resolve(config)
        settings.check(engine_settings, scenario, p)
    except (QcError, ParameterError) as exc:
        raise QcError(f"run {index} ({_describe(values)}): {exc}") from None
    canonical = {
        "scenario": scenario.name, "kind": scenario.kind, "duration": scenario.duration,
        "tolerance": scenario.tolerance, "options": scenario.options, "representation": scenario.representation,
        "vehicle": vehicle, "params": p.to_dict(), "engine": settings.canonical(engine_settings, scenario),
    }
    if extras:  # a run with more columns is another row (kept out of the hash otherwise: old ids stay)
        canonical["extras"] = list(extras)
    digest = hashlib.sha256(json.dumps(canonical, sort_keys=True, default=str).encode()).hexdigest()[:16]
    nstep = int(round(scenario.duration / canonical["engine"]["timestep"]))
    return RunConfig(index=index, run_id=digest, scenario=scenario_name, vehicle=vehicle, options=config.options,
                     params=config.params, engine=engine_settings, axes=config.axes, extras=tuple(extras), nstep=nstep)
