"""Beyond the paper: ride comfort (ISO 2631-1), road holding and working space on seeded ISO 8608
roads in MuJoCo (heightfield), the exact contact reference (every run's grade) and the linear model
(its tyre can pull), over a grid of roads and speeds and with the unsprung mass swept on one road."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

import linear_ref
from linear_ref import PRESETS, QuarterCarParams
from linear_ref.contact import Flight
from qc_mujoco.grading import compare
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.grading.compare import DISPLACEMENTS, LIFT_OFF_GAP_M
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.config import PaperConfig
from qc_mujoco.fileio.jsonable import json_field
from qc_mujoco.grading.ride import RideMetrics, ride_metrics, window_start

# The RideMetrics fields shown: (field, scale to the printed unit, table format, figure label).
METRICS = (
    ("a_w", 1.0, ".3f", "a_w, Wk-weighted\nseat acc. [m/s^2]"),
    ("dtl_ratio", 100.0, ".2f", "RMS dynamic tyre load\n/ static load [%]"),
    ("lift_off_s", 1.0, ".3f", "lift-off time [s]"),
    ("susp_peak_m", 1e3, ".2f", "peak |suspension\ndeflection| [mm]"),
    ("susp_rms_m", 1e3, ".2f", "RMS suspension\ndeflection [mm]"),
)
SWEEP_METRICS = tuple(m[0] for m in METRICS)


def reference_lift_off_time(flights: Sequence[Flight], *, start: float, end: float) -> float:
    """Time [s] the exact reference's tyre is off the road in [start, end] [s] (landing_s None: to end)."""
    landings = (end if f.landing_s is None else min(f.landing_s, end) for f in flights)
    return float(sum(max(0.0, land - max(f.lift_off_s, start)) for f, land in zip(flights, landings)))


def engine_lift_off_time(t, in_contact, gap, *, start: float = 0.0,
                         lift_off_gap: float = LIFT_OFF_GAP_M) -> float:
    """Time [s] at t (N,) >= start out of contact in flights rising > lift_off_gap [m] (flight_segments')."""
    t = np.asarray(t, dtype=float)
    real = compare.flight_segments(in_contact, gap, lift_off_gap=lift_off_gap).airborne_mask(t.size)
    return float(np.count_nonzero(real & (t >= start)) * float(t[1] - t[0]))


@dataclass(frozen=True)
class RoadCaseSpec:
    """A car (its preset, or ``params``) on an ISO 8608 road: speed [m/s], duration [s]."""

    vehicle: str
    road_class: str
    speed: float
    duration: float
    seed: int
    params: QuarterCarParams | None = None


@dataclass(frozen=True)
class RoadCase:
    """One car on one ISO 8608 road: RideMetrics from start_s [s] of MuJoCo (engine), the reference
    and the linear model (None: not computed; its lift_off_s: the time its tyre would pull); the
    worst displacement NRMSE of MuJoCo and of the linear model against the reference (nan where it
    is the reference); reference_flights over the whole record."""

    vehicle: str
    road_class: str
    speed: float
    m_wheel: float
    m_body: float
    engine: RideMetrics
    reference: RideMetrics
    verdict: str
    max_nrmse: float
    timestep: float
    start_s: float
    wall_s: float
    linear_valid: bool = True
    reference_model: str = "contact"
    verdict_reason: str = ""
    linear: RideMetrics | None = None
    linear_max_nrmse: float = math.nan
    reference_flights: int = 0


def run_road_case(spec: RoadCaseSpec) -> RoadCase:
    """One ISO road in MuJoCo, the exact reference and the linear model, all over one window."""
    start_clock = time.perf_counter()
    params = PRESETS[spec.vehicle] if spec.params is None else spec.params
    scenario = scenarios.make("iso_road", road_class=spec.road_class, speed=spec.speed, seed=spec.seed,
                              duration=spec.duration)
    r = runner.run(spec.vehicle, scenario, params=params)
    start, load = window_start(r.t, r.x, params.wheel_radius), params.static_tyre_load
    c, ref, lin = r.comparison, r.reference, r.linear
    flights = tuple(getattr(ref, "flights", ()))
    # The contact reference's time off the road is its flights'; the linear model's, its own rule.
    ref_off = (reference_lift_off_time(flights, start=start, end=float(r.t[-1]))
               if c.reference_model == "contact" else None)
    lin_channels = c.linear_model.channels if c.linear_model is not None else {}
    return RoadCase(
        vehicle=spec.vehicle, road_class=spec.road_class, speed=float(spec.speed), m_wheel=params.m_wheel,
        m_body=params.m_body,
        engine=ride_metrics(r.t, r.engine.channels, static_load=load, start=start,
                            lift_off_s=engine_lift_off_time(r.t, r.engine.in_contact, r.gap, start=start)),
        reference=ride_metrics(r.t, ref, static_load=load, start=start, lift_off_s=ref_off),
        verdict=r.verdict, max_nrmse=max(c.channels[n].nrmse for n in DISPLACEMENTS),
        timestep=r.timestep, start_s=start, wall_s=time.perf_counter() - start_clock,
        linear_valid=bool(c.linear_valid), reference_model=c.reference_model, verdict_reason=c.verdict_reason,
        linear=None if lin is None else ride_metrics(r.t, lin, static_load=load, start=start),
        linear_max_nrmse=max((float(lin_channels[n]) for n in DISPLACEMENTS if n in lin_channels),
                             default=math.nan),
        reference_flights=len(flights))


def grid_specs(config: PaperConfig) -> list[RoadCaseSpec]:
    """Every car on every class at every speed (one seeded road for all)."""
    return [RoadCaseSpec(v, c, float(sp), config.road_duration, config.seed)
            for c in config.road_classes for sp in config.speeds for v in VEHICLES]


@dataclass(frozen=True)
class SweepLine:
    """The exact contact reference alone at m_wheel (M,) [kg] on one body: SWEEP_METRICS (M,) [SI]."""

    m_wheel: np.ndarray
    a_w: np.ndarray
    dtl_ratio: np.ndarray
    lift_off_s: np.ndarray
    susp_peak_m: np.ndarray
    susp_rms_m: np.ndarray


@dataclass(frozen=True)
class SweepResult:
    """The unsprung mass swept on one road (speed [m/s]): a RoadCase per body and mass, vehicle ->
    SweepLine; from_grid: per case, True where it is the road grid's own run, reused."""

    road_class: str = json_field(omit=True)
    speed: float = json_field(omit=True)
    cases: list = json_field(default_factory=list)
    reference_line: dict = json_field(default_factory=dict)
    from_grid: tuple = json_field(omit=True, default=())

    @property
    def new_cases(self) -> list:
            return [c for c, g in zip(self.cases, self.from_grid or (False,) * len(self.cases)) if not g]


def sweep_specs(config: PaperConfig) -> list[RoadCaseSpec]:
    return [RoadCaseSpec(v, config.sweep_class, float(config.sweep_speed), config.road_duration, config.seed,
                         params=PRESETS[v].replace(m_wheel=float(m)))
            for v in config.sweep_vehicles for m in config.sweep_masses]


def grid_index(spec: RoadCaseSpec, grid: Sequence) -> int | None:
    """The index in ``grid`` (specs or cases) of the run a sweep ``spec`` is (the car's own), or None."""
    if spec.params != PRESETS[spec.vehicle]:
        return None
    same = (spec.vehicle, spec.road_class, float(spec.speed))
    return next((k for k, g in enumerate(grid) if (g.vehicle, g.road_class, float(g.speed)) == same), None)


def reference_line(config: PaperConfig, vehicle: str) -> SweepLine:
    """The exact contact reference alone on ``vehicle``'s body on the MuJoCo runs' grid (runner's), road and window."""
    scenario = scenarios.make("iso_road", road_class=config.sweep_class, speed=config.sweep_speed,
                              seed=config.seed, duration=config.road_duration)
    t = scenario.time_grid(scenario.timestep)
    inputs = scenario.inputs(t, PRESETS[vehicle].wheel_radius)
    start_s = window_start(t, inputs.x, PRESETS[vehicle].wheel_radius)
    rows = []
    for m in config.sweep_reference_masses:
        p = PRESETS[vehicle].replace(m_wheel=float(m))
        ref = linear_ref.simulate_contact(p, t, road=inputs.road)
        off = reference_lift_off_time(ref.flights, start=start_s, end=float(t[-1]))
        rows.append(ride_metrics(t, ref, static_load=p.static_tyre_load, start=start_s, lift_off_s=off))
    return SweepLine(m_wheel=np.array(config.sweep_reference_masses, dtype=float),
                     **{k: np.array([getattr(r, k) for r in rows]) for k in SWEEP_METRICS})
