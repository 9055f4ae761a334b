"""Every part of the paper's analysis and the testbed's additions, for one PaperConfig."""

from __future__ import annotations

import time
from dataclasses import dataclass

from qc_mujoco.paper.bode import BODE_OUTPUT, BODE_OUTPUTS, BodeChecks, bode, bode_checks
from qc_mujoco.paper.claims import check_claims
from qc_mujoco.paper.conclusion import Conclusion, conclusion_checks
from qc_mujoco.paper.config import FULL, PaperConfig
from qc_mujoco.paper.constants import DerivedConstants, derived_constants
from qc_mujoco.paper.progress import ProgressCallback
from qc_mujoco.paper.roads import road_grid
from qc_mujoco.paper.sines import sine_gains
from qc_mujoco.paper.steps import step_runs
from qc_mujoco.paper.sweep import SweepResult, mass_sweep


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


def analyse(config: PaperConfig = FULL, *, progress: ProgressCallback | None = None) -> PaperAnalysis:
    """Run every part of the paper's analysis and the testbed's additions; ``progress``
    (qc_mujoco.paper.progress) hears of each unit of the long parts."""
    begin = t0 = time.perf_counter()
    constants = derived_constants()
    steps = step_runs(config, progress=progress)
    claims = check_claims(steps)
    wall = {"steps": time.perf_counter() - t0}
    t0 = time.perf_counter()
    bode_data = bode()
    checks_all = {name: bode_checks(bode_data, name) for name in BODE_OUTPUTS}
    sines = sine_gains(config, progress=progress)
    wall["bode"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    roads = road_grid(config, progress=progress)
    wall["roads"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    sweep = mass_sweep(config, progress=progress, roads=roads)
    wall["sweep"] = time.perf_counter() - t0
    conclusion = conclusion_checks(checks_all[BODE_OUTPUT], constants, roads)
    return PaperAnalysis(config=config, constants=constants, steps=steps, claims=claims, bode=bode_data,
                         bode_checks=checks_all[BODE_OUTPUT], bode_checks_all=checks_all, sines=sines, roads=roads,
                         sweep=sweep, conclusion=conclusion,
                         wall_s=WallTimes(**wall, total=time.perf_counter() - begin))
