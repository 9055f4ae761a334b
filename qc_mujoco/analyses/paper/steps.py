"""Step responses (the paper's Figures 5-10): the road step and a step force on each mass, in
MuJoCo and in the exact linear reference."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from linear_ref import QuarterCarParams, frequency_response
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.grading.compare import DISPLACEMENTS
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.config import FULL, PaperConfig

MASS_NAMES = {"body": "sprung mass", "wheel": "unsprung mass", "seat": "seat"}
MASS_ORDER = ("body", "wheel", "seat")  # of the step figures and data.json's step keys
# The road step (the paper's pothole, "Xr equal to 1") and a step force on each mass (the
# other reading of its "step loads ... sprung, unsprung and driver's seat").
STEP_INPUTS = ("road", "body", "wheel", "seat")
STEP_INPUT_LABELS = {"road": "road step", "body": "force step on the sprung mass",
                     "wheel": "force step on the unsprung mass", "seat": "force step on the seat"}
# The DC solve leaves ~1e-14 of rounding where a gain is exactly 0 (velocities,
# accelerations, the deflections of a road step); real gains here are >= 1e-6 per unit.
ZERO_GAIN = 1e-9
SERIES_CHANNELS = tuple(f"{m}_{q}" for m in ("seat", "body", "wheel") for q in ("disp", "vel"))


@dataclass(frozen=True)
class StepRun:
    """One step input ("road" or the mass the force acts on) of ``amplitude`` [m or N] on one car:
    engine, reference: channel -> (N,) on t (N,) [s]; finals: channel -> the analytic value it
    settles to; verdict and max_nrmse (worst displacement NRMSE): the runner's."""

    vehicle: str
    input: str
    amplitude: float
    t: np.ndarray
    engine: dict
    reference: dict
    finals: dict
    verdict: str
    max_nrmse: float
    timestep: float = math.nan


def final_values(params: QuarterCarParams, step_input: str, amplitude: float) -> dict:
    """Channel -> the value it settles to after a step on ``step_input``: DC gain x amplitude."""
    name = "road_disp" if step_input == "road" else f"{step_input}_force"
    dc = frequency_response(params, [0.0], input=name)
    return {out: 0.0 if abs(g) < ZERO_GAIN else float(g) * amplitude
            for out, g in zip(dc.output_names, dc.H[0].real)}


def step_runs(config: PaperConfig = FULL) -> dict:
    """(input, vehicle) -> StepRun for the road step and a force step on each mass."""
    out = {}
    for step_input in STEP_INPUTS:
        road = step_input == "road"
        amplitude = config.step_height if road else config.step_force
        scenario = (scenarios.make("road_step", height=amplitude, duration=config.step_duration) if road
                    else scenarios.make("force_step", target=step_input, force=amplitude,
                                        duration=config.step_duration))
        for vehicle in VEHICLES:
            result = runner.run(vehicle, scenario)
            out[(step_input, vehicle)] = StepRun(
                vehicle=vehicle, input=step_input, amplitude=amplitude, t=result.t,
                engine=dict(result.engine.channels), reference=dict(result.reference),
                finals=final_values(result.params, step_input, amplitude), verdict=result.verdict,
                max_nrmse=max(result.comparison.channels[n].nrmse for n in DISPLACEMENTS),
                timestep=float(result.timestep))
    return out


@dataclass(frozen=True)
class StepSeries:
    """A step run thinned for data.json: t (M,) [s], engine and reference: channel -> (M,)."""

    t: np.ndarray
    amplitude: float
    engine: dict
    reference: dict


def thinned(run: StepRun, every_s: float) -> StepSeries:
    """``run`` every ``every_s`` [s] (its own samples if they are sparser)."""
    keep = slice(None, None, max(1, int(round(every_s / (run.t[1] - run.t[0])))))
    return StepSeries(t=run.t[keep], amplitude=run.amplitude,
                      engine={n: run.engine[n][keep] for n in SERIES_CHANNELS},
                      reference={n: run.reference[n][keep] for n in SERIES_CHANNELS})
