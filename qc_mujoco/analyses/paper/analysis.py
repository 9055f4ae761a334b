"""The paper's analysis for one PaperConfig: the step, sine and ISO-road runs and the sweep's reference
lines, all on the one executor at once (cached, resumable); the analytic parts run here."""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.bode import BODE_OUTPUT, BODE_OUTPUTS, BodeChecks, bode, bode_checks
from qc_mujoco.analyses.paper.claims import CLAIMS, check_claim
from qc_mujoco.analyses.paper.conclusion import Conclusion, conclusion_checks
from qc_mujoco.analyses.paper.config import FULL, PaperConfig
from qc_mujoco.analyses.paper.constants import DerivedConstants, derived_constants
from qc_mujoco.analyses.paper.roads import SweepResult, grid_index, grid_specs, sweep_specs
from qc_mujoco.pipeline.executor import Task, run_tasks

# Estimated cost of each task on one core [s] per simulated second, measured on 2 cores
# (paper --quick: six 5 s step runs 1.2 s; two 2 s ISO roads 4.1 s; three 2 s reference
# lines with two 2 s sweep runs 3.7 s).
STEP_COST = 0.04 * 6  # per second of step_duration, all six step runs
SINE_COST_S = 0.15  # per Bode point and car
ROAD_COST = 1.0  # per second of road_duration, one case
LINE_COST = 0.05  # per second of road_duration and reference mass
PAPER = "qc_mujoco.analyses.paper."


@dataclass(frozen=True)
class WallTimes:
    """Wall time [s] of each part (steps with claims, bode with MuJoCo's sines) and in all."""

    steps: float
    bode: float
    roads: float
    sweep: float
    total: float


@dataclass(frozen=True)
class PaperAnalysis:
    """steps: (input, vehicle) -> StepRun; claims: ClaimResult per claim; bode, sines: vehicle ->
    VehicleBode, SineGains; bode_checks: BODE_OUTPUT's, bode_checks_all: output -> BodeChecks;
    roads: RoadCase per car, class and speed."""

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


def analyse(config: PaperConfig = FULL, *, progress=False, scheduler: str | None = None,
            workers: int | None = None, cache=False) -> PaperAnalysis:
    """Every part (options: executor.run_tasks'); config.jobs is no task's input."""
    begin = time.perf_counter()
    canonical = replace(config, jobs=1)
    grid, sweep = grid_specs(config), sweep_specs(config)
    reused = [grid_index(s, grid) for s in sweep]
    roads = grid + [s for s, k in zip(sweep, reused) if k is None]
    labels = [f"road {s.vehicle} {s.road_class} {s.speed:g} m/s"
              + ("" if s.params is None else f" m_wheel {s.params.m_wheel:g} kg") for s in roads]
    line_cost = LINE_COST * config.road_duration * len(config.sweep_reference_masses)
    tasks = ([Task(PAPER + "claims:step_runs", (canonical,), "step responses",
                   STEP_COST * config.step_duration),
              Task(PAPER + "bode:sine_gains", (canonical,), "Bode points (MuJoCo sines)",
                   SINE_COST_S * len(config.sine_freqs_hz) * len(VEHICLES))]
             + [Task(PAPER + "roads:run_road_case", (s,), text, ROAD_COST * s.duration)
                for s, text in zip(roads, labels)]
             + [Task(PAPER + "roads:reference_line", (canonical, v), f"reference line {v}", line_cost)
                for v in config.sweep_vehicles])
    first = run_tasks(tasks, label="paper", scheduler=scheduler, workers=workers, cache=cache, progress=progress)
    n, m = 2 + len(grid), len(tasks) - len(config.sweep_vehicles)
    (steps, sines), grid_cases, ran = first.results[:2], list(first.results[2:n]), iter(first.results[n:m])
    done = [next(ran) if k is None else grid_cases[k] for k in reused]
    sweep_result = SweepResult(config.sweep_class, float(config.sweep_speed), done,
                               dict(zip(config.sweep_vehicles, first.results[m:])),
                               from_grid=tuple(k is not None for k in reused))
    t0 = time.perf_counter()
    constants, claims = derived_constants(), [check_claim(c, steps) for c in CLAIMS]
    t1 = time.perf_counter()
    bode_data = bode()
    checks_all = {name: bode_checks(bode_data, name) for name in BODE_OUTPUTS}
    wall = {"steps": first.seconds[0] + t1 - t0, "bode": first.seconds[1] + time.perf_counter() - t1,
            "roads": sum(first.seconds[2:n]), "sweep": sum(first.seconds[n:])}
    return PaperAnalysis(config=config, constants=constants, steps=steps, claims=claims, bode=bode_data,
                         bode_checks=checks_all[BODE_OUTPUT], bode_checks_all=checks_all, sines=sines,
                         roads=grid_cases, sweep=sweep_result,
                         conclusion=conclusion_checks(checks_all[BODE_OUTPUT], constants, grid_cases),
                         wall_s=WallTimes(**wall, total=time.perf_counter() - begin))
