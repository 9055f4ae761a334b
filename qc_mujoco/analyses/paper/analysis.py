"""Every part of the paper's analysis and the testbed's additions, for one PaperConfig, as
tasks on the one executor (qc_mujoco.pipeline.executor: cached, resumable, local cluster or
Dask): the step runs, MuJoCo's sine runs, one task per ISO-road case of the grid and of the
unsprung-mass sweep, then the sweep's reference lines; the analytic parts (constants, Bode
data, claims, conclusion) are computed here from the tasks' results."""

from __future__ import annotations

import time
from dataclasses import dataclass

from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.bode import BODE_OUTPUT, BODE_OUTPUTS, BodeChecks, bode, bode_checks
from qc_mujoco.analyses.paper.claims import check_claims
from qc_mujoco.analyses.paper.conclusion import Conclusion, conclusion_checks
from qc_mujoco.analyses.paper.config import FULL, PaperConfig
from qc_mujoco.analyses.paper.constants import DerivedConstants, derived_constants
from qc_mujoco.analyses.paper.roads import grid_specs, spec_label
from qc_mujoco.analyses.paper.sweep import SweepResult, grid_index, sweep_specs
from qc_mujoco.pipeline.executor import Task, run_tasks

# Estimated cost of each task on one core [s] per simulated second, measured on 2 cores
# (paper --quick: six 5 s step runs 1.2 s; two 2 s ISO roads 4.1 s; three 2 s reference
# lines with two 2 s sweep runs 3.7 s).
STEP_COST = 0.04 * 6  # per second of step_duration, all six step runs
SINE_COST_S = 0.15  # per Bode point and car
ROAD_COST = 1.0  # per second of road_duration, one case
LINE_COST = 0.05  # per second of road_duration and reference mass


@dataclass(frozen=True)
class WallTimes:
    """Wall time [s] of each part: steps (step runs and claims), bode (the Bode data and
    MuJoCo's sine runs), roads (the road grid), sweep (the mass sweep), total (all of it)."""

    steps: float
    bode: float
    roads: float
    sweep: float
    total: float


@dataclass(frozen=True)
class PaperAnalysis:
    """The whole analysis.

    Attributes:
      config: the PaperConfig it ran; constants: DerivedConstants.
      steps: (input, vehicle) -> StepRun; claims: ClaimResult per claim of the paper.
      bode: vehicle -> VehicleBode; bode_checks: the BodeChecks of BODE_OUTPUT;
        bode_checks_all: output -> BodeChecks for every BODE_OUTPUTS; sines: vehicle ->
        SineGains (MuJoCo's Bode points).
      roads: RoadCase per car, class and speed; sweep: SweepResult; conclusion: Conclusion.
      wall_s: WallTimes.
    """

    config: PaperConfig
    constants: DerivedConstants
    steps: dict
    claims: list
    bode: dict
    bode_checks: BodeChecks
    bode_checks_all: dict
    sines: dict
    roads: list
    sweep: SweepResult
    conclusion: Conclusion
    wall_s: WallTimes


def analyse(config: PaperConfig = FULL, *, progress=False, scheduler: str | None = None, workers: int | None = None,
            cache=False) -> PaperAnalysis:
    """Run every part of the paper's analysis and the testbed's additions on the executor
    (``scheduler``, ``workers``, ``cache`` as qc_mujoco.pipeline.executor.run_tasks'; by
    default no cache). ``progress``: the executor's (True its bar, False none, or a callable
    told ``(label, cost_s)`` as each task is done).
    config.jobs is not an input of any task: results do not depend on it."""
    begin = time.perf_counter()
    canonical = config.replace(jobs=1)
    grid, sweep = grid_specs(config), sweep_specs(config)
    reused = [grid_index(s, grid) for s in sweep]
    new = [s for s, k in zip(sweep, reused) if k is None]
    road = "qc_mujoco.analyses.paper.roads:run_road_case"
    tasks = ([Task("qc_mujoco.analyses.paper.steps:step_runs", (canonical,), "step responses", STEP_COST * config.step_duration),
              Task("qc_mujoco.analyses.paper.sines:sine_gains", (canonical,), "Bode points (MuJoCo sines)",
                   SINE_COST_S * len(config.sine_freqs_hz) * len(VEHICLES))]
             + [Task(road, (s,), f"road {spec_label(s)}", ROAD_COST * s.duration) for s in grid + new])
    options = {"scheduler": scheduler, "workers": workers, "cache": cache, "progress": progress}
    first = run_tasks(tasks, label="paper", **options)
    steps, sines = first.results[:2]
    grid_cases, ran = list(first.results[2:2 + len(grid)]), iter(first.results[2 + len(grid):])
    done = [next(ran) if k is None else grid_cases[k] for k in reused]
    lead = {v: next(c for c in done if c.vehicle == v) for v in config.sweep_vehicles}
    lines = run_tasks([Task("qc_mujoco.analyses.paper.sweep:reference_line", (canonical, v, c.timestep, c.start_s),
                            f"reference line {v}", LINE_COST * config.road_duration
                            * len(config.sweep_reference_masses)) for v, c in lead.items()],
                      label="paper (reference lines)", **options)
    sweep_result = SweepResult(config.sweep_class, float(config.sweep_speed), done,
                               dict(zip(lead, lines.results)), from_grid=tuple(k is not None for k in reused))
    t0 = time.perf_counter()
    constants = derived_constants()
    claims = check_claims(steps)
    wall = {"steps": first.seconds[0] + time.perf_counter() - t0}
    t0 = time.perf_counter()
    bode_data = bode()
    checks_all = {name: bode_checks(bode_data, name) for name in BODE_OUTPUTS}
    wall["bode"] = first.seconds[1] + time.perf_counter() - t0
    wall["roads"] = sum(first.seconds[2:2 + len(grid)])
    wall["sweep"] = sum(first.seconds[2 + len(grid):]) + sum(lines.seconds)
    conclusion = conclusion_checks(checks_all[BODE_OUTPUT], constants, grid_cases)
    return PaperAnalysis(config=config, constants=constants, steps=steps, claims=claims, bode=bode_data,
                         bode_checks=checks_all[BODE_OUTPUT], bode_checks_all=checks_all, sines=sines,
                         roads=grid_cases, sweep=sweep_result, conclusion=conclusion,
                         wall_s=WallTimes(**wall, total=time.perf_counter() - begin))
