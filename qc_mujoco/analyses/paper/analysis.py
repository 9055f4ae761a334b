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

# Estimated cost of each task [s of one core] per simulated second: executor.in_process decides
# from the total whether workers pay, and the workers start the costliest task first. Measured
# (paper --quick on 2 cores, one-off set-up included): six 5 s step runs 1.2 s, two 2 s ISO roads
# 4.1 s. Set up, a full 10 s road takes 0.4-1.9 s (class D's, at the flight cap's 0.1 ms step, the
# costliest), its 20 Bode points 2.9 s, its six step runs 1.0-1.2 s, a reference line of 29 masses
# 1.8-2.1 s (the full analysis on 2 workers at load ~3, halved): the step runs and Bode points are
# scaled to the roads' 1.0 s per road second, which overstates a set-up road ~10x, so that they no
# longer start last (the Bode points ran alone at the end, 1.7 s of one worker idle).
STEP_COST = 0.4 * 6  # per second of step_duration, all six step runs
SINE_COST_S = 1.45  # per Bode point and car
ROAD_COST = {"A": 1.1, "B": 0.87, "C": 0.79}  # per second of road_duration, one case, by ISO 8608 class
ROUGH_ROAD_COST = 1.5  # rougher classes, at the flight cap's step
LINE_COST = 0.07  # per second of road_duration and reference mass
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
             + [Task(PAPER + "roads:run_road_case", (s,), text,
                     ROAD_COST.get(s.road_class, ROUGH_ROAD_COST) * s.duration) for s, text in zip(roads, labels)]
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
