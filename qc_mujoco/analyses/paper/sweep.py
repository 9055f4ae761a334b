"""Beyond the paper: the unsprung mass swept on each car's body, on one ISO 8608 road (the
paper's own question, answered directly)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

import linear_ref
from linear_ref import PRESETS
from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses.paper.config import PaperConfig
from qc_mujoco.analyses.paper.roads import RoadCaseSpec, reference_lift_off_time
from qc_mujoco.fileio.jsonable import json_field
from qc_mujoco.grading.ride import ride_metrics

SWEEP_METRICS = ("a_w", "dtl_ratio", "lift_off_s", "susp_peak_m", "susp_rms_m")


@dataclass(frozen=True)
class SweepLine:
    """The exact contact reference alone on a fine grid of unsprung masses, one body:
    m_wheel (M,) [kg] and RideMetrics' SWEEP_METRICS at each (a_w [m/s^2], dtl_ratio [-], lift_off_s [s],
    susp_peak_m and susp_rms_m [m]), each (M,)."""

    m_wheel: np.ndarray
    a_w: np.ndarray
    dtl_ratio: np.ndarray
    lift_off_s: np.ndarray
    susp_peak_m: np.ndarray
    susp_rms_m: np.ndarray

    def metric(self, name: str) -> np.ndarray:
        """The (M,) values of one of SWEEP_METRICS."""
        if name not in SWEEP_METRICS:
            raise ValueError(f"metric must be one of {', '.join(SWEEP_METRICS)}, got {name!r}")
        return getattr(self, name)


@dataclass(frozen=True)
class SweepResult:
    """The unsprung mass swept on one road: MuJoCo graded against the exact contact reference
    at ``cases``' masses, and the exact reference alone on a finer grid (reference_line: vehicle -> SweepLine).

    road_class, speed [m/s]: the sweep's road (not in JSON); cases: RoadCase per body and
    mass; from_grid: per case, True where it is the road grid's own run (the car's own
    m_wheel on the grid's road and speed), reused rather than run again (not in JSON).
    """

    road_class: str = json_field(omit=True)
    speed: float = json_field(omit=True)
    cases: list = json_field(default_factory=list)
    reference_line: dict = json_field(default_factory=dict)
    from_grid: tuple = json_field(omit=True, default=())

    @property
    def new_cases(self) -> list:
        """The cases run for the sweep alone (not the grid's)."""
        return [c for c, g in zip(self.cases, self.from_grid or (False,) * len(self.cases)) if not g]


def sweep_specs(config: PaperConfig) -> list[RoadCaseSpec]:
    """The unsprung-mass sweep's cases: config.sweep_masses on each sweep vehicle's body."""
    return [RoadCaseSpec(v, config.sweep_class, float(config.sweep_speed), config.road_duration, config.seed,
                         params=PRESETS[v].replace(m_wheel=float(m)))
            for v in config.sweep_vehicles for m in config.sweep_masses]


def grid_index(spec: RoadCaseSpec, grid: Sequence) -> int | None:
    """The index in ``grid`` (the road grid's RoadCaseSpecs or RoadCases) of a sweep
    ``spec``'s run, if the grid has it: the car's own parameters on the same road and speed
    (same duration and seed: the same config) are the same run, reused; else None."""
    if spec.params != PRESETS[spec.vehicle]:
        return None
    return next((k for k, g in enumerate(grid)
                 if (g.vehicle, g.road_class, float(g.speed)) == (spec.vehicle, spec.road_class, float(spec.speed))),
                None)


def reference_line(config: PaperConfig, vehicle: str, timestep: float, start_s: float) -> SweepLine:
    """The exact contact reference (linear_ref.simulate_contact, as the runner grades the
    MuJoCo runs) alone at config.sweep_reference_masses on ``vehicle``'s body, on the MuJoCo
    runs' own time grid (``timestep`` [s]) and road input, measured from start_s [s]; its
    lift-off time is its own flights' in the window (reference_lift_off_time)."""
    scenario = scenarios.make("iso_road", road_class=config.sweep_class, speed=config.sweep_speed,
                              seed=config.seed, duration=config.road_duration)
    t = scenario.time_grid(timestep)
    road = scenario.inputs(t, PRESETS[vehicle].wheel_radius).road
    rows = []
    for m in config.sweep_reference_masses:
        p = PRESETS[vehicle].replace(m_wheel=float(m))
        ref = linear_ref.simulate_contact(p, t, road=road)
        off = reference_lift_off_time(ref.flights, start=start_s, end=float(t[-1]))
        rows.append(ride_metrics(t, ref, static_load=p.static_tyre_load, start=start_s, lift_off_s=off))
    return SweepLine(m_wheel=np.array(config.sweep_reference_masses, dtype=float),
                     **{k: np.array([getattr(r, k) for r in rows]) for k in SWEEP_METRICS})
