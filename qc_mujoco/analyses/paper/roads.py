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
from qc_mujoco.grading import compare
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.grading.compare import DISPLACEMENTS, LIFT_OFF_GAP_M
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.config import PaperConfig
from qc_mujoco.grading.ride import RideMetrics, ride_metrics, window_start


def reference_lift_off_time(flights: Sequence[Flight], *, start: float, end: float) -> float:
    """Time [s] the exact reference's tyre is off the road within [start, end] [s]: the sum
    of its ``flights``' durations clipped to the window (a flight still airborne at the end
    of the record, landing_s None, lasts to ``end``)."""
    total = 0.0
    for f in flights:
        landing = end if f.landing_s is None else min(f.landing_s, end)
        total += max(0.0, landing - max(f.lift_off_s, start))
    return float(total)


def engine_lift_off_time(t, in_contact, gap, *, start: float = 0.0, lift_off_gap: float = LIFT_OFF_GAP_M) -> float:
    """Time [s] at t >= start that the engine's tyre is out of contact in a flight whose
    tread rises more than lift_off_gap [m] above the road (compare.flight_segments' rule:
    shorter separations are contact chatter), on (N,) t, in_contact, gap."""
    t = np.asarray(t, dtype=float)
    real = compare.flight_segments(in_contact, gap, lift_off_gap=lift_off_gap).airborne_mask(t.size)
    return float(np.count_nonzero(real & (t >= start)) * float(t[1] - t[0]))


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
      engine, reference: RideMetrics (qc_mujoco.grading.ride: the one definition of the
        metrics and their window; data.json's keys are its fields) of MuJoCo and of the run's reference (the exact contact
        reference, ``reference_model`` 'contact', on an iso_road: the runner's
        ``result.reference``).
      verdict: the runner's, MuJoCo graded against that reference: 'pass' or 'fail';
        max_nrmse [-]: the worst displacement NRMSE, MuJoCo against the reference.
      timestep [s]; start_s [s]: the metrics' window start (qc_mujoco.grading.ride's rule: the
        wheel's footprint past the fade-in); wall_s [s]: the run's wall time.
      linear_valid: the linear model holds on this run (the comparison's linear_valid: its
        displacements within the run's tolerance of the exact reference).
      reference_model: the comparison's ('contact' or 'linear').
      verdict_reason: the comparison's, one sentence.
      linear: RideMetrics of the linear model (its lift_off_s: the time its tyre would pull,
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
    """Run one ISO road in MuJoCo (heightfield), the exact reference and the linear model;
    summarise all three over the same window."""
    start_clock = time.perf_counter()
    params = spec.resolved_params
    scenario = scenarios.make("iso_road", road_class=spec.road_class, speed=spec.speed, seed=spec.seed,
                              duration=spec.duration)
    r = runner.run(spec.vehicle, scenario, params=params)
    start, load = window_start(r.t, r.x, params.wheel_radius), params.static_tyre_load
    c, ref, lin = r.comparison, r.reference, r.linear
    flights = tuple(getattr(ref, "flights", ()))
    # The exact contact reference's time off the road is its own flights'; where the linear
    # model is the reference, its own rule (None: the time its tyre would pull).
    ref_off = reference_lift_off_time(flights, start=start, end=float(r.t[-1])) if c.reference_model == "contact" else None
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
        linear_max_nrmse=max((float(lin_channels[n]) for n in DISPLACEMENTS if n in lin_channels), default=math.nan),
        reference_flights=len(flights))


def spec_label(spec: RoadCaseSpec) -> str:
    """A road case in a few words, for progress reports."""
    mass = "" if spec.params is None else f" m_wheel {spec.params.m_wheel:g} kg"
    return f"{spec.vehicle} {spec.road_class} {spec.speed:g} m/s{mass}"


def grid_specs(config: PaperConfig) -> list[RoadCaseSpec]:
    """The road grid's cases: every car on every class at every speed (seeded: one road for all)."""
    return [RoadCaseSpec(v, c, float(sp), config.road_duration, config.seed)
            for c in config.road_classes for sp in config.speeds for v in VEHICLES]
