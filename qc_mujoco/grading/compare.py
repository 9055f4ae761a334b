"""Engine against reference: per-channel error metrics, contact diagnostics, a verdict and the
findings, on plain arrays (dicts of (N,) channels on one time grid)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from qc_mujoco.grading import findings as _text
from qc_mujoco.fileio.formatting import nan_to_zero

# Channels compared (the reference's outputs less tyre_defl, whose road end differs by
# definition: the engine's tread versus the reference's road input), with units.
CHANNEL_UNITS = {
    "seat_disp": "m", "body_disp": "m", "wheel_disp": "m", "seat_vel": "m/s", "body_vel": "m/s",
    "wheel_vel": "m/s", "seat_acc": "m/s^2", "body_acc": "m/s^2", "wheel_acc": "m/s^2",
    "seat_defl": "m", "susp_defl": "m", "tyre_force": "N",
}
DISPLACEMENTS = ("seat_disp", "body_disp", "wheel_disp")
# A separation is lift-off once the tread rises 0.1 mm: 0.5% of the 17-24 mm static tyre
# deflection, above the stiff contact's chatter over a polyline road's corners (measured: 4 um
# at the pothole's edges at 1 ms; 30 um class C at 20 m/s, 60 um class D at 30 m/s, 0.2 ms).
LIFT_OFF_GAP_M = 1e-4
VERDICTS = ("pass", "fail")
# Where the reference's displacement is flat (NRMSE undefined) the engine must stay within
# 1e-6 m of it, as the shipped models stand at rest (within 1e-6 m for 1 s).
FLAT_TOLERANCE_M = 1e-6


@dataclass(frozen=True)
class ChannelMetrics:
    """Agreement of one channel. Peaks are the signed values of largest magnitude."""

    max_abs_error: float
    rms_error: float
    nrmse: float  # rms error / peak-to-peak of the reference (nan if the reference is flat)
    peak_engine: float
    peak_reference: float
    peak_time_engine: float
    peak_time_reference: float
    peak_time_difference: float  # engine - reference [s]
    max_error_time: float  # when the largest error occurs [s]
    unit: str


@dataclass(frozen=True)
class ContactDiagnostics:
    """Did the tyre stay on the road, in the engine and in the reference's prediction?"""

    applicable: bool  # False for kinematic runs (no contact modelled)
    lift_off: bool  # the engine's tyre flew higher than lift_off_gap_m
    first_lift_off_s: float | None  # start of its first such flight
    airborne_time_s: float  # total time of those flights
    airborne_phases: int  # their number
    max_gap_m: float  # the engine's largest gap (the runner gives its massless-tyre equivalent)
    min_tyre_force_n: float  # the smallest contact force on the tread
    reference_predicts_lift_off: bool  # the exact tyre flies (terrain); the linear tyre pulls (kinematic)
    reference_min_tyre_force_n: float  # static load + the linear smallest dynamic tyre force (< 0: pulls)
    static_load_n: float
    chatter_phases: int = 0  # separations below lift_off_gap_m
    chatter_max_gap_m: float = 0.0  # the largest gap among them
    lift_off_gap_m: float = 0.0


@dataclass(frozen=True)
class FlightSegments:
    """The engine's separations k, samples [starts[k], ends[k]); each array (K,)."""

    starts: np.ndarray
    ends: np.ndarray
    peak_gap_m: np.ndarray  # the largest gap in each
    real: np.ndarray  # rose above the lift-off gap: a flight, not chatter

    def airborne_mask(self, n: int) -> np.ndarray:
        mask = np.zeros(n, dtype=bool)
        for a, b in zip(self.starts[self.real], self.ends[self.real]):
            mask[a:b] = True
        return mask


def flight_segments(in_contact: np.ndarray, gap: np.ndarray, *,
                    lift_off_gap: float = LIFT_OFF_GAP_M) -> FlightSegments:
    """The testbed's one flight segmentation: separations of (N,) in_contact, flights where
    the peak gap (N,) [m] exceeds lift_off_gap."""
    air = ~np.asarray(in_contact, dtype=bool)
    gap = np.asarray(gap, dtype=float)
    edges = np.diff(np.concatenate([[0], air.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    peak = np.array([gap[a:b].max() for a, b in zip(starts, ends)]) if starts.size else np.zeros(0)
    return FlightSegments(starts, ends, peak, peak > lift_off_gap)


@dataclass(frozen=True)
class ErrorShare:
    """One displacement's error by cause, each an NRMSE over the exact reference's range."""

    integration: float  # a kinematic twin's (same road samples and integrator) against its linear reference
    contact: float  # the rest of the engine's error: compliance, tread, flights
    linearisation: float = float("nan")  # the linear model against the exact reference (nan: kinematic)


@dataclass(frozen=True)
class LinearModelCheck:
    """The linear model (whose tyre can pull on the road) as a model under test."""

    valid: bool  # terrain: displacement NRMSEs within tolerance; kinematic: its tyre never pulls
    channels: dict  # channel -> NRMSE against the exact reference (empty for kinematic runs)
    tyre_pulls: bool  # its total tyre force (static load + dynamic) goes below zero
    min_tyre_force_n: float  # that total's minimum
    first_pull_s: float | None


@dataclass(frozen=True)
class Comparison:
    """Engine against its reference, and the verdict."""

    channels: dict  # channel -> ChannelMetrics
    contact: ContactDiagnostics
    linear_valid: bool  # LinearModelCheck.valid
    verdict: str  # VERDICTS
    tolerance: float  # the displacement NRMSE bound of a pass
    worst_displacement: str
    findings: tuple = field(default_factory=tuple)  # plain sentences: where and why they disagree
    budget: dict = field(default_factory=dict)  # displacement -> ErrorShare (terrain runs)
    # "contact": the exact reference whose tyre can leave the road (terrain runs); "linear": the
    # exact linear one (kinematic roads and forces, where MuJoCo's tyre spring is bilateral too).
    reference_model: str = "linear"
    flights: object = None  # FlightAgreement (None for kinematic runs)
    linear_model: LinearModelCheck | None = None
    verdict_reason: str = ""  # why, in one sentence of computed numbers


def channel_metrics(t: np.ndarray, engine: np.ndarray, reference: np.ndarray, unit: str = "") -> ChannelMetrics:
    """Metrics of one engine channel against its reference, both (N,) on grid t (N,)."""
    err = engine - reference
    rms, span = float(np.sqrt(np.mean(err**2))), float(np.ptp(reference))
    ie, ir, ix = (int(np.argmax(np.abs(v))) for v in (engine, reference, err))
    return ChannelMetrics(
        max_abs_error=float(np.abs(err[ix])), rms_error=rms, nrmse=rms / span if span > 0 else float("nan"),
        peak_engine=float(engine[ie]), peak_reference=float(reference[ir]),
        peak_time_engine=float(t[ie]), peak_time_reference=float(t[ir]),
        peak_time_difference=float(t[ie] - t[ir]), max_error_time=float(t[ix]), unit=unit)


def contact_diagnostics(t: np.ndarray, *, in_contact: np.ndarray | None, contact_force: np.ndarray | None,
                        gap: np.ndarray | None, reference_tyre_force: np.ndarray, static_load: float,
                        lift_off_gap: float = LIFT_OFF_GAP_M, reference_flies: bool | None = None) -> ContactDiagnostics:
    """ContactDiagnostics from the engine's in_contact, contact_force, gap (None: kinematic) and
    the linear model's dynamic reference_tyre_force (N,); reference_flies: whether the exact
    contact reference's tyre left the road (None: whether the linear tyre would pull)."""
    ref_min = float(static_load + reference_tyre_force.min())
    predicts = ref_min < 0.0 if reference_flies is None else reference_flies
    if in_contact is None:
        return ContactDiagnostics(False, False, None, 0.0, 0, 0.0, float("nan"), predicts, ref_min, static_load)
    seg = flight_segments(in_contact, gap, lift_off_gap=lift_off_gap)
    starts, peak, real = seg.starts, seg.peak_gap_m, seg.real
    # Flight a..b lasts t[b] - t[a]; one airborne at the end, to the last sample.
    durations = t[np.minimum(seg.ends, t.size - 1)] - t[starts]
    return ContactDiagnostics(
        applicable=True, lift_off=bool(real.any()),
        first_lift_off_s=float(t[starts[real][0]]) if real.any() else None,
        airborne_time_s=float(np.sum(durations[real])), airborne_phases=int(real.sum()),
        max_gap_m=float(max(gap.max(), 0.0)), min_tyre_force_n=float(contact_force.min()),
        reference_predicts_lift_off=bool(predicts), reference_min_tyre_force_n=ref_min, static_load_n=static_load,
        chatter_phases=int((~real).sum()), chatter_max_gap_m=float(peak[~real].max()) if (~real).any() else 0.0,
        lift_off_gap_m=lift_off_gap)


def nrmse(a: np.ndarray, b: np.ndarray, span: float) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)) / span) if span > 0 else float("nan")


def model_gap(linear, reference, span: float) -> float:
    """The linear model's NRMSE against the exact reference; 0 below 1e-12: one model rounded two ways (4e-28)."""
    return 0.0 if (gap := nrmse(linear, reference, span)) < 1e-12 else gap


def error_budget(engine: dict, twin: dict, reference: dict, reference_twin: dict,
                 linear: dict | None = None) -> dict:
    """displacement -> ErrorShare from dicts of (N,) channels: the terrain run, its kinematic
    twin, the run's exact reference, the twin's linear reference (its zero-order hold) and,
    against the contact reference, the linear model on the same road."""
    out = {}
    for name in DISPLACEMENTS:
        span = float(np.ptp(reference[name]))
        integration = twin[name] - reference_twin[name]
        rest = (engine[name] - reference[name]) - integration
        lin = model_gap(linear[name], reference[name], span) if linear is not None else float("nan")
        out[name] = ErrorShare(nrmse(integration, 0.0, span), nrmse(rest, 0.0, span), lin)
    return out


def linear_model_check(t: np.ndarray, linear: dict, reference: dict | None, *, static_load: float,
                       tolerance: float) -> LinearModelCheck:
    """LinearModelCheck of ``linear`` against the exact ``reference`` (None: kinematic runs)."""
    total = static_load + np.asarray(linear["tyre_force"])
    pulls = total < 0.0
    first = float(t[np.argmax(pulls)]) if pulls.any() else None
    if reference is None:
        return LinearModelCheck(not pulls.any(), {}, bool(pulls.any()), float(total.min()), first)
    channels = {name: model_gap(linear[name], reference[name], float(np.ptp(reference[name])))
                for name in CHANNEL_UNITS if name in linear and name in reference}
    valid = all(nan_to_zero(channels[n]) <= tolerance for n in DISPLACEMENTS)
    return LinearModelCheck(valid, channels, bool(pulls.any()), float(total.min()), first)


def compare(t: np.ndarray, engine: dict, reference: dict, contact: ContactDiagnostics, *, tolerance: float,
            context: dict | None = None, budget: dict | None = None, flights=None,
            linear_model: LinearModelCheck | None = None, reference_model: str = "linear") -> Comparison:
    """Comparison of dicts of (N,) channels on t: 'pass' when every displacement's NRMSE is
    within tolerance (or, flat, FLAT_TOLERANCE_M) and the flights (if any) agree. ``context``
    (kinematic, integrator, timestep, feature_times) only shapes the findings."""
    metrics = {name: channel_metrics(t, engine[name], reference[name], unit)
               for name, unit in CHANNEL_UNITS.items() if name in engine and name in reference}
    worst = max(DISPLACEMENTS, key=lambda n: nan_to_zero(metrics[n].nrmse))
    within = all(m.max_abs_error <= FLAT_TOLERANCE_M if np.isnan(m.nrmse) else m.nrmse <= tolerance
                 for m in (metrics[n] for n in DISPLACEMENTS))
    verdict = "pass" if within and (flights is None or flights.agree) else "fail"
    linear_valid = linear_model.valid if linear_model is not None else not contact.lift_off
    budget = budget or {}
    found = _text.findings(metrics, contact, tolerance, worst, context or {}, budget, flights, linear_model)
    reason = _text.verdict_reason(metrics, worst, tolerance, flights, reference_model,
                                  flat_tolerance=FLAT_TOLERANCE_M)
    return Comparison(metrics, contact, linear_valid, verdict, tolerance, worst, tuple(found), budget,
                      reference_model, flights, linear_model, reason)
