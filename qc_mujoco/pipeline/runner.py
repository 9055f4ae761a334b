"""One scenario, end to end: build the model, run the engine and the reference on the same input
and time grid, compare. Its :class:`RunResult` (pipeline.result) is plain data."""

from __future__ import annotations

import importlib.metadata
import os
import platform
from collections.abc import Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

import linear_ref
from linear_ref import GRAVITY, PRESETS, QuarterCarParams
from qc_mujoco import arguments
from qc_mujoco.grading import compare
from qc_mujoco.sim import engine as sim_engine, engines, library, model
from qc_mujoco.scenario import scenarios, terrain
from qc_mujoco.sim import twin as kinematic_twin
from qc_mujoco.grading.flights import run_agreement
from qc_mujoco.errors import ParameterError, QcError, UnknownNameError
from qc_mujoco.scenario.base import check_timestep
from qc_mujoco.sim.stiffness import check_stiffness
from qc_mujoco.version import __version__
from qc_mujoco.pipeline.result import RunResult  # noqa: F401 (re-exported)


def resolve_params(vehicle: str, params=None) -> QuarterCarParams:
    """``params``, or the preset with ``params`` (None or a mapping field -> value [SI]) applied."""
    vehicle = arguments.name("vehicle", vehicle, PRESETS)
    if isinstance(params, QuarterCarParams) or params is None:
        return PRESETS[vehicle] if params is None else params
    if not isinstance(params, Mapping):
        raise QcError(f"params must be a QuarterCarParams or a mapping of field -> value, got "
                      f"{type(params).__name__}")
    fields = QuarterCarParams.field_names()
    for name in params:
        if not isinstance(name, str) or name not in fields:
            raise UnknownNameError("parameter", name, fields)
    try:
        return PRESETS[vehicle].replace(**params) if params else PRESETS[vehicle]
    except linear_ref.ParameterError as exc:
        if isinstance(exc, QcError):
            raise
        raise ParameterError(str(exc)) from None


def prepare(vehicle: str, scenario: scenarios.Scenario, *, params: QuarterCarParams | None = None,
            integrator: str | None = None, timestep: float | None = None,
            tread_mass: float | None = None) -> sim_engine.EngineRun:
    """Check the arguments, stiffness, wheel and tyre; compile the model; sample the inputs."""
    if not isinstance(scenario, scenarios.Scenario):
        raise QcError(f"scenario must be a Scenario (see scenarios.make), got {type(scenario).__name__}")
    if not isinstance(params, (QuarterCarParams, type(None))):
        raise QcError(f"params must be a QuarterCarParams, got {type(params).__name__}")
    params = resolve_params(vehicle, params)  # the vehicle's name checked first
    integrator = scenario.integrator if integrator is None else arguments.name("integrator", integrator,
                                                                                model.INTEGRATORS)
    timestep = scenario.timestep if timestep is None else check_timestep(timestep)
    check_stiffness(params, integrator=integrator, timestep=timestep, kinematic=scenario.kinematic,
                    duration=scenario.duration, tread_mass=model.TREAD_MASS if tread_mass is None else tread_mass)
    scenarios.check_wheel(scenario, params.wheel_radius)
    inputs = scenario.inputs(scenario.time_grid(timestep), params.wheel_radius)  # once: check_tyre's too
    scenarios.check_tyre(scenario, params, inputs)
    built = model.build(vehicle, params, terrain=scenario.profile, representation=scenario.representation,
                        kinematic=scenario.kinematic, integrator=integrator, timestep=timestep)
    x0 = model.CARRIAGE_START if scenario.kinematic else scenario.start_x(params.wheel_radius)
    return sim_engine.EngineRun(built, inputs, x0=x0, speed=scenario.speed)


def run(vehicle: str, scenario: scenarios.Scenario, *, params: QuarterCarParams | None = None,
        integrator: str | None = None, timestep: float | None = None, threads: int = 1,
        engine: str = engines.DEFAULT, precision: str | None = None) -> RunResult:
    """``scenario`` in ``engine`` at ``precision`` and its exact reference, compared (threads: <= 2)."""
    threads = arguments.whole("threads", threads, lo=1)  # before any work
    engines.get(engine, precision)
    prepared = prepare(vehicle, scenario, params=params, integrator=integrator, timestep=timestep)
    return execute(vehicle, scenario, prepared, threads=threads, engine=engine, precision=precision)


def execute(vehicle: str, scenario: scenarios.Scenario, prepared: sim_engine.EngineRun, *, threads: int = 1,
            engine: str = engines.DEFAULT, precision: str | None = None) -> RunResult:
    """:func:`run`'s second half; a twin that is not exact is rolled out by the same engine."""
    threads = arguments.whole("threads", threads, lo=1)
    impl, precision = engines.resolve(engine, precision)
    # Given 2 threads, MuJoCo C's rollout (GIL-free) runs on one beside the references (and SciPy's
    # import, the first time) on this one. JAX and Warp keep to their own threads.
    if threads >= 2 and isinstance(impl, engines.MujocoC):
        with ThreadPoolExecutor(1, thread_name_prefix="qc-rollout") as pool:
            rolling = pool.submit(impl.run_batch, [prepared], precision=precision, nthread=1)
            exact = None if scenario.kinematic else kinematic_twin.exact_displacements(prepared)
            refs = references(scenario, prepared)
            results = rolling.result()
        if not scenario.kinematic and exact is None:  # the twin's step is not an exact map: rolled out too
            results += impl.run_batch([kinematic_twin.twin_run(prepared)], precision=precision, nthread=1)
    else:
        exact = None if scenario.kinematic else kinematic_twin.exact_displacements(prepared)
        rolled = not scenario.kinematic and exact is None
        results = impl.run_batch([prepared, kinematic_twin.twin_run(prepared)] if rolled else [prepared],
                                 precision=precision, nthread=min(2, threads))
        refs = None
    twin, source = (results[1].channels, engine) if len(results) > 1 else (exact, "exact")
    return run_prepared(vehicle, scenario, prepared, eng=results[0], twin=twin, twin_source=source,
                        engine=engine, precision=precision, refs=refs)


def single_run_threads() -> int:
    """The threads a run on its own gets (``qc-mujoco run``): a second core for its twin."""
    return min(2, os.cpu_count() or 1)


@dataclass(frozen=True)
class References:
    """What a run is graded against, computed from its inputs alone (so, beside its rollout): the
    linear model's response; over terrain the exact contact reference and the linear response to
    the mid-step road held over each step (the error budget's integration share), else None."""

    linear: linear_ref.Response
    contact: linear_ref.ContactResponse | None
    zoh: linear_ref.Response | None


def references(scenario: scenarios.Scenario, prepared: sim_engine.EngineRun) -> References:
    inputs, params = prepared.inputs, prepared.built.params
    forces = inputs.forces or None
    linear = linear_ref.simulate(params, inputs.t, road=inputs.road, forces=forces, hold=scenario.hold)
    if scenario.kinematic:
        return References(linear, None, None)
    return References(linear, linear_ref.simulate_contact(params, inputs.t, road=inputs.road, forces=forces),
                      linear_ref.simulate(params, inputs.t, road=kinematic_twin.mid_step_road(prepared), hold="zoh"))


def run_prepared(vehicle: str, scenario: scenarios.Scenario, prepared: sim_engine.EngineRun, *,
                 eng: sim_engine.EngineResult, twin: dict | None = None, twin_source: str | None = None,
                 engine: str = engines.DEFAULT, precision: str | None = None,
                 refs: References | None = None) -> RunResult:
    """Grade ``eng`` of ``prepared``; ``twin`` (by ``twin_source``): its twin's displacements, or None;
    ``refs``: its :func:`references` (None: computed here)."""
    twin_source = twin_source or engine
    built, inputs = prepared.built, prepared.inputs
    params, integrator, timestep, t = built.params, built.integrator, built.timestep, inputs.t
    load = params.static_tyre_load
    refs = references(scenario, prepared) if refs is None else refs
    linear = refs.linear

    if scenario.kinematic:
        # MuJoCo's tyre spring is bilateral on the kinematic road: the linear model is exact.
        reference, flights, gap, features, budget = linear, None, np.zeros_like(t), (), {}
        contact = compare.contact_diagnostics(t, in_contact=None, contact_force=None, gap=None,
                                              reference_tyre_force=linear["tyre_force"], static_load=load)
    else:
        reference = refs.contact  # the exact reference on the same enveloped road: its massless tyre can leave it
        # The engine's tyre is airborne where its massless-tyre equivalent is above the road.
        gap = massless_gap(params, eng, terrain.road_input(scenario.profile, eng.carriage_x, params.wheel_radius))
        on_road, gap = gap <= 0.0, np.maximum(gap, 0.0)
        contact = compare.contact_diagnostics(t, in_contact=on_road, contact_force=eng.contact_force,
                                              gap=gap, reference_tyre_force=linear["tyre_force"], static_load=load,
                                              reference_flies=bool(reference.flights))
        flights = run_agreement(t, gap, reference)  # grading.flights: the one rule (gap-rate term included)
        features = _feature_times(scenario, inputs)
        if twin is None:
            twin, twin_source = kinematic_twin.exact_displacements(prepared), "exact"
            if twin is None:
                twin_run = kinematic_twin.twin_run(prepared)
                twin, twin_source = sim_engine.run_batch([twin_run], nthread=1)[0].channels, "mujoco"
        # The error split by cause (compare.ErrorShare), from the kinematic twin.
        budget = compare.error_budget(eng.channels, twin, reference,
                                      {n: np.asarray(refs.zoh[n]) for n in compare.DISPLACEMENTS}, linear)
    linear_check = compare.linear_model_check(t, linear, None if scenario.kinematic else reference,
                                              static_load=load, tolerance=scenario.tolerance)
    comparison = compare.compare(
        t, eng.channels, reference, contact, tolerance=scenario.tolerance,
        context={"kinematic": scenario.kinematic, "integrator": integrator, "timestep": timestep,
                 "feature_times": features}, budget=budget, flights=flights, linear_model=linear_check,
        reference_model="linear" if scenario.kinematic else "contact")
    return RunResult(vehicle=vehicle, scenario=scenario, params=params, integrator=integrator, timestep=float(timestep),
                     t=t, road=inputs.road, x=inputs.x, engine=eng, reference=reference, gap=gap,
                     comparison=comparison, linear=linear,
                     provenance={**provenance(vehicle, built), **engines.provenance(engine, precision),
                                 **({} if scenario.kinematic else {"error_budget_twin": twin_source})})


def massless_gap(params: QuarterCarParams, eng: sim_engine.EngineResult, surface: np.ndarray) -> np.ndarray:
    """(N,) height [m] of the unloaded tyre's bottom, from the wheel, above the road ``surface`` (N,):
    the tread rings after lift-off (~178 Hz, 1-3 mm); from the wheel it agrees with the reference."""
    static = (params.total_mass - model.TREAD_MASS) * GRAVITY / params.k_tyre
    return eng.tread_height - surface - (static - eng.channels["tyre_defl"])  # less the spring's compression


MAX_FEATURES = 50  # a profile with more corners than this is a rough road, not a few edges


def _feature_times(scenario: scenarios.Scenario, inputs: scenarios.Inputs) -> tuple:
    """Times the wheel centre passes a terrain corner (none on rough roads), at the road's distances."""
    shift = float(scenario.options.get("road_start", 0.0)) if scenario.name == "road" else 0.0
    inner = terrain.corners(scenario.profile)[0][1:-1]
    if inner.size > MAX_FEATURES:
        return ()
    return tuple((float(inputs.t[k]), f"the wheel centre passing the edge at x = {xc + shift:.3f} m")
                 for xc, k in zip(inner, np.searchsorted(inputs.x, inner)) if 0 < k < inputs.x.size)


def provenance(vehicle: str, built: model.BuiltModel | None = None) -> dict:
    """Versions, the shipped model file and, for a run, the hash of the model simulated."""
    out = {"qc_mujoco": __version__, "mujoco": library.version(),
           "rerun_sdk": importlib.metadata.version("rerun-sdk"), "numpy": np.__version__,
           "python": platform.python_version(), "model_file": str(model.model_path(vehicle).name),
           "model_file_sha256": model.model_hash(vehicle), "gravity": GRAVITY}
    if built is not None:  # the compiled model simulated: --set m_wheel=60 hashes differently
        out["model_sha256"] = built.model_hash
        out["model_sha256_of"] = "the compiled model simulated (MJB bytes)"
    return out
