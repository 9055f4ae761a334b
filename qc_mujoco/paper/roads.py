"""Beyond the paper: ISO 2631-1 ride comfort, road holding and suspension working space of
each car on seeded ISO 8608 roads, in MuJoCo (heightfield), in the exact contact reference
(linear_ref.simulate_contact: its massless tyre can leave the road) against which every run
is graded, and in the linear model (its tyre can pull on the road), the model under test."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from linear_ref import PRESETS, QuarterCarParams
from linear_ref.contact import Flight
from qc_mujoco import compare, runner, scenarios
from qc_mujoco.compare import DISPLACEMENTS, LIFT_OFF_GAP_M
from qc_mujoco.model import VEHICLES
from qc_mujoco.paper.config import FULL, PaperConfig
from qc_mujoco.paper.progress import ProgressCallback, Tally
from qc_mujoco.paper.workers import map_in_processes
from qc_mujoco.standards import iso2631

ROAD_TAPER_M = scenarios.ISO_ROAD_TAPER_M  # an iso_road is flat to x = 0, then fades in over this


@dataclass(frozen=True)
class RoadMetrics:
    """Metrics of one record over its measured window.

    a_w [m/s^2]: Wk-weighted RMS seat acceleration (ISO 2631-1); crest_factor [-];
    vdv [m/s^1.75] (meaningful where vdv_needed: crest factor above
    iso2631.CREST_FACTOR_LIMIT); reaction: Annex C's phrases; dtl_ratio [-]: RMS dynamic
    tyre load / static load; lift_off_s [s]: time in the window the tyre is off the road
    (MuJoCo: engine_lift_off_time; the exact reference: reference_lift_off_time, its own
    flights) or, for the linear model, would have to pull on it (linear_pull_time);
    susp_peak_m, susp_rms_m [m]: peak |suspension deflection| and its RMS.
    """

    a_w: float
    crest_factor: float
    vdv: float
    vdv_needed: bool
    reaction: tuple
    dtl_ratio: float
    lift_off_s: float
    susp_peak_m: float
    susp_rms_m: float


def reference_lift_off_time(flights: Sequence[Flight], *, start: float, end: float) -> float:
    """Time [s] the exact reference's tyre is off the road within [start, end] [s]: the sum
    of its ``flights``' durations clipped to the window (a flight still airborne at the end
    of the record, landing_s None, lasts to ``end``)."""
    total = 0.0
    for f in flights:
        landing = end if f.landing_s is None else min(f.landing_s, end)
        total += max(0.0, landing - max(f.lift_off_s, start))
    return float(total)


def linear_pull_time(t, tyre_force, static_load: float) -> float:
    """Time [s] during which static_load + tyre_force (N,) < 0 on a uniform t (N,) [s]: where
    the linear model's tyre would have to pull on the road (static_load [N])."""
    dt = float(t[1] - t[0])
    return float(np.count_nonzero(static_load + np.asarray(tyre_force) < 0.0) * dt)


def engine_lift_off_time(t, in_contact, gap, *, start: float = 0.0, lift_off_gap: float = LIFT_OFF_GAP_M) -> float:
    """Time [s] at t >= start that the engine's tyre is out of contact in a flight whose
    tread rises more than lift_off_gap [m] above the road (compare.flight_segments' rule:
    shorter separations are contact chatter), on (N,) t, in_contact, gap."""
    t = np.asarray(t, dtype=float)
    real = compare.flight_segments(in_contact, gap, lift_off_gap=lift_off_gap).airborne_mask(t.size)
    return float(np.count_nonzero(real & (t >= start)) * float(t[1] - t[0]))


def road_metrics(t, *, seat_acc, tyre_force, susp_defl, static_load: float, start: float = 0.0,
                 lift_off_s: float | None = None) -> RoadMetrics:
    """RoadMetrics of (N,) records on a uniform t (N,) [s], measured from ``start`` [s].

    The comfort metrics are iso2631.comfort_metrics over the window t >= start (its Wk
    filter runs over the whole record from rest: the car starts in equilibrium on a flat
    lead-in). lift_off_s: the time off the road over the same window, measured by the
    caller (engine_lift_off_time, reference_lift_off_time), or None for the linear model's
    rule, the time its tyre would pull (linear_pull_time). static_load [N].
    """
    t = np.asarray(t, dtype=float)
    window = t >= start
    comfort = iso2631.comfort_metrics(np.asarray(seat_acc, dtype=float), 1.0 / float(t[1] - t[0]), window=window)
    tyre = np.asarray(tyre_force, dtype=float)[window]
    susp = np.asarray(susp_defl, dtype=float)[window]
    return RoadMetrics(
        a_w=comfort.a_w, crest_factor=comfort.crest_factor, vdv=comfort.vdv, vdv_needed=comfort.vdv_needed,
        reaction=comfort.reaction, dtl_ratio=float(np.sqrt(np.mean(tyre**2)) / static_load),
        lift_off_s=linear_pull_time(t[window], tyre, static_load) if lift_off_s is None else float(lift_off_s),
        susp_peak_m=float(np.abs(susp).max()), susp_rms_m=float(np.sqrt(np.mean(susp**2))))


@dataclass(frozen=True)
class RoadCaseSpec:
    """One road run to do: a car (its preset, or ``params``) on an ISO 8608 road of
    road_class at speed [m/s] for duration [s], the road drawn from seed."""

    vehicle: str
    road_class: str
    speed: float
    duration: float
    seed: int
    params: QuarterCarParams | None = None

    @property
    def resolved_params(self) -> QuarterCarParams:
        """params, or the vehicle's preset."""
        return PRESETS[self.vehicle] if self.params is None else self.params


@dataclass(frozen=True)
class RoadCase:
    """One car on one ISO 8608 road in MuJoCo, in the exact reference and in the linear model.

    Attributes:
      vehicle, road_class, speed [m/s]; m_wheel, m_body [kg]: the car's masses.
      engine, reference: RoadMetrics of MuJoCo and of the run's reference (the exact contact
        reference, ``reference_model`` 'contact', on an iso_road: the runner's
        ``result.reference``).
      verdict: the runner's, MuJoCo graded against that reference: 'pass' or 'fail';
        max_nrmse [-]: the worst displacement NRMSE, MuJoCo against the reference.
      timestep [s]; start_s [s]: the metrics' window start (the wheel's footprint past the
        fade-in); wall_s [s]: the run's wall time.
      linear_valid: the linear model holds on this run (the comparison's linear_valid: its
        displacements within the run's tolerance of the exact reference).
      reference_model: the comparison's ('contact' or 'linear').
      verdict_reason: the comparison's, one sentence.
      linear: RoadMetrics of the linear model (its lift_off_s: the time its tyre would pull,
        linear_pull_time); None where not computed.
      linear_max_nrmse [-]: the linear model's worst displacement NRMSE against the exact
        reference (nan where it is the reference).
      reference_flights: how many flights the exact reference has over the whole record.
    """

    vehicle: str
    road_class: str
    speed: float
    m_wheel: float
    m_body: float
    engine: RoadMetrics
    reference: RoadMetrics
    verdict: str
    max_nrmse: float
    timestep: float
    start_s: float
    wall_s: float
    linear_valid: bool = True
    reference_model: str = "contact"
    verdict_reason: str = ""
    linear: RoadMetrics | None = None
    linear_max_nrmse: float = math.nan
    reference_flights: int = 0


def road_window_start(t, x, radius: float) -> float:
    """The first time [s] on t (N,) the tread centre x (N,) [m] is a wheel radius past the
    fade-in: the rolling wheel (it feels the road within a radius of x) meets only the full
    roughness from then on; 0 if it never is."""
    past = np.flatnonzero(np.asarray(x) >= ROAD_TAPER_M + radius)
    return float(t[past[0]]) if past.size else 0.0


def run_road_case(spec: RoadCaseSpec) -> RoadCase:
    """Run one ISO road in MuJoCo (heightfield), the exact reference and the linear model;
    summarise all three over the same window."""
    start_clock = time.perf_counter()
    params = spec.resolved_params
    scenario = scenarios.make("iso_road", road_class=spec.road_class, speed=spec.speed, seed=spec.seed,
                              duration=spec.duration)
    r = runner.run(spec.vehicle, scenario, params=params)
    start = road_window_start(r.t, r.x, params.wheel_radius)
    load = params.static_tyre_load
    eng, ref, lin = r.engine.channels, r.reference, r.linear
    c = r.comparison
    window = r.t >= start
    flights = tuple(getattr(ref, "flights", ()))
    if c.reference_model == "contact":
        ref_off = reference_lift_off_time(flights, start=float(r.t[window][0]), end=float(r.t[-1]))
    else:  # the linear model is the reference: its own rule
        ref_off = None
    lin_channels = c.linear_model.channels if c.linear_model is not None else {}
    return RoadCase(
        vehicle=spec.vehicle, road_class=spec.road_class, speed=float(spec.speed), m_wheel=params.m_wheel,
        m_body=params.m_body,
        engine=road_metrics(r.t, seat_acc=eng["seat_acc"], tyre_force=eng["tyre_force"], susp_defl=eng["susp_defl"],
                            static_load=load, start=start,
                            lift_off_s=engine_lift_off_time(r.t, r.engine.in_contact, r.gap, start=start)),
        reference=road_metrics(r.t, seat_acc=ref["seat_acc"], tyre_force=ref["tyre_force"],
                               susp_defl=ref["susp_defl"], static_load=load, start=start, lift_off_s=ref_off),
        verdict=r.verdict, max_nrmse=max(c.channels[n].nrmse for n in DISPLACEMENTS),
        timestep=r.timestep, start_s=start, wall_s=time.perf_counter() - start_clock,
        linear_valid=bool(c.linear_valid), reference_model=c.reference_model, verdict_reason=c.verdict_reason,
        linear=None if lin is None else road_metrics(r.t, seat_acc=lin["seat_acc"], tyre_force=lin["tyre_force"],
                                                      susp_defl=lin["susp_defl"], static_load=load, start=start),
        linear_max_nrmse=max((float(lin_channels[n]) for n in DISPLACEMENTS if n in lin_channels), default=math.nan),
        reference_flights=len(flights))


def spec_label(spec: RoadCaseSpec) -> str:
    """A road case in a few words, for progress reports."""
    mass = "" if spec.params is None else f" m_wheel {spec.params.m_wheel:g} kg"
    return f"{spec.vehicle} {spec.road_class} {spec.speed:g} m/s{mass}"


def run_road_cases(specs: Sequence[RoadCaseSpec], *, jobs: int = 1, progress: ProgressCallback | None = None,
                   part: str = "ISO 8608 roads") -> list[RoadCase]:
    """run_road_case over ``specs`` in ``jobs`` worker processes (which end with this one),
    in order; progress reports each as it finishes under ``part``."""
    tally = Tally(progress, part, len(specs))
    return map_in_processes(run_road_case, specs, jobs=jobs, on_done=lambda s: tally.step(spec_label(s)))


def road_grid(config: PaperConfig = FULL, *, progress: ProgressCallback | None = None) -> list[RoadCase]:
    """Every car on every road class at every speed (seeded, the same road for all)."""
    specs = [RoadCaseSpec(v, c, float(s), config.road_duration, config.seed)
             for c in config.road_classes for s in config.speeds for v in VEHICLES]
    return run_road_cases(specs, jobs=config.jobs, progress=progress)
