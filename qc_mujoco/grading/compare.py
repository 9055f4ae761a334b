"""Engine against reference: per-channel error metrics, contact diagnostics, a verdict, and
a plain-words account of where and why the two disagree.

Everything here works on plain arrays (dicts of (N,) channels on one time grid), so it
knows nothing of MuJoCo or of the linear model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from qc_mujoco.grading import findings as _text
from qc_mujoco.fileio.formatting import nan_to_zero

# Channels compared (the reference's outputs less tyre_defl, whose road end differs by
# definition: the engine's tread versus the reference's road input), with units.
CHANNEL_UNITS = {
    "seat_disp": "m", "body_disp": "m", "wheel_disp": "m",
    "seat_vel": "m/s", "body_vel": "m/s", "wheel_vel": "m/s",
    "seat_acc": "m/s^2", "body_acc": "m/s^2", "wheel_acc": "m/s^2",
    "seat_defl": "m", "susp_defl": "m", "tyre_force": "N",
}
DISPLACEMENTS = ("seat_disp", "body_disp", "wheel_disp")
# A separation counts as the tyre leaving the road once the tread rises 0.1 mm above it:
# 0.5% of the 17-24 mm static tyre deflection, and above the micro-separations of the
# stiff contact chattering over the corners of a polyline road (measured: 4 um over the
# pothole's edges at 1 ms, 30 um on a class C road at 20 m/s and 60 um on class D at
# 30 m/s, at 0.2 ms).
LIFT_OFF_GAP_M = 1e-4
VERDICTS = ("pass", "fail")
# Where the reference's displacement is flat (a run that ends before the wheel meets the
# feature), NRMSE is undefined: the engine must then stay within 1e-6 m of it, the standard
# the shipped models are held to at rest (they stand within 1e-6 m for 1 s).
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
    """Did the tyre stay on the road, in the engine and in the reference's prediction?

    Attributes:
      applicable: False for kinematic runs (no contact in the model).
      lift_off: the engine's tyre left the road (a flight higher than lift_off_gap_m).
      first_lift_off_s: start of the first such flight (None if it never left).
      airborne_time_s: total time of those flights [s].
      airborne_phases: number of those flights.
      max_gap_m: largest height of the engine's tyre above the road [m] (the gap given:
        the runner gives its massless-tyre equivalent, measured from the wheel).
      min_tyre_force_n: smallest contact force of the road on the tread [N].
      reference_predicts_lift_off: terrain runs: the exact contact reference's tyre leaves
        the road; kinematic runs: the linear tyre would have to pull on the road somewhere.
      reference_min_tyre_force_n: static load plus the linear model's smallest dynamic tyre
        force [N] (negative means the linear tyre pulls).
      static_load_n: the quarter car's weight [N].
      chatter_phases: separations that stayed below lift_off_gap_m (not lift-off).
      chatter_max_gap_m: the largest gap among them [m].
      lift_off_gap_m: the gap above which a separation counts as lift-off [m].
    """

    applicable: bool
    lift_off: bool
    first_lift_off_s: float | None
    airborne_time_s: float
    airborne_phases: int
    max_gap_m: float
    min_tyre_force_n: float
    reference_predicts_lift_off: bool
    reference_min_tyre_force_n: float
    static_load_n: float
    chatter_phases: int = 0
    chatter_max_gap_m: float = 0.0
    lift_off_gap_m: float = 0.0


@dataclass(frozen=True)
class FlightSegments:
    """The engine's separations from the road, on a sampled record.

    Attributes:
      starts, ends: (K,) sample indices; separation k is samples [starts[k], ends[k]).
      peak_gap_m: (K,) largest tread height above the road in each [m].
      real: (K,) bool, the separation rose above the lift-off gap (a flight, not chatter).
    """

    starts: np.ndarray
    ends: np.ndarray
    peak_gap_m: np.ndarray
    real: np.ndarray

    def airborne_mask(self, n: int) -> np.ndarray:
        """(n,) bool: True on the samples of real flights."""
        mask = np.zeros(n, dtype=bool)
        for a, b in zip(self.starts[self.real], self.ends[self.real]):
            mask[a:b] = True
        return mask


def flight_segments(in_contact: np.ndarray, gap: np.ndarray, *, lift_off_gap: float = LIFT_OFF_GAP_M) -> FlightSegments:
    """Split (N,) ``in_contact`` into separations and tell flights (peak ``gap`` [m] above
    ``lift_off_gap``) from chatter: the one flight segmentation of the testbed."""
    air = ~np.asarray(in_contact, dtype=bool)
    gap = np.asarray(gap, dtype=float)
    edges = np.diff(np.concatenate([[0], air.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    peak = np.array([gap[a:b].max() for a, b in zip(starts, ends)]) if starts.size else np.zeros(0)
    return FlightSegments(starts, ends, peak, peak > lift_off_gap)


@dataclass(frozen=True)
class ErrorShare:
    """One displacement's error split by cause, each an NRMSE over the exact reference's range.

    Attributes:
      integration: the integrator's error on this road, estimated by a kinematic twin (the
        same road samples under the tyre spring, same integrator, no contact) against the
        linear reference of the twin's hold.
      contact: the rest of the engine's error against the exact reference (contact
        compliance, the tread, flights).
      linearisation: the linear model's own error against the exact reference (nan for
        kinematic runs, where the linear model is the exact reference).
    """

    integration: float
    contact: float
    linearisation: float = float("nan")


@dataclass(frozen=True)
class LinearModelCheck:
    """The linear state-space model (whose tyre can pull on the road) as a model under test.

    Attributes:
      valid: the linear model holds: on terrain, every displacement NRMSE against the exact
        contact reference within the tolerance; on a kinematic road (where it is the
        reference), its tyre never has to pull on the road.
      channels: channel -> NRMSE of the linear model against the exact reference (empty
        for kinematic runs).
      tyre_pulls: the linear tyre's total force (static load + dynamic) goes below zero.
      min_tyre_force_n: the linear tyre's smallest total force [N] (negative: pulling).
      first_pull_s: when it first pulls [s] (None if never).
    """

    valid: bool
    channels: dict
    tyre_pulls: bool
    min_tyre_force_n: float
    first_pull_s: float | None


@dataclass(frozen=True)
class Comparison:
    """Engine against its reference, and the verdict.

    Attributes:
      channels: channel -> ChannelMetrics of the engine against the reference.
      contact: ContactDiagnostics (the engine's contact record).
      linear_valid: the linear model holds (LinearModelCheck.valid).
      verdict: 'pass' or 'fail' (VERDICTS).
      verdict_reason: why, in one sentence of computed numbers.
      tolerance: the displacement NRMSE bound of a pass.
      worst_displacement: the displacement with the largest NRMSE.
      reference_model: 'contact' (the exact piecewise-linear reference whose tyre can leave
        the road: terrain runs) or 'linear' (the exact linear reference: kinematic roads and
        forces, where MuJoCo's tyre spring is bilateral too).
      flights: FlightAgreement of engine and exact reference (None for kinematic runs).
      linear_model: LinearModelCheck.
      findings: plain sentences: where and why they disagree.
      budget: displacement -> ErrorShare (terrain runs; empty for kinematic runs).
    """

    channels: dict
    contact: ContactDiagnostics
    linear_valid: bool
    verdict: str
    tolerance: float
    worst_displacement: str
    findings: tuple = field(default_factory=tuple)
    budget: dict = field(default_factory=dict)
    reference_model: str = "linear"
    flights: object = None
    linear_model: LinearModelCheck | None = None
    verdict_reason: str = ""


def channel_metrics(t: np.ndarray, engine: np.ndarray, reference: np.ndarray, unit: str = "") -> ChannelMetrics:
    """Metrics of one engine channel against its reference, both (N,) on grid t (N,)."""
    err = engine - reference
    span = float(np.ptp(reference))
    rms = float(np.sqrt(np.mean(err**2)))
    ie, ir, ix = int(np.argmax(np.abs(engine))), int(np.argmax(np.abs(reference))), int(np.argmax(np.abs(err)))
    return ChannelMetrics(
        max_abs_error=float(np.abs(err[ix])), rms_error=rms, nrmse=rms / span if span > 0 else float("nan"),
        peak_engine=float(engine[ie]), peak_reference=float(reference[ir]),
        peak_time_engine=float(t[ie]), peak_time_reference=float(t[ir]),
        peak_time_difference=float(t[ie] - t[ir]), max_error_time=float(t[ix]), unit=unit,
    )


def contact_diagnostics(t: np.ndarray, *, in_contact: np.ndarray | None, contact_force: np.ndarray | None,
                        gap: np.ndarray | None, reference_tyre_force: np.ndarray, static_load: float,
                        lift_off_gap: float = LIFT_OFF_GAP_M, reference_flies: bool | None = None) -> ContactDiagnostics:
    """Contact diagnostics from the engine's contact state and the reference's tyre force.

    A flight counts as lift-off when the tread rises more than ``lift_off_gap`` above the
    road; shorter separations are contact chatter (the stiff contact bouncing off the
    corners of the polyline road by micrometres) and are counted apart.
    in_contact, contact_force and gap are None for kinematic runs (no contact modelled).
    reference_tyre_force is the linear model's dynamic tyre force; reference_flies, where the
    exact contact reference was run, says whether its tyre left the road (else: whether the
    linear tyre would have to pull).
    """
    ref_min = float(static_load + reference_tyre_force.min())
    predicts = ref_min < 0.0 if reference_flies is None else reference_flies
    if in_contact is None:
        return ContactDiagnostics(False, False, None, 0.0, 0, 0.0, float("nan"), predicts, ref_min, static_load)
    seg = flight_segments(in_contact, gap, lift_off_gap=lift_off_gap)
    starts, ends, peak, real = seg.starts, seg.ends, seg.peak_gap_m, seg.real
    flights = np.flatnonzero(real)
    # A flight from sample a to landing sample b lasts t[b] - t[a]; one still airborne at the
    # end, to the last sample (as flights.engine_flights counts it).
    durations = t[np.minimum(ends, t.size - 1)] - t[starts]
    return ContactDiagnostics(
        applicable=True, lift_off=bool(real.any()),
        first_lift_off_s=float(t[starts[flights[0]]]) if flights.size else None,
        airborne_time_s=float(np.sum(durations[real])), airborne_phases=int(real.sum()),
        max_gap_m=float(max(gap.max(), 0.0)), min_tyre_force_n=float(contact_force.min()),
        reference_predicts_lift_off=bool(predicts), reference_min_tyre_force_n=ref_min, static_load_n=static_load,
        chatter_phases=int((~real).sum()), chatter_max_gap_m=float(peak[~real].max()) if (~real).any() else 0.0,
        lift_off_gap_m=lift_off_gap,
    )


def nrmse(a: np.ndarray, b: np.ndarray, span: float) -> float:
    """RMS of a - b over ``span`` (nan when span is 0)."""
    return float(np.sqrt(np.mean((a - b) ** 2)) / span) if span > 0 else float("nan")


def error_budget(engine: dict, twin: dict, reference: dict, reference_twin: dict,
                 linear: dict | None = None) -> dict:
    """Split each displacement's error by cause: displacement -> ErrorShare. Arguments are
    dicts of (N,) channels: the terrain run, its kinematic twin, the (exact) reference of the
    terrain run, the linear reference of the twin (same road samples, the twin's zero-order
    hold) and, when the reference is the contact one, the linear model on the same road."""
    out = {}
    for name in DISPLACEMENTS:
        span = float(np.ptp(reference[name]))
        integration = twin[name] - reference_twin[name]
        rest = (engine[name] - reference[name]) - integration
        lin = nrmse(linear[name], reference[name], span) if linear is not None else float("nan")
        out[name] = ErrorShare(nrmse(integration, 0.0, span), nrmse(rest, 0.0, span), lin)
    return out


def linear_model_check(t: np.ndarray, linear: dict, reference: dict | None, *, static_load: float,
                       tolerance: float) -> LinearModelCheck:
    """LinearModelCheck of the linear model's channels ``linear`` against the exact
    ``reference`` (None when the linear model is the reference: kinematic runs)."""
    total = static_load + np.asarray(linear["tyre_force"])
    pulls = total < 0.0
    first = float(t[np.argmax(pulls)]) if pulls.any() else None
    if reference is None:
        return LinearModelCheck(not pulls.any(), {}, bool(pulls.any()), float(total.min()), first)
    channels = {name: nrmse(linear[name], reference[name], float(np.ptp(reference[name])))
                for name in CHANNEL_UNITS if name in linear and name in reference}
    valid = all(nan_to_zero(channels[n]) <= tolerance for n in DISPLACEMENTS)
    return LinearModelCheck(valid, channels, bool(pulls.any()), float(total.min()), first)


def compare(t: np.ndarray, engine: dict, reference: dict, contact: ContactDiagnostics, *, tolerance: float,
            context: dict | None = None, budget: dict | None = None, flights=None,
            linear_model: LinearModelCheck | None = None, reference_model: str = "linear") -> Comparison:
    """Compare engine and reference channels (dicts of (N,) arrays on t) and give a verdict.

    Verdict: 'pass' when every displacement's NRMSE is within ``tolerance`` and, where the
    reference is the exact contact one, the flights agree (``flights.agree``); else 'fail'.
    ``context`` (kinematic, integrator, timestep, feature_times) only shapes the findings.
    """
    metrics = {name: channel_metrics(t, engine[name], reference[name], unit)
               for name, unit in CHANNEL_UNITS.items() if name in engine and name in reference}
    worst = max(DISPLACEMENTS, key=lambda n: nan_to_zero(metrics[n].nrmse))
    within = all(_within(metrics[n], tolerance) for n in DISPLACEMENTS)
    flights_ok = flights is None or flights.agree
    verdict = "pass" if within and flights_ok else "fail"
    linear_valid = linear_model.valid if linear_model is not None else not contact.lift_off
    reason = _text.verdict_reason(metrics, worst, tolerance, flights, reference_model, flat_tolerance=FLAT_TOLERANCE_M)
    found = _text.findings(metrics, contact, verdict, tolerance, worst, context or {}, budget or {}, flights, linear_model)
    return Comparison(metrics, contact, linear_valid, verdict, tolerance, worst, tuple(found), budget or {},
                      reference_model, flights, linear_model, reason)


def _within(m: ChannelMetrics, tolerance: float) -> bool:
    """NRMSE within ``tolerance``; where the reference is flat (NRMSE undefined) the largest
    error within FLAT_TOLERANCE_M instead."""
    return m.max_abs_error <= FLAT_TOLERANCE_M if np.isnan(m.nrmse) else m.nrmse <= tolerance
