"""The paper's analysis, ICE against EV, in the linear reference and in MuJoCo (plain data).

Kulkarni, Ranjha, Kapoor, Proc IMechE Part D, 2017 (DOI 10.1177/0954407017727165); see
the project's paper notes for the clean form of its model, Table 2 and its claims.

Parts, each a function returning dataclasses / dicts of numbers and arrays, no plotting:
  derived_constants   Table 2, the coil spring (eqs 1-3), the eq 4 damping misprint
  step_runs           road step and a step force on each mass, MuJoCo and reference (Figs 5-10)
  check_claims        every settling-time claim against a documented set of criteria
  bode / bode_checks  the frequency response of Figure 11 and the paper's Bode claims
  conclusion_checks   "EV slightly harsher but within the comfortable range", with numbers
  road_grid           ISO 2631-1 comfort, road holding, working space on ISO 8608 roads
  mass_sweep          the same metrics over the unsprung mass (the paper's question)
:func:`analyse` runs them all for a :class:`PaperConfig`.
"""

from __future__ import annotations

import math
import multiprocessing
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field

import numpy as np

import linear_ref
from linear_ref import (
    PRESETS, QuarterCarParams, coil_spring_rate, frequency_response, modes, paper_eq4_damping,
    sprung_damping_from_table, step_metrics,
)
from qc_mujoco import compare, runner, scenarios
from qc_mujoco.compare import DISPLACEMENTS, LIFT_OFF_GAP_M
from qc_mujoco.report import Progress
from qc_mujoco.standards import iso2631

VEHICLES = ("ice", "ev")
MASS_NAMES = {"body": "sprung mass", "wheel": "unsprung mass", "seat": "seat"}
# Step inputs: the road step (the paper's pothole, "Xr equal to 1") and a step force on each
# mass (the other reading of its "step loads ... sprung, unsprung and driver's seat").
STEP_INPUTS = ("road", "body", "wheel", "seat")
STEP_INPUT_LABELS = {"road": "road step", "body": "force step on the sprung mass",
                     "wheel": "force step on the unsprung mass", "seat": "force step on the seat"}

# The paper's ride-comfort bands [Hz] (its Bode-plot section).
PAPER_BANDS_HZ = (
    ("comfortable", 1.0, 1.5), ("harsh", 2.0, 5.0), ("abdominal injuries", 5.0, 7.0),
    ("spinal injuries", 7.0, 18.0), ("head and neck", 18.0, math.inf),
)
COMFORT_BAND_HZ = (1.0, 1.5)
BODE_OUTPUTS = ("seat_disp", "body_disp", "wheel_disp")  # per m of road displacement
BODE_OUTPUT = "seat_disp"  # the testbed's reading of Figure 11: what the driver feels
MAGNITUDE_LIMIT_DB = 10.0  # the paper: "less than 10 dB" in 1-1.5 Hz
# "Slightly": 1 dB is 12% in amplitude, well inside one ISO 2631-1 Annex C reaction band
# (those step by a factor ~2, 6 dB); the same bound, as a ratio 10^(1/20) = 1.12, reads
# "slightly" for a_w.
SLIGHT_DB = 1.0
SLIGHT_PHASE_DEG = 10.0  # a tenth of the phase swing across one mode (~180 deg) is "slight"
# "Elsewhere" the magnitudes are compared only where both gains are above this: at -20 dB a
# response is a tenth of the road's; beyond ~15 Hz both fall to -30 dB and below, where a
# few dB between two negligible responses say nothing about the ride.
SIGNIFICANT_GAIN_DB = -20.0

# Coil spring of eqs 1-3 (the paper's numbers).
COIL = {"wire_diameter": 0.014, "coil_radius": 0.060, "n_coils": 5, "shear_modulus": 79.3e9}

# Settling criteria searched for every claim (see Criterion): bands as fractions.
BANDS = (0.01, 0.02, 0.05)  # 2% and 5% are the textbook bands, 1% the common tight one
PRIMARY_BAND = 0.02
RELATIVE_TO = ("final", "peak")
# The paper quotes times to 0.1 s (1.25 s once) read off its plots: agreement within half
# that step is all its text allows.
TIME_RESOLUTION_S = 0.05
# An "about X%" change holds within change_tolerance_pct(claim): how far moving both of the
# paper's times by up to TIME_RESOLUTION_S moves its (EV - ICE) / EV, plus the 0.5 point of
# its rounding to whole percent. The same tolerance the times themselves are held to: a pair
# of times that reproduces the paper's cannot fail its change, whatever the claim's times.
CHANGE_ROUNDING_PCT = 0.5
# The paper's states x2, x4, x6 are the relative displacements below each mass: the
# alternative output searched for a displacement claim.
DEFLECTION_BELOW = {"seat_disp": "seat_defl", "body_disp": "susp_defl", "wheel_disp": "tyre_defl"}


# --- configuration ----------------------------------------------------------------------


@dataclass(frozen=True)
class PaperConfig:
    """What ``analyse`` runs. Times [s], speeds [m/s], masses [kg], forces [N]."""

    step_duration: float = 5.0  # every response settles within 1% by ~1.6 s
    step_height: float = 0.1  # the paper's 100 mm pothole as an upward step; plotted per metre
    step_force: float = -1000.0  # a 1 kN load step (downward) on one mass
    sine_freqs_hz: tuple = (0.5, 1.0, 1.25, 1.5, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0)  # MuJoCo Bode points
    sine_height: float = 0.01  # [m] small: the kinematic road is linear anyway
    road_classes: tuple = ("A", "B", "C", "D")
    speeds: tuple = (10.0, 20.0, 30.0)
    road_duration: float = 10.0
    seed: int = 0  # one road per class, the same for every car and speed
    sweep_masses: tuple = (30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0)  # MuJoCo and reference
    sweep_reference_masses: tuple = tuple(np.arange(30.0, 100.01, 2.5))  # reference only (cheap)
    sweep_class: str = "C"  # an average road ...
    sweep_speed: float = 20.0  # ... at 72 km/h
    sweep_vehicles: tuple = ("ice", "ev")  # the unsprung mass swept on each car's body
    jobs: int = 2  # worker processes for the ISO-road runs (this machine has 2 cores)


FULL = PaperConfig()
# A reduced configuration for tests: one road, two masses, short runs (~10 s in all).
QUICK = PaperConfig(sine_freqs_hz=(1.0, 5.0), road_classes=("A",), speeds=(20.0,), road_duration=2.0,
                    sweep_masses=(40.0, 80.0), sweep_reference_masses=(40.0, 60.0, 80.0),
                    sweep_vehicles=("ice",), jobs=1)


# --- Table 2 and derived constants ------------------------------------------------------


def derived_constants() -> dict:
    """Table 2 and the numbers derived from it: the coil spring of eqs 1-3, the eq 4
    damping as printed and as Table 2 used it, the seat constants, and the modes."""
    ice, ev = PRESETS["ice"], PRESETS["ev"]
    out = {
        "table2": {name: p.to_dict() for name, p in PRESETS.items()},
        "coil": dict(COIL, k_eqs_1_3=coil_spring_rate(**COIL), k_table2=ice.k_susp),
        "damping": {},
        "seat": {"k_seat_over_k_susp": ice.k_seat / ice.k_susp,
                 "zeta_seat_on_body": ice.c_seat / (2.0 * math.sqrt(ice.k_seat * ice.m_seat))},
        "modes": {},
    }
    for name, p in (("ice", ice), ("ev", ev)):
        rule = sprung_damping_from_table(p.k_susp, p.m_body, p.m_seat)
        out["damping"][name] = {
            "eq4_printed": paper_eq4_damping(p.k_susp, p.m_body),  # sqrt(Ks Ms) / sqrt(2)
            "sqrt_ks_ms_plus_mds": rule,
            "table2": p.c_susp,
            # c = sqrt(k m) is zeta = 0.5 on m = Ms + Mds; the printed eq 4 is zeta = 0.35 on Ms.
            "zeta_table2": p.c_susp / (2.0 * math.sqrt(p.k_susp * (p.m_body + p.m_seat))),
        }
        found = modes(p)
        out["modes"][name] = [{"label": lab, "freq_hz": float(f), "damping_ratio": float(z)}
                              for lab, f, z in zip(found.labels, found.freqs_hz, found.damping_ratios)]
    return out


# --- step responses (Figures 5-10) ------------------------------------------------------


@dataclass(frozen=True)
class StepRun:
    """One step input on one car, MuJoCo beside the reference, on t (N,) [s].

    engine, reference: channel name -> (N,) in SI units; finals: name -> the analytic value
    each channel settles to (DC gain x amplitude); amplitude: the step [m or N];
    verdict and max_nrmse: the runner's comparison (worst displacement NRMSE); timestep:
    the MuJoCo run's [s].
    """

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


def _final_values(params: QuarterCarParams, step_input: str, amplitude: float) -> dict:
    name = "road_disp" if step_input == "road" else f"{step_input}_force"
    dc = frequency_response(params, [0.0], input=name)
    # The DC solve leaves ~1e-14 of rounding where the gain is exactly 0 (velocities,
    # accelerations, the deflections of a road step); real gains here are >= 1e-6 per unit.
    return {out: 0.0 if abs(g) < 1e-9 else float(g) * amplitude
            for out, g in zip(dc.output_names, dc.H[0].real)}


def step_runs(config: PaperConfig = FULL, *, progress: bool = True) -> dict:
    """(input, vehicle) -> StepRun for the road step and a force step on each mass."""
    bar = Progress(len(STEP_INPUTS) * len(VEHICLES), "step responses", enabled=progress)
    out = {}
    for step_input in STEP_INPUTS:
        for vehicle in VEHICLES:
            if step_input == "road":
                amplitude = config.step_height
                scenario = scenarios.make("road_step", height=amplitude, duration=config.step_duration)
            else:
                amplitude = config.step_force
                scenario = scenarios.make("force_step", target=step_input, force=amplitude,
                                          duration=config.step_duration)
            result = runner.run(vehicle, scenario)
            c = result.comparison
            out[(step_input, vehicle)] = StepRun(
                vehicle=vehicle, input=step_input, amplitude=amplitude, t=result.t,
                engine=dict(result.engine.channels), reference=dict(result.reference),
                finals=_final_values(result.params, step_input, amplitude), verdict=c.verdict,
                max_nrmse=max(c.channels[n].nrmse for n in DISPLACEMENTS), timestep=float(result.timestep))
            bar.step(f"{step_input} {vehicle}")
    return out


# --- settling criteria and the claims table ---------------------------------------------


@dataclass(frozen=True)
class Criterion:
    """A settling-time rule: the last time |y - final| exceeds band x reference.

    input: which step run ("road" or a mass the force acts on); output: the channel;
    relative_to "final": the reference is |final value|, or |peak| when the final value is
    zero (linear_ref.step_metrics; for these responses also MATLAB stepinfo's "2% of the
    peak error", since a displacement's largest error is its initial one); "peak": the
    reference is |peak value| (settling relative to the peak).
    """

    input: str
    output: str
    band: float
    relative_to: str = "final"

    def describe(self, returns_to_zero: bool = False) -> str:
        """In words; ``returns_to_zero``: the output's final value is 0 (a velocity), where
        both rules are relative to the peak."""
        if returns_to_zero:
            ref = "of peak (final value 0)"
        else:
            ref = "of final value" if self.relative_to == "final" else "of peak value"
        return f"{STEP_INPUT_LABELS[self.input]}, {self.output}, {self.band:.0%} {ref}"


def settling_time(t, y, *, band: float, final: float, relative_to: str = "final") -> float:
    """Settling time [s] of y (N,) on t (N,) to ``final`` under a Criterion's rule; nan if
    still outside the band at the end."""
    if relative_to not in RELATIVE_TO:
        raise ValueError(f"relative_to must be one of {', '.join(RELATIVE_TO)}, got {relative_to!r}")
    m = step_metrics(t, y, band=band, final_value=final)
    if relative_to == "final" or math.isnan(m.overshoot):  # nan overshoot: returns to 0, already peak-relative
        return m.settling_time
    # band x |peak| expressed as a band on |final| for step_metrics.
    scaled = band * abs(m.peak) / abs(final)
    if not scaled < 1.0:
        raise ValueError(f"band {band} of peak {m.peak:.4g} exceeds the final value {final:.4g}")
    return step_metrics(t, y, band=scaled, final_value=final).settling_time


def evaluate(criterion: Criterion, runs: Mapping, *, source: str = "reference") -> tuple[float, float]:
    """(ICE, EV) settling times [s] under ``criterion``, from the reference or the engine."""
    times = []
    for vehicle in VEHICLES:
        run = runs[(criterion.input, vehicle)]
        series = run.reference if source == "reference" else run.engine
        times.append(settling_time(run.t, series[criterion.output], band=criterion.band,
                                   final=run.finals[criterion.output], relative_to=criterion.relative_to))
    return times[0], times[1]


@dataclass(frozen=True)
class Claim:
    """One settling claim of the paper: the response, its times [s] and the change it states."""

    response: str
    output: str
    figures: str
    ice_s: float
    ev_s: float
    change_pct: float
    change_kind: str  # "more than" or "about"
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
    """(EV - ICE) / EV [%]: the paper's convention; its six percentages all follow from its
    own times this way (0.3 / 1.8 = 16.7% "more than 16%", 0.3 / 1.4 = 21%, ...)."""
    return 100.0 * (ev_s - ice_s) / ev_s


def change_of_ice(ice_s: float, ev_s: float) -> float:
    """(EV - ICE) / ICE [%]: the usual convention (the paper's 1.5 -> 1.8 s is 20% this way)."""
    return 100.0 * (ev_s - ice_s) / ice_s


def change_tolerance_pct(claim: Claim) -> float:
    """Points [%] an "about X%" change may miss X by: the largest shift of (EV - ICE) / EV
    when each of the paper's times moves by up to TIME_RESOLUTION_S (to first order
    100 d (1/EV + ICE/EV^2), 6-11 points for the paper's times; taken exactly at the four
    corners, where the extremes of this monotonic function lie), plus CHANGE_ROUNDING_PCT."""
    d, base = TIME_RESOLUTION_S, change_of_ev(claim.ice_s, claim.ev_s)
    shift = max(abs(change_of_ev(claim.ice_s + a, claim.ev_s + b) - base) for a in (-d, d) for b in (-d, d))
    return shift + CHANGE_ROUNDING_PCT


@dataclass(frozen=True)
class CriterionResult:
    criterion: Criterion
    ice_s: float
    ev_s: float
    error: float  # max over the cars of |testbed - paper| / paper [-]
    reproduces: bool  # both cars within TIME_RESOLUTION_S of the paper
    description: str = ""  # the criterion in words


@dataclass(frozen=True)
class ClaimResult:
    """A claim checked: the 2% criterion, the closest of the searched ones, the change.

    primary, closest: CriterionResult (reference); primary_mujoco: (ICE, EV) [s] of the
    2% criterion on the MuJoCo responses; candidates: every criterion searched;
    change_pct: the testbed's change under the 2% criterion, (EV - ICE) / EV [%].
    """

    claim: Claim
    primary: CriterionResult
    primary_mujoco: tuple
    closest: CriterionResult
    closest_mujoco: tuple
    candidates: tuple
    change_pct: float
    change_holds: bool
    ev_slower: bool
    change_tolerance_pct: float = math.nan  # "about": change_tolerance_pct(claim); "more than": nan

    @property
    def reproduced_by(self) -> tuple:
        return tuple(c for c in self.candidates if c.reproduces)


def candidate_criteria(claim: Claim, runs: Mapping) -> list[Criterion]:
    """The documented set searched for ``claim``: BANDS x RELATIVE_TO on the claimed output
    and, for a displacement, the deflection of the spring below that mass (the paper's own
    states x2, x4, x6), each for the road step and for a force step on that mass (where
    those runs exist). The 2% road-step criterion on the claimed output comes first."""
    inputs = [i for i in ("road", claim.mass) if all((i, v) in runs for v in VEHICLES)]
    outputs = [claim.output] + ([DEFLECTION_BELOW[claim.output]] if claim.output in DEFLECTION_BELOW else [])
    found = [Criterion("road", claim.output, PRIMARY_BAND, "final")]
    for step_input in inputs:
        for output in outputs:
            if not all(output in runs[(step_input, v)].reference for v in VEHICLES):
                continue
            for band in BANDS:
                for rel in RELATIVE_TO:
                    c = Criterion(step_input, output, band, rel)
                    if c not in found:
                        found.append(c)
    return found


def _score(criterion: Criterion, times: tuple, claim: Claim, runs: Mapping) -> CriterionResult:
    paper = (claim.ice_s, claim.ev_s)
    errors = [abs(t - p) / p if math.isfinite(t) else math.inf for t, p in zip(times, paper)]
    within = all(math.isfinite(t) and abs(t - p) <= TIME_RESOLUTION_S + 1e-12 for t, p in zip(times, paper))
    to_zero = all(runs[(criterion.input, v)].finals[criterion.output] == 0.0 for v in VEHICLES)
    return CriterionResult(criterion, float(times[0]), float(times[1]), max(errors), within,
                           criterion.describe(returns_to_zero=to_zero))


def check_claim(claim: Claim, runs: Mapping) -> ClaimResult:
    """Check one claim against the runs ((input, vehicle) -> StepRun)."""
    scored, seen = [], set()
    for criterion in candidate_criteria(claim, runs):
        times = evaluate(criterion, runs)
        key = tuple(round(t, 9) for t in times)  # the same numbers under another name: keep the first
        if key in seen:
            continue
        seen.add(key)
        scored.append(_score(criterion, times, claim, runs))
    primary = scored[0]
    closest = min(scored, key=lambda c: c.error)  # first of equals: the primary wins ties
    change = change_of_ev(primary.ice_s, primary.ev_s)
    tolerance = math.nan
    if claim.change_kind == "more than":
        # At least the bound: the paper's own "greater than 20%" is exactly 20% of its times.
        holds = change >= claim.change_pct
    else:
        tolerance = change_tolerance_pct(claim)
        holds = abs(change - claim.change_pct) <= tolerance
    return ClaimResult(
        claim=claim, primary=primary, primary_mujoco=evaluate(primary.criterion, runs, source="engine"),
        closest=closest, closest_mujoco=evaluate(closest.criterion, runs, source="engine"),
        candidates=tuple(scored), change_pct=change, change_holds=bool(holds),
        ev_slower=bool(primary.ev_s > primary.ice_s), change_tolerance_pct=tolerance)


def check_claims(runs: Mapping, claims: Sequence[Claim] = CLAIMS) -> list[ClaimResult]:
    return [check_claim(c, runs) for c in claims]


# --- Bode plot (Figure 11) --------------------------------------------------------------


def bode_grid() -> np.ndarray:
    """0.1-50 Hz, logarithmic, plus 1 mHz steps through the 1-1.5 Hz band (F,) [Hz]; fine
    enough to unwrap the phase (the fastest swing, the wheel mode, spans ~40 points)."""
    return np.unique(np.concatenate([np.geomspace(0.1, 50.0, 800), np.linspace(*COMFORT_BAND_HZ, 501)]))


def bode(freqs_hz=None) -> dict:
    """vehicle -> {"freqs_hz": (F,), output: {"magnitude_db": (F,), "phase_deg": (F,)}} for
    BODE_OUTPUTS per m of road displacement (the exact linear reference)."""
    freqs = bode_grid() if freqs_hz is None else np.asarray(freqs_hz, dtype=float)
    out = {}
    for vehicle in VEHICLES:
        fr = frequency_response(PRESETS[vehicle], freqs, input="road_disp")
        out[vehicle] = {"freqs_hz": freqs}
        for name in BODE_OUTPUTS:
            out[vehicle][name] = {"magnitude_db": fr.magnitude_db(name), "phase_deg": fr.phase_deg(name)}
    return out


def _first_crossing(freqs, phase, level=-180.0) -> float:
    below = np.flatnonzero(phase <= level)
    if below.size == 0:
        return math.nan
    k = below[0]
    if k == 0:
        return float(freqs[0])
    f0, f1, p0, p1 = freqs[k - 1], freqs[k], phase[k - 1], phase[k]
    return float(f0 + (f1 - f0) * (level - p0) / (p1 - p0))


def bode_checks(bode_data: Mapping, output: str = BODE_OUTPUT) -> dict:
    """The paper's Bode claims for ``output`` with numbers, per car and EV - ICE."""
    out = {"output": output, "band_hz": COMFORT_BAND_HZ, "vehicles": {}}
    for vehicle in VEHICLES:
        d = bode_data[vehicle]
        f, mag, ph = d["freqs_hz"], d[output]["magnitude_db"], d[output]["phase_deg"]
        band = (f >= COMFORT_BAND_HZ[0]) & (f <= COMFORT_BAND_HZ[1])
        k = int(np.argmax(mag))
        out["vehicles"][vehicle] = {
            "phase_min_deg": float(ph[band].min()), "phase_max_deg": float(ph[band].max()),
            "crosses_minus_180_in_band": bool(np.any(ph[band] <= -180.0)),
            "minus_180_at_hz": _first_crossing(f, ph),
            "magnitude_max_db": float(mag[band].max()), "magnitude_min_db": float(mag[band].min()),
            "peak_db": float(mag[k]), "peak_hz": float(f[k]),
        }
    ice, ev = bode_data["ice"], bode_data["ev"]
    f = ice["freqs_hz"]
    band = (f >= COMFORT_BAND_HZ[0]) & (f <= COMFORT_BAND_HZ[1])
    dmag = ev[output]["magnitude_db"] - ice[output]["magnitude_db"]
    dph = ev[output]["phase_deg"] - ice[output]["phase_deg"]
    # Elsewhere: over the bands the paper names (1-18 Hz); beyond, both gains are tens of
    # dB down and a dB difference between two negligible responses says nothing. Within
    # them the magnitude is compared only where both gains exceed SIGNIFICANT_GAIN_DB (near
    # 18 Hz they are ~-31 / -37 dB); the phase over the whole range.
    rest = (f >= PAPER_BANDS_HZ[0][1]) & (f <= PAPER_BANDS_HZ[-1][1])
    loud = rest & (np.minimum(ev[output]["magnitude_db"], ice[output]["magnitude_db"]) > SIGNIFICANT_GAIN_DB)
    k = np.flatnonzero(loud)[int(np.argmax(np.abs(dmag[loud])))]
    j = np.flatnonzero(rest)[int(np.argmax(np.abs(dph[rest])))]
    above = f[loud]
    out["difference"] = {
        "band_max_abs_db": float(np.abs(dmag[band]).max()), "band_max_abs_deg": float(np.abs(dph[band]).max()),
        "range_hz": (PAPER_BANDS_HZ[0][1], PAPER_BANDS_HZ[-1][1]),
        "significant_gain_db": SIGNIFICANT_GAIN_DB, "significant_hz": (float(above.min()), float(above.max())),
        "max_abs_db": float(abs(dmag[k])), "max_abs_db_at_hz": float(f[k]),
        "max_abs_deg": float(abs(dph[j])), "max_abs_deg_at_hz": float(f[j]),
    }
    v = out["vehicles"]
    out["holds"] = {
        "no_minus_180_crossover_in_band": not any(v[n]["crosses_minus_180_in_band"] for n in VEHICLES),
        "magnitude_below_10db_in_band": all(v[n]["magnitude_max_db"] < MAGNITUDE_LIMIT_DB for n in VEHICLES),
        "ev_differs_slightly_in_band": (out["difference"]["band_max_abs_db"] <= SLIGHT_DB
                                        and out["difference"]["band_max_abs_deg"] <= SLIGHT_PHASE_DEG),
        # "The small change for the EV only occurred in the 1-1.5 Hz range": nowhere in
        # 1-18 Hz may it differ by more than slightly.
        "ev_differs_only_in_band": (out["difference"]["max_abs_db"] <= SLIGHT_DB
                                    and out["difference"]["max_abs_deg"] <= SLIGHT_PHASE_DEG),
    }
    return out


def fit_sine(t, y, freq_hz: float) -> complex:
    """Complex amplitude A of y ~ Re(A e^{j 2 pi f t}) + c by least squares (N,) -> A."""
    w = 2.0 * np.pi * freq_hz
    basis = np.column_stack([np.cos(w * t), -np.sin(w * t), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return complex(a, b)


SINE_SETTLE_S = 3.0  # the slowest mode (body, ~2 Hz, zeta ~0.3) decays e^-11 in 3 s


def sine_gains(config: PaperConfig = FULL, *, progress: bool = True) -> dict:
    """MuJoCo's (and its run reference's) gain of BODE_OUTPUT per road displacement from
    kinematic sine runs: vehicle -> {"freqs_hz", "engine", "reference"} (complex (F,)),
    "dev_db", "dev_deg": the largest |MuJoCo - reference| in magnitude [dB] and phase [deg].

    Fitted over whole periods after SINE_SETTLE_S; the mocap road holds each sample for a
    step (zero-order hold), a delay of dt/2 both runs share (-0.36 deg at 20 Hz per 0.1 ms).
    """
    freqs = tuple(config.sine_freqs_hz)
    bar = Progress(len(freqs) * len(VEHICLES), "Bode points (MuJoCo sines)", enabled=progress)
    out = {}
    for vehicle in VEHICLES:
        eng, ref = [], []
        for f in freqs:
            periods = max(4, math.ceil(2.0 * f))  # at least 2 s of fit, whole periods
            scenario = scenarios.make("sine", height=config.sine_height, frequency=f,
                                      duration=SINE_SETTLE_S + periods / f)
            r = runner.run(vehicle, scenario)
            keep = r.t >= r.t[-1] - periods / f
            road = fit_sine(r.t[keep], r.road[keep], f)
            eng.append(fit_sine(r.t[keep], r.engine.channels[BODE_OUTPUT][keep], f) / road)
            ref.append(fit_sine(r.t[keep], r.reference[BODE_OUTPUT][keep], f) / road)
            bar.step(f"{vehicle} {f:g} Hz")
        eng, ref = np.array(eng), np.array(ref)
        ratio = eng / ref
        out[vehicle] = {"freqs_hz": np.array(freqs), "engine": eng, "reference": ref,
                        "dev_db": float(np.max(np.abs(20.0 * np.log10(np.abs(ratio))))),
                        "dev_deg": float(np.max(np.abs(np.degrees(np.angle(ratio)))))}
    return out


# --- ride comfort, road holding, working space ------------------------------------------


@dataclass(frozen=True)
class RoadMetrics:
    """Metrics of one record over its measured window.

    a_w [m/s^2]: Wk-weighted RMS seat acceleration (ISO 2631-1); crest_factor [-];
    vdv [m/s^1.75] (meaningful where vdv_needed: crest factor above 9); reaction: Annex C;
    dtl_ratio [-]: RMS dynamic tyre load / static load; lift_off_s [s]: time in the window
    the tyre is off the road (MuJoCo: engine_lift_off_time; reference:
    reference_lift_off_time);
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


def reference_lift_off_time(t, tyre_force, static_load: float) -> float:
    """Time [s] during which static_load + tyre_force (N,) < 0: the linear tyre would pull."""
    dt = float(t[1] - t[0])
    return float(np.count_nonzero(static_load + np.asarray(tyre_force) < 0.0) * dt)


def engine_lift_off_time(t, in_contact, gap, start: float = 0.0, lift_off_gap: float = LIFT_OFF_GAP_M) -> float:
    """Time [s] at t >= start that the engine's tyre is out of contact in a flight whose
    tread rises more than lift_off_gap [m] above the road (compare.contact_diagnostics'
    rule: shorter separations are contact chatter), on (N,) t, in_contact, gap."""
    t = np.asarray(t, dtype=float)
    real = compare.flight_segments(in_contact, gap, lift_off_gap=lift_off_gap).airborne_mask(t.size)
    return float(np.count_nonzero(real & (t >= start)) * float(t[1] - t[0]))


def road_metrics(t, *, seat_acc, tyre_force, susp_defl, static_load: float, start: float = 0.0,
                 lift_off_s: float | None = None) -> RoadMetrics:
    """RoadMetrics of (N,) records on a uniform t (N,) [s], measured from ``start`` [s].

    The Wk filter runs over the whole record from rest (the car starts in equilibrium on a
    flat lead-in); the metrics use t >= start. lift_off_s: the engine's airborne time over
    the same window (engine_lift_off_time), or None for the reference rule
    (reference_lift_off_time).
    """
    t = np.asarray(t, dtype=float)
    fs = 1.0 / float(t[1] - t[0])
    window = t >= start
    aw = iso2631.wk_filter(np.asarray(seat_acc, dtype=float), fs)[window]
    a_w = iso2631.weighted_rms(aw, fs, weighted=True)
    cf = iso2631.crest_factor(aw, fs, weighted=True)
    tyre = np.asarray(tyre_force, dtype=float)[window]
    susp = np.asarray(susp_defl, dtype=float)[window]
    return RoadMetrics(
        a_w=a_w, crest_factor=cf, vdv=iso2631.vdv(aw, fs, weighted=True),
        vdv_needed=bool(cf > iso2631.CREST_FACTOR_LIMIT), reaction=iso2631.comfort_reaction(a_w),
        dtl_ratio=float(np.sqrt(np.mean(tyre**2)) / static_load),
        lift_off_s=reference_lift_off_time(t[window], tyre, static_load) if lift_off_s is None else float(lift_off_s),
        susp_peak_m=float(np.abs(susp).max()), susp_rms_m=float(np.sqrt(np.mean(susp**2))))


@dataclass(frozen=True)
class RoadCase:
    """One car on one ISO 8608 road in MuJoCo and in the reference."""

    vehicle: str
    road_class: str
    speed: float
    m_wheel: float
    m_body: float
    engine: RoadMetrics
    reference: RoadMetrics
    verdict: str
    max_nrmse: float  # worst displacement NRMSE, engine vs reference
    timestep: float
    start_s: float  # the metrics' window start: the wheel's footprint past the fade-in
    wall_s: float


ROAD_TAPER_M = scenarios.ISO_ROAD_TAPER_M  # an iso_road is flat to x = 0, then fades in over this


def road_window_start(t, x, radius: float) -> float:
    """The first time [s] on t (N,) the tread centre x (N,) [m] is a wheel radius past the
    fade-in: the rolling wheel (it feels the road within a radius of x) meets only the full
    roughness from then on; 0 if it never is."""
    past = np.flatnonzero(np.asarray(x) >= ROAD_TAPER_M + radius)
    return float(t[past[0]]) if past.size else 0.0


def run_road_case(vehicle: str, road_class: str, speed: float, duration: float, seed: int,
                  params: QuarterCarParams | None = None) -> RoadCase:
    """Run one ISO road in MuJoCo (heightfield) and the reference; summarise both."""
    start_clock = time.perf_counter()
    params = PRESETS[vehicle] if params is None else params
    scenario = scenarios.make("iso_road", road_class=road_class, speed=speed, seed=seed, duration=duration)
    r = runner.run(vehicle, scenario, params=params)
    start = road_window_start(r.t, r.x, params.wheel_radius)
    load = params.static_tyre_load
    eng, ref = r.engine.channels, r.reference
    c = r.comparison
    return RoadCase(
        vehicle=vehicle, road_class=road_class, speed=float(speed), m_wheel=params.m_wheel, m_body=params.m_body,
        engine=road_metrics(r.t, seat_acc=eng["seat_acc"], tyre_force=eng["tyre_force"], susp_defl=eng["susp_defl"],
                            static_load=load, start=start,
                            lift_off_s=engine_lift_off_time(r.t, r.engine.in_contact, r.gap, start)),
        reference=road_metrics(r.t, seat_acc=ref["seat_acc"], tyre_force=ref["tyre_force"],
                               susp_defl=ref["susp_defl"], static_load=load, start=start),
        verdict=c.verdict, max_nrmse=max(c.channels[n].nrmse for n in DISPLACEMENTS),
        timestep=r.timestep, start_s=start, wall_s=time.perf_counter() - start_clock)


def _run_case(kwargs: dict) -> RoadCase:  # module level: picklable for worker processes
    return run_road_case(**kwargs)


def _map_cases(cases: list[dict], *, jobs: int, bar: Progress, label: Callable[[dict], str]) -> list[RoadCase]:
    """run_road_case over ``cases`` (keyword dicts), in ``jobs`` processes, in order."""
    if jobs <= 1 or len(cases) <= 1:
        out = []
        for case in cases:
            out.append(_run_case(case))
            bar.step(label(case))
        return out
    out = [None] * len(cases)
    # spawn: fresh interpreters, no state forked from a parent that has run MuJoCo.
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(_run_case, case): i for i, case in enumerate(cases)}
        for future in as_completed(futures):
            i = futures[future]
            out[i] = future.result()
            bar.step(label(cases[i]))
    return out


def road_grid(config: PaperConfig = FULL, *, progress: bool = True) -> list[RoadCase]:
    """Every car on every road class at every speed (seeded, the same road for all)."""
    cases = [dict(vehicle=v, road_class=c, speed=s, duration=config.road_duration, seed=config.seed)
             for c in config.road_classes for s in config.speeds for v in VEHICLES]
    bar = Progress(len(cases), "ISO 8608 roads", enabled=progress)
    return _map_cases(cases, jobs=config.jobs, bar=bar,
                      label=lambda k: f"{k['vehicle']} {k['road_class']} {k['speed']:g} m/s")


@dataclass(frozen=True)
class SweepResult:
    """The unsprung mass swept on one road: MuJoCo and reference at ``cases``' masses, and
    the reference alone on a finer grid: vehicle -> {"m_wheel": (M,), metric: (M,)}.
    from_grid: per case, True where it is the road grid's own run (the car's own m_wheel on
    the grid's road and speed), reused rather than run again."""

    road_class: str
    speed: float
    cases: list
    reference_line: dict = field(default_factory=dict)
    from_grid: tuple = ()

    @property
    def new_cases(self) -> list:
        """The cases run for the sweep alone (not the grid's)."""
        return [c for c, g in zip(self.cases, self.from_grid or (False,) * len(self.cases)) if not g]


SWEEP_METRICS = ("a_w", "dtl_ratio", "lift_off_s", "susp_peak_m", "susp_rms_m")


def mass_sweep(config: PaperConfig = FULL, *, progress: bool = True, roads: Sequence[RoadCase] = ()) -> SweepResult:
    """m_wheel over config.sweep_masses on each sweep vehicle's body, one road and speed.

    roads: road_grid(config)'s cases; one with the sweep's road, speed and the car's own
    parameters (same duration and seed: the same config) is the same run, and is reused."""
    cases = [dict(vehicle=v, road_class=config.sweep_class, speed=config.sweep_speed,
                  duration=config.road_duration, seed=config.seed, params=PRESETS[v].replace(m_wheel=float(m)))
             for v in config.sweep_vehicles for m in config.sweep_masses]

    def grid_case(k: dict) -> RoadCase | None:
        if k["params"] != PRESETS[k["vehicle"]]:
            return None
        return next((c for c in roads if (c.vehicle, c.road_class, c.speed) == (k["vehicle"], k["road_class"],
                                                                               float(k["speed"]))), None)

    reused = [grid_case(k) for k in cases]
    todo = [k for k, g in zip(cases, reused) if g is None]
    bar = Progress(len(todo), "unsprung-mass sweep", enabled=progress)
    ran = iter(_map_cases(todo, jobs=config.jobs, bar=bar,
                          label=lambda k: f"{k['vehicle']} m_wheel {k['params'].m_wheel:g} kg"))
    done = [next(ran) if g is None else g for g in reused]
    line = {}
    for vehicle in config.sweep_vehicles:
        first = next(c for c in done if c.vehicle == vehicle)
        scenario = scenarios.make("iso_road", road_class=config.sweep_class, speed=config.sweep_speed,
                                  seed=config.seed, duration=config.road_duration)
        t = scenario.time_grid(first.timestep)  # the runs' own grid and road input
        road = scenario.inputs(t, PRESETS[vehicle].wheel_radius).road
        rows = []
        for m in config.sweep_reference_masses:
            p = PRESETS[vehicle].replace(m_wheel=float(m))
            ref = linear_ref.simulate(p, t, road=road, hold=scenario.hold)
            rows.append(road_metrics(t, seat_acc=ref["seat_acc"], tyre_force=ref["tyre_force"],
                                     susp_defl=ref["susp_defl"], static_load=p.static_tyre_load, start=first.start_s))
        line[vehicle] = {"m_wheel": np.array(config.sweep_reference_masses, dtype=float)}
        line[vehicle].update({k: np.array([getattr(r, k) for r in rows]) for k in SWEEP_METRICS})
    return SweepResult(config.sweep_class, float(config.sweep_speed), done, line,
                       from_grid=tuple(g is not None for g in reused))


# --- the conclusion ---------------------------------------------------------------------


def paper_band(freq_hz: float) -> str:
    """The paper's comfort band a frequency [Hz] lies in, or "between bands"."""
    for name, lo, hi in PAPER_BANDS_HZ:
        if lo <= freq_hz < hi:
            return name
    return "below 1 Hz" if freq_hz < PAPER_BANDS_HZ[0][1] else "between bands"


def conclusion_checks(checks: Mapping, constants: Mapping, roads: Sequence[RoadCase]) -> dict:
    """"The EV ride is slightly harsher but within the comfortable range", checked three
    ways: the Bode peak of the seat, ISO 2631-1 a_w on the ISO roads, and where the
    resonances lie among the paper's own comfort bands.

    The ISO 2631-1 flags use MuJoCo's a_w: it models the tyre leaving the road, which the
    linear reference does not, so it holds on every road (where the verdict is "pass" the
    two agree). The reference's ratios are also given on the roads where both cars' runs
    are linear ("linear_roads"), with their own flag."""
    v = checks["vehicles"]
    peak_diff = v["ev"]["peak_db"] - v["ice"]["peak_db"]
    pairs = {}
    for case in roads:
        pairs.setdefault((case.road_class, case.speed), {})[case.vehicle] = case
    ratios = {"reference": [], "engine": []}
    linear_roads, ref_linear = [], []
    ev_reactions = []
    for key, both in sorted(pairs.items()):
        if set(both) != set(VEHICLES):
            continue
        for source in ratios:
            ratios[source].append(getattr(both["ev"], source).a_w / getattr(both["ice"], source).a_w)
        if all(both[n].verdict != "nonlinear" for n in VEHICLES):
            linear_roads.append(key)
            ref_linear.append(ratios["reference"][-1])
        ev_reactions.append((key, both["ev"].engine.a_w, both["ev"].engine.reaction))
    body_mode = {n: next(m["freq_hz"] for m in constants["modes"][n] if m["label"] == "body") for n in VEHICLES}
    slight_ratio = 10.0 ** (SLIGHT_DB / 20.0)

    def slightly_harsher(r) -> bool:
        r = np.asarray(r, dtype=float)
        return bool(r.size and np.all((r > 1.0) & (r <= slight_ratio)))

    comfortable_roads = [k for k, a_w, _ in ev_reactions if a_w < iso2631.COMFORT_BANDS[0][1]]
    return {
        "bode_peak_db": {n: v[n]["peak_db"] for n in VEHICLES}, "bode_peak_hz": {n: v[n]["peak_hz"] for n in VEHICLES},
        "bode_peak_diff_db": peak_diff,
        "harsher_bode": bool(0.0 < peak_diff <= SLIGHT_DB),
        "a_w_ratio_ev_over_ice": {s: np.array(r) for s, r in ratios.items()},
        "harsher_iso2631": slightly_harsher(ratios["engine"]),  # MuJoCo, every road
        "linear_roads": linear_roads,
        "a_w_ratio_ev_over_ice_reference_linear": np.array(ref_linear),
        "harsher_iso2631_reference_linear": slightly_harsher(ref_linear),
        "body_mode_hz": body_mode,
        "paper_band_of_peak": {n: paper_band(v[n]["peak_hz"]) for n in VEHICLES},
        "paper_band_of_body_mode": {n: paper_band(body_mode[n]) for n in VEHICLES},
        "comfortable_paper_bands": all(paper_band(v[n]["peak_hz"]) == "comfortable" for n in VEHICLES),
        "ev_reactions": ev_reactions,  # (road, EV a_w MuJoCo, its Annex C reaction)
        "ev_roads_not_uncomfortable": comfortable_roads,
        "comfortable_iso2631": bool(ev_reactions) and len(comfortable_roads) == len(ev_reactions),
    }


# --- everything -------------------------------------------------------------------------


@dataclass(frozen=True)
class PaperAnalysis:
    config: PaperConfig
    constants: dict
    steps: dict
    claims: list
    bode: dict
    bode_checks: dict
    bode_checks_all: dict  # output -> bode_checks for every BODE_OUTPUTS
    sines: dict
    roads: list
    sweep: SweepResult
    conclusion: dict
    wall_s: dict  # part -> seconds


def analyse(config: PaperConfig = FULL, *, progress: bool = True) -> PaperAnalysis:
    """Run every part of the paper's analysis and the testbed's additions."""
    wall = {}
    t0 = time.perf_counter()
    constants = derived_constants()
    steps = step_runs(config, progress=progress)
    claims = check_claims(steps)
    wall["steps"] = time.perf_counter() - t0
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
                         sweep=sweep, conclusion=conclusion, wall_s=wall)
