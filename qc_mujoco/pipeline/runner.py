"""One scenario, end to end: build the model, run the engine and the reference on the same
input and time grid, compare. Returns a :class:`RunResult`, the plain data object that the
command line prints (qc_mujoco.fileio.summary), the Rerun logger records (qc_mujoco.recording) and
the reports aggregate; this module imports none of them (qc.run's RunResult, in
qc_mujoco.api, adds the methods that call them).
"""

from __future__ import annotations

import importlib.metadata
import os
import platform
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

import linear_ref
from linear_ref import GRAVITY, PRESETS, QuarterCarParams
from qc_mujoco import arguments
from qc_mujoco.grading import compare
from qc_mujoco.sim import engine, library, model
from qc_mujoco.scenario import scenarios, terrain
from qc_mujoco.sim import twin as kinematic_twin
from qc_mujoco.grading.flights import run_agreement
from qc_mujoco.errors import ParameterError, QcError, UnknownNameError
from qc_mujoco.scenario.base import check_timestep
from qc_mujoco.sim.stiffness import check_stiffness
from qc_mujoco.version import __version__



@dataclass(frozen=True)
class RunResult:
    """Everything about one run (plain data: qc_mujoco.fileio.summary renders it, qc_mujoco.recording
    records it).

    Attributes:
      vehicle, scenario (Scenario), params (QuarterCarParams), integrator, timestep.
      t: (N,) time grid [s].
      road: (N,) road displacement given to the reference [m].
      x: (N,) nominal tread-centre position along the road [m] (nan when kinematic).
      engine: EngineResult (channels by name, contact state, carriage motion).
      reference: the exact reference's response, by name (``reference["seat_disp"]``): a
        linear_ref.ContactResponse (flights located to round-off) for terrain runs, the
        linear_ref.Response of the linear model for kinematic and force runs.
      gap: (N,) height of the engine's massless-tyre equivalent above the enveloped road,
        measured from the wheel (see massless_gap), zero while on the road [m] (zeros when
        kinematic). The engine's flights and contact diagnostics are read from it.
      comparison: Comparison (metrics, contact diagnostics, verdict, findings).
      provenance: versions and model hash.
      linear: the linear model's response on the same input (the reference itself when
        kinematic): the model under test beside the engine.
      cached: True when this result was read from the run cache (qc_mujoco.pipeline.cache)
        instead of computed; everything else is then the computed run's, its
        ``engine.wall_time_s`` included (the original run's engine time).
    """

    vehicle: str
    scenario: scenarios.Scenario
    params: QuarterCarParams
    integrator: str
    timestep: float
    t: np.ndarray
    road: np.ndarray
    x: np.ndarray
    engine: engine.EngineResult
    reference: linear_ref.Response
    gap: np.ndarray
    comparison: compare.Comparison
    provenance: dict = field(default_factory=dict)
    linear: linear_ref.Response | None = None
    cached: bool = False

    @property
    def verdict(self) -> str:
        """'pass' or 'fail' (see ``comparison.verdict_reason`` for why)."""
        return self.comparison.verdict


def resolve_params(vehicle: str, params=None) -> QuarterCarParams:
    """The parameters of a run: ``params`` itself if it is a QuarterCarParams, else the
    vehicle's preset with ``params`` (None, or a mapping field -> value [SI]) applied and
    validated. Every problem is a QcError: an unknown vehicle or field name (an
    UnknownNameError listing those that exist), a value that is not a real number or out of
    its field's range (errors.ParameterError, also a linear_ref.ParameterError)."""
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
            tread_mass: float | None = None) -> engine.EngineRun:
    """The one "prepare a run" sequence: check the scenario against the wheel geometry,
    compile the model, sample the inputs on the time grid and place the carriage.
    integrator and timestep default to the scenario's (Scenario.integrator and .timestep,
    chosen by measurement: qc_mujoco.scenario.defaults).

    The arguments' types are checked first (QcError naming the argument), then a spring too
    stiff for the integrator at this timestep is refused before anything is built or
    simulated (:func:`qc_mujoco.sim.stiffness.check_stiffness`). ``tread_mass`` [kg]: the tread
    mass a caller will give the compiled model (a sweep's engine settings), for that check
    only; None: model.TREAD_MASS, what the model is built with."""
    vehicle = arguments.name("vehicle", vehicle, PRESETS)
    if not isinstance(scenario, scenarios.Scenario):
        raise QcError(f"scenario must be a Scenario (see scenarios.make), got {type(scenario).__name__}")
    if not isinstance(params, (QuarterCarParams, type(None))):
        raise QcError(f"params must be a QuarterCarParams, got {type(params).__name__}")
    params = resolve_params(vehicle, params)
    integrator = scenario.integrator if integrator is None else arguments.name("integrator", integrator,
                                                                                model.INTEGRATORS)
    timestep = scenario.timestep if timestep is None else check_timestep(timestep)
    check_stiffness(params, integrator=integrator, timestep=timestep, kinematic=scenario.kinematic,
                    duration=scenario.duration, tread_mass=model.TREAD_MASS if tread_mass is None else tread_mass)
    scenarios.check_wheel(scenario, params.wheel_radius)
    scenarios.check_tyre(scenario, params, timestep=timestep)
    built = model.build(vehicle, params, terrain=scenario.profile, representation=scenario.representation,
                        kinematic=scenario.kinematic, integrator=integrator, timestep=timestep)
    t = scenario.time_grid(timestep)
    radius = params.wheel_radius
    inputs = scenario.inputs(t, radius)
    x0 = model.CARRIAGE_START if scenario.kinematic else scenario.start_x(radius)
    return engine.EngineRun(built, inputs, x0=x0, speed=scenario.speed)


def run(vehicle: str, scenario: scenarios.Scenario, *, params: QuarterCarParams | None = None,
        integrator: str | None = None, timestep: float | None = None, threads: int = 1) -> RunResult:
    """Run ``scenario`` for ``vehicle`` (preset params unless given) in MuJoCo and in its exact
    reference (contact for terrain, linear otherwise), and compare them. integrator and
    timestep default to the scenario's (Scenario.integrator and .timestep).

    threads: CPU threads for MuJoCo, at most 2 used: a terrain run's kinematic twin (the
    error budget's integration share) is exact from its linear map (qc_mujoco.sim.twin), and
    only where that does not hold (a suspension stop reached) a second rollout, beside the
    run with 2. The default, one, leaves the parallelism to callers that run many at once
    (validate's thread pool, paper's processes). The results do not depend on it."""
    threads = arguments.whole("threads", threads, lo=1)  # before any work
    prepared = prepare(vehicle, scenario, params=params, integrator=integrator, timestep=timestep)
    return execute(vehicle, scenario, prepared, threads=threads)


def execute(vehicle: str, scenario: scenarios.Scenario, prepared: engine.EngineRun, *, threads: int = 1) -> RunResult:
    """Run and grade a run :func:`prepare` made of ``scenario`` (the second half of
    :func:`run`, for callers that look the prepared run up first, e.g. in the run cache:
    qc_mujoco.pipeline.cache.run_key). ``threads``: as :func:`run`'s."""
    threads = arguments.whole("threads", threads, lo=1)
    exact = None if scenario.kinematic else kinematic_twin.exact_displacements(prepared)
    if scenario.kinematic or exact is not None:
        eng = engine.run_batch([prepared], nthread=min(2, threads))[0]
        return run_prepared(vehicle, scenario, prepared, eng=eng, twin=exact)
    eng, rolled = engine.run_batch([prepared, kinematic_twin.twin_run(prepared)], nthread=min(2, threads))
    return run_prepared(vehicle, scenario, prepared, eng=eng, twin=rolled.channels)


def single_run_threads() -> int:
    """The threads a run given on its own gets (``qc-mujoco run``): a twin it rolls out on a
    second core, where the machine has one."""
    return min(2, os.cpu_count() or 1)


def run_prepared(vehicle: str, scenario: scenarios.Scenario, prepared: engine.EngineRun, *,
                 eng: engine.EngineResult, twin: dict | None = None) -> RunResult:
    """Grade an engine result ``eng`` of ``prepared`` against the reference (the second half
    of :func:`run`, for callers that ran the engine themselves, e.g. in a batch). ``twin``:
    for terrain runs, the kinematic twin's displacements by name (qc_mujoco.sim.twin; found
    here if not given)."""
    built, inputs = prepared.built, prepared.inputs
    params, integrator, timestep, t = built.params, built.integrator, built.timestep, inputs.t
    forces = inputs.forces or None
    load = params.static_tyre_load
    linear = linear_ref.simulate(params, t, road=inputs.road, forces=forces, hold=scenario.hold)

    if scenario.kinematic:
        # MuJoCo's tyre spring is bilateral on the kinematic road: the linear model is exact.
        reference, flights = linear, None
        gap = np.zeros_like(t)
        contact = compare.contact_diagnostics(t, in_contact=None, contact_force=None, gap=None,
                                              reference_tyre_force=linear["tyre_force"], static_load=load)
        linear_check = compare.linear_model_check(t, linear, None, static_load=load, tolerance=scenario.tolerance)
        features, budget = (), {}
    else:
        # The exact reference on the same enveloped road: its massless tyre can leave it.
        reference = linear_ref.simulate_contact(params, t, road=inputs.road, forces=forces)
        # The engine's tyre is airborne where its massless-tyre equivalent is above the road.
        gap = massless_gap(params, eng, terrain.road_input(scenario.profile, eng.carriage_x, params.wheel_radius))
        on_road = gap <= 0.0
        gap = np.maximum(gap, 0.0)
        contact = compare.contact_diagnostics(t, in_contact=on_road, contact_force=eng.contact_force,
                                              gap=gap, reference_tyre_force=linear["tyre_force"], static_load=load,
                                              reference_flies=bool(reference.flights))
        flights = run_agreement(t, gap, reference)  # qc_mujoco.grading.flights: the one rule, the gap-rate term included
        linear_check = compare.linear_model_check(t, linear, reference, static_load=load, tolerance=scenario.tolerance)
        features = _feature_times(scenario, inputs)
        budget = _error_budget(prepared, eng, twin, reference, linear)
    comparison = compare.compare(
        t, eng.channels, reference, contact, tolerance=scenario.tolerance,
        context={"kinematic": scenario.kinematic, "integrator": integrator, "timestep": timestep,
                 "feature_times": features}, budget=budget, flights=flights, linear_model=linear_check,
        reference_model="linear" if scenario.kinematic else "contact")
    return RunResult(vehicle=vehicle, scenario=scenario, params=params, integrator=integrator, timestep=float(timestep),
                     t=t, road=inputs.road, x=inputs.x, engine=eng, reference=reference, gap=gap,
                     comparison=comparison, provenance=provenance(vehicle, built), linear=linear)


def massless_gap(params: QuarterCarParams, eng: engine.EngineResult, surface: np.ndarray) -> np.ndarray:
    """(N,) height of the engine's *massless-tyre equivalent* above the enveloped road
    ``surface`` (N,) [m], negative while it presses on the road: where the unloaded tyre's
    bottom would be, measured from the wheel.

    MuJoCo's tyre is a spring on a light tread (model.TREAD_MASS); after lift-off the tread
    rings on it at ~178 Hz, undamped, by 1-3 mm, and touches down early or late by that much.
    The reference's tyre is massless. Measured from the wheel, the two agree: the tread's
    gap less the tyre spring's compression, where the spring carries the static load less
    the tread's weight, (total_mass - TREAD_MASS) g / k_tyre, and tyre_defl is its extension
    from there."""
    static = (params.total_mass - model.TREAD_MASS) * GRAVITY / params.k_tyre
    compression = static - eng.channels["tyre_defl"]
    return eng.tread_height - surface - compression


def _error_budget(prepared: engine.EngineRun, eng, twin_disp, reference, linear) -> dict:
    """The terrain run's error split by cause (see compare.ErrorShare), from its kinematic twin."""
    twin_disp = kinematic_twin.displacements(prepared) if twin_disp is None else twin_disp
    road = kinematic_twin.mid_step_road(prepared)
    ref_zoh = linear_ref.simulate(prepared.built.params, prepared.inputs.t, road=road, hold="zoh")
    return compare.error_budget(eng.channels, twin_disp, reference,
                                {n: np.asarray(ref_zoh[n]) for n in compare.DISPLACEMENTS}, linear)


MAX_FEATURES = 50  # a profile with more corners than this is a rough road, not a few edges


def _feature_times(scenario: scenarios.Scenario, inputs: scenarios.Inputs) -> tuple:
    """Times at which the wheel centre passes a corner of the terrain (an edge); none for
    rough roads, where every grid node is a corner. Positions as the road's own distances
    (a road file's geometry is moved to start at 0; ``road_start`` is where it starts)."""
    shift = float(scenario.options.get("road_start", 0.0)) if scenario.name == "road" else 0.0
    corners_x, _ = terrain.corners(scenario.profile)
    if corners_x.size > MAX_FEATURES + 2:
        return ()
    out = []
    for xc in corners_x[1:-1]:
        k = np.searchsorted(inputs.x, xc)
        if 0 < k < inputs.x.size:
            out.append((float(inputs.t[k]), f"the wheel centre passing the edge at x = {xc + shift:.3f} m"))
    return tuple(out)


def provenance(vehicle: str, built: model.BuiltModel | None = None) -> dict:
    """Versions, the shipped model file and, for a run, the hash of the model it simulated."""
    out = {
        "qc_mujoco": __version__, "mujoco": library.version(), "rerun_sdk": importlib.metadata.version("rerun-sdk"),
        "numpy": np.__version__, "python": platform.python_version(),
        "model_file": str(model.model_path(vehicle).name), "model_file_sha256": model.model_hash(vehicle),
        "gravity": GRAVITY,
    }
    if built is not None:
        # The compiled model actually simulated (parameters, terrain, integrator, timestep
        # applied): a --set m_wheel=60 run hashes differently from the shipped file.
        out["model_sha256"] = built.model_hash
        out["model_sha256_of"] = "the compiled model simulated (MJB bytes)"
    return out
