"""Step responses (the paper's Figures 5-10): the road step and a step force on each mass, in MuJoCo
and in the exact linear reference; and the paper's settling-time claims, checked on them under
searched criteria."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from operator import attrgetter

import numpy as np

from linear_ref import final_values, step_metrics
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.grading.compare import DISPLACEMENTS
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.config import FULL, PaperConfig
from qc_mujoco.fileio.jsonable import json_field
from qc_mujoco.fileio.formatting import fmt, percent

MASS_NAMES = {"body": "sprung mass", "wheel": "unsprung mass", "seat": "seat"}
MASS_ORDER = ("body", "wheel", "seat")  # of the step figures and data.json's step keys
# The road step (the paper's pothole, "Xr equal to 1") and a step force on each mass (the
# other reading of its "step loads ... sprung, unsprung and driver's seat").
STEP_INPUTS = ("road", "body", "wheel", "seat")
STEP_INPUT_LABELS = {"road": "road step", "body": "force step on the sprung mass",
                     "wheel": "force step on the unsprung mass", "seat": "force step on the seat"}
SERIES_CHANNELS = tuple(f"{m}_{q}" for m in ("seat", "body", "wheel") for q in ("disp", "vel"))
BANDS = (0.01, 0.02, 0.05)  # settling bands searched: 2% and 5% the textbook ones, 1% a common tight one
PRIMARY_BAND = 0.02
RELATIVE_TO = ("final", "peak")
# The paper quotes times to 0.1 s (1.25 s once) read off its plots: agreement within half
# that step is all its text allows.
PAPER_TIME_STEP_S = 0.1
TIME_RESOLUTION_S = PAPER_TIME_STEP_S / 2
# An "about X%" change holds within change_tolerance_pct(claim); this is the 0.5 point of the
# paper's rounding to whole percent in it.
CHANGE_ROUNDING_PCT = 0.5
# The paper's states x2, x4, x6 are the relative displacements below each mass: the
# alternative output searched for a displacement claim.
DEFLECTION_BELOW = {"seat_disp": "seat_defl", "body_disp": "susp_defl", "wheel_disp": "tyre_defl"}


@dataclass(frozen=True)
class StepRun:
    """One step run (step_runs' key: input and car) of ``amplitude`` [m or N]: channel -> (N,) on t (N,)
    [s]; finals: the analytic values; max_nrmse: the worst displacement NRMSE."""

    amplitude: float
    t: np.ndarray
    engine: dict
    reference: dict
    finals: dict
    verdict: str
    max_nrmse: float
    timestep: float = math.nan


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
                amplitude=amplitude, t=result.t, engine=dict(result.engine.channels),
                reference=dict(result.reference), verdict=result.verdict,
                finals=final_values(result.params, input="road_disp" if road else f"{step_input}_force",
                                    amplitude=amplitude),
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
    """``run`` every ``every_s`` [s] (or at its own samples, if sparser)."""
    keep = slice(None, None, max(1, int(round(every_s / (run.t[1] - run.t[0])))))
    return StepSeries(t=run.t[keep], amplitude=run.amplitude,
                      engine={n: run.engine[n][keep] for n in SERIES_CHANNELS},
                      reference={n: run.reference[n][keep] for n in SERIES_CHANNELS})


@dataclass(frozen=True)
class Criterion:
    """The last time |y - final| exceeds band x reference on the step run of ``input`` ("road" or the
    mass a force acts on), channel ``output``; the reference is |final| ("final"; |peak| where the
    final value is 0, also MATLAB stepinfo's "2% of the peak error") or |peak| ("peak")."""

    input: str
    output: str
    band: float
    relative_to: str = "final"

    def describe(self, returns_to_zero: bool = False) -> str:
        """In words; ``returns_to_zero``: the final value is 0 (a velocity): both rules use the peak."""
        ref = ("of peak (final value 0)" if returns_to_zero else
               "of final value" if self.relative_to == "final" else "of peak value")
        return f"{STEP_INPUT_LABELS[self.input]}, {self.output}, {percent(self.band, '.0f')} {ref}"


def settling_time(t, y, *, band: float, final: float, relative_to: str = "final") -> float:
    """Settling time [s] of y (N,) on t (N,) to ``final`` under a Criterion's rule; nan: never settles."""
    if relative_to not in RELATIVE_TO:
        raise ValueError(f"relative_to must be one of {', '.join(RELATIVE_TO)}, got {relative_to!r}")
    m = step_metrics(t, y, band=band, final_value=final)
    if relative_to == "final" or math.isnan(m.overshoot):  # nan overshoot: returns to 0, peak-relative
        return m.settling_time
    scaled = band * abs(m.peak) / abs(final)  # band x |peak| as a band on |final|
    if not scaled < 1.0:
        raise ValueError(f"band {band} of peak {fmt(m.peak, '.4g')} exceeds the final value "
                         f"{fmt(final, '.4g')}")
    return step_metrics(t, y, band=scaled, final_value=final).settling_time


def evaluate(c: Criterion, runs: Mapping, *, source: str = "reference") -> tuple[float, float]:
    """(ICE, EV) settling times [s] under criterion ``c``, from the reference or the engine."""
    return tuple(settling_time(r.t, getattr(r, source)[c.output], band=c.band, final=r.finals[c.output],
                               relative_to=c.relative_to) for r in (runs[(c.input, v)] for v in VEHICLES))


@dataclass(frozen=True)
class Claim:
    """One settling claim of the paper: its times [s] and its change [%] ("more than" or "about")."""

    response: str
    output: str
    figures: str
    ice_s: float
    ev_s: float
    change_pct: float
    change_kind: str
    change_text: str

    @property
    def mass(self) -> str:
        return self.output.split("_")[0]


CLAIMS = (
    Claim("sprung mass velocity", "body_vel", "Figs 5-6", 1.5, 1.8, 16.0, "more than", "more than 16%"),
    Claim("sprung mass displacement", "body_disp", "Figs 5-6", 1.1, 1.4, 21.0, "about", "21%"),
    Claim("unsprung mass velocity", "wheel_vel", "Figs 7-8", 1.2, 1.5, 20.0, "more than", "greater than 20%"),
    Claim("unsprung mass displacement", "wheel_disp", "Figs 7-8", 0.6, 0.8, 25.0, "about", "25%"),
    Claim("seat velocity", "seat_vel", "Figs 9-10", 1.5, 1.8, 16.0, "more than", "more than 16%"),
    Claim("seat displacement", "seat_disp", "Figs 9-10", 1.0, 1.25, 20.0, "about", "20%"),
)


def change_of_ev(ice_s: float, ev_s: float) -> float:
    """(EV - ICE) / EV [%]: the paper's convention; its six percentages all follow from its own
    times this way (0.3 / 1.8 = 16.7% "more than 16%", 0.3 / 1.4 = 21%, ...)."""
    return 100.0 * (ev_s - ice_s) / ev_s


def change_of_ice(ice_s: float, ev_s: float) -> float:
    """(EV - ICE) / ICE [%], the usual convention (the paper's 1.5 -> 1.8 s is 20% this way)."""
    return 100.0 * (ev_s - ice_s) / ice_s


def change_tolerance_pct(claim: Claim) -> float:
    """Points [%] an "about X%" change may miss X by: the largest shift of (EV - ICE) / EV when
    each of the paper's times moves by up to TIME_RESOLUTION_S (6-11 points for its times; exact at
    the four corners, where this monotonic function's extremes lie), plus CHANGE_ROUNDING_PCT: a
    pair of times that reproduces the paper's cannot fail its change."""
    d, base = TIME_RESOLUTION_S, change_of_ev(claim.ice_s, claim.ev_s)
    shift = max(abs(change_of_ev(claim.ice_s + a, claim.ev_s + b) - base) for a in (-d, d) for b in (-d, d))
    return shift + CHANGE_ROUNDING_PCT


@dataclass(frozen=True)
class CriterionResult:
    """One criterion on a claim [s]; error: the cars' larger |testbed - paper| / paper [-]."""

    criterion: Criterion = json_field(omit=True)
    description: str = json_field(key="criterion", default="")
    ice_s: float = math.nan
    ev_s: float = math.nan
    error: float = math.nan
    reproduces: bool = False


@dataclass(frozen=True)
class ClaimResult:
    """A claim checked: the primary (2%) and closest criterion on the reference (*_mujoco: their
    (ICE, EV) [s] on MuJoCo), every candidate (primary first), the testbed's (EV - ICE) / EV [%]
    under the primary, and the points [%] an "about" change may miss by (nan for "more than")."""

    claim: Claim
    change_pct: float = json_field(key="change_pct_testbed")
    change_holds: bool = False
    ev_slower: bool = False
    primary_mujoco: tuple = json_field(key="primary_mujoco_s", default=())
    closest_mujoco: tuple = json_field(key="closest_mujoco_s", default=())
    candidates: tuple = ()
    primary: CriterionResult = json_field(view=attrgetter("description"), default=None)
    closest: CriterionResult = json_field(view=attrgetter("description"), default=None)
    change_tolerance_pct: float = json_field(omit=True, default=math.nan)

    @property
    def reproduced_by(self) -> tuple:
        return tuple(c for c in self.candidates if c.reproduces)


def candidate_criteria(claim: Claim, runs: Mapping) -> list[Criterion]:
    """BANDS x RELATIVE_TO on the claimed output (and a displacement's spring deflection below it), on
    the road step and a force step on that mass where run; the 2% road step on the output first."""
    inputs = [i for i in ("road", claim.mass) if all((i, v) in runs for v in VEHICLES)]
    outputs = [claim.output] + ([DEFLECTION_BELOW[claim.output]] if claim.output in DEFLECTION_BELOW else [])
    found = [Criterion("road", claim.output, PRIMARY_BAND, "final")]
    for step_input in inputs:
        for output in outputs:
            if all(output in runs[(step_input, v)].reference for v in VEHICLES):
                found += [c for band in BANDS for rel in RELATIVE_TO
                          if (c := Criterion(step_input, output, band, rel)) not in found]
    return found


def check_claim(claim: Claim, runs: Mapping) -> ClaimResult:
    """``claim`` against the step runs ((input, vehicle) -> StepRun)."""
    scored, seen, paper = [], set(), (claim.ice_s, claim.ev_s)
    for c in candidate_criteria(claim, runs):
        times = evaluate(c, runs)
        key = tuple(round(t, 9) for t in times)  # the same numbers under another name: keep the first
        if key in seen:
            continue
        seen.add(key)
        errors = [abs(t - p) / p if math.isfinite(t) else math.inf for t, p in zip(times, paper)]
        within = all(math.isfinite(t) and abs(t - p) <= TIME_RESOLUTION_S + 1e-12
                     for t, p in zip(times, paper))
        to_zero = all(runs[(c.input, v)].finals[c.output] == 0.0 for v in VEHICLES)
        scored.append(CriterionResult(criterion=c, description=c.describe(returns_to_zero=to_zero),
                                      ice_s=float(times[0]), ev_s=float(times[1]), error=max(errors),
                                      reproduces=within))
    primary = scored[0]
    closest = min(scored, key=lambda c: c.error)  # first of equals: the primary wins ties
    change = change_of_ev(primary.ice_s, primary.ev_s)
    more = claim.change_kind == "more than"  # the paper's own "greater than 20%" is exactly 20% of its times
    tolerance = math.nan if more else change_tolerance_pct(claim)
    holds = change >= claim.change_pct if more else abs(change - claim.change_pct) <= tolerance
    return ClaimResult(
        claim=claim, primary=primary, primary_mujoco=evaluate(primary.criterion, runs, source="engine"),
        closest=closest, closest_mujoco=evaluate(closest.criterion, runs, source="engine"),
        candidates=tuple(scored), change_pct=change, change_holds=bool(holds),
        ev_slower=bool(primary.ev_s > primary.ice_s), change_tolerance_pct=tolerance)
