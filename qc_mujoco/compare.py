"""Engine against reference: per-channel error metrics, contact diagnostics, a verdict, and
a plain-words account of where and why the two disagree.

Everything here works on plain arrays (dicts of (N,) channels on one time grid), so it
knows nothing of MuJoCo or of the linear model.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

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
VERDICTS = ("pass", "fail", "nonlinear")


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

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class ContactDiagnostics:
    """Did the tyre stay on the road, in the engine and in the reference's prediction?

    Attributes:
      applicable: False for kinematic runs (no contact in the model).
      lift_off: the engine's tyre left the road (a flight higher than lift_off_gap_m).
      first_lift_off_s: start of the first such flight (None if it never left).
      airborne_time_s: total time of those flights [s].
      airborne_phases: number of those flights.
      max_gap_m: largest height of the tread above the road surface [m].
      min_tyre_force_n: smallest contact force of the road on the tread [N].
      reference_predicts_lift_off: the reference's dynamic tyre force falls below minus
        the static load somewhere, i.e. a linear tyre would have to pull on the road.
      reference_min_tyre_force_n: static load plus the reference's smallest dynamic tyre
        force [N] (negative means the linear model pulls).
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

    def to_dict(self) -> dict:
        return dict(self.__dict__)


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
class Comparison:
    channels: dict  # name -> ChannelMetrics
    contact: ContactDiagnostics
    linear_valid: bool
    verdict: str  # one of VERDICTS
    tolerance: float
    worst_displacement: str
    findings: tuple = field(default_factory=tuple)  # plain sentences: where and why they disagree
    # Terrain runs: NRMSE of each displacement split by cause, {name: {cause: nrmse}} with
    # causes 'integration' (estimated by a kinematic twin: the same road samples under the
    # tyre spring, same integrator, against the reference with the twin's hold) and
    # 'contact' (the rest of the error: contact compliance, the tread, lift-off).
    budget: dict = field(default_factory=dict)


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
                        lift_off_gap: float = LIFT_OFF_GAP_M) -> ContactDiagnostics:
    """Contact diagnostics from the engine's contact state and the reference's tyre force.

    A flight counts as lift-off when the tread rises more than ``lift_off_gap`` above the
    road; shorter separations are contact chatter (the stiff contact bouncing off the
    corners of the polyline road by micrometres) and are counted apart.
    in_contact, contact_force and gap are None for kinematic runs (no contact modelled).
    """
    ref_min = float(static_load + reference_tyre_force.min())
    predicts = ref_min < 0.0
    if in_contact is None:
        return ContactDiagnostics(False, False, None, 0.0, 0, 0.0, float("nan"), predicts, ref_min, static_load)
    dt = float(t[1] - t[0])
    seg = flight_segments(in_contact, gap, lift_off_gap=lift_off_gap)
    starts, ends, peak, real = seg.starts, seg.ends, seg.peak_gap_m, seg.real
    flights = np.flatnonzero(real)
    return ContactDiagnostics(
        applicable=True, lift_off=bool(real.any()),
        first_lift_off_s=float(t[starts[flights[0]]]) if flights.size else None,
        airborne_time_s=float(np.sum(ends[real] - starts[real]) * dt), airborne_phases=int(real.sum()),
        max_gap_m=float(max(gap.max(), 0.0)), min_tyre_force_n=float(contact_force.min()),
        reference_predicts_lift_off=bool(predicts), reference_min_tyre_force_n=ref_min, static_load_n=static_load,
        chatter_phases=int((~real).sum()), chatter_max_gap_m=float(peak[~real].max()) if (~real).any() else 0.0,
        lift_off_gap_m=lift_off_gap,
    )


def nrmse(a: np.ndarray, b: np.ndarray, span: float) -> float:
    """RMS of a - b over ``span`` (nan when span is 0)."""
    return float(np.sqrt(np.mean((a - b) ** 2)) / span) if span > 0 else float("nan")


def error_budget(engine: dict, twin: dict, reference: dict, reference_twin: dict) -> dict:
    """Split each displacement's error by cause (see Comparison.budget). Arguments are dicts
    of (N,) channels: the terrain run, its kinematic twin, the reference of the terrain run
    and the reference of the twin (same road samples, the twin's zero-order hold)."""
    out = {}
    for name in DISPLACEMENTS:
        span = float(np.ptp(reference[name]))
        integration = twin[name] - reference_twin[name]
        rest = (engine[name] - reference[name]) - integration
        out[name] = {"integration": nrmse(integration, 0.0, span), "contact": nrmse(rest, 0.0, span)}
    return out


def compare(t: np.ndarray, engine: dict, reference: dict, contact: ContactDiagnostics, *, tolerance: float,
            context: dict | None = None, budget: dict | None = None) -> Comparison:
    """Compare engine and reference channels (dicts of (N,) arrays on t) and give a verdict.

    Verdict: 'nonlinear' when the tyre left the road (the linear model no longer applies),
    else 'pass' when every displacement's NRMSE is within ``tolerance``, else 'fail'.
    ``context`` (kinematic, integrator, timestep, feature_times) only shapes the findings.
    """
    metrics = {name: channel_metrics(t, engine[name], reference[name], unit)
               for name, unit in CHANNEL_UNITS.items() if name in engine and name in reference}
    linear_valid = not contact.lift_off
    worst = max(DISPLACEMENTS, key=lambda n: _nan_to_zero(metrics[n].nrmse))
    within = all(_nan_to_zero(metrics[n].nrmse) <= tolerance for n in DISPLACEMENTS)
    verdict = "nonlinear" if not linear_valid else ("pass" if within else "fail")
    findings = _findings(metrics, contact, verdict, tolerance, worst, context or {}, budget or {})
    return Comparison(metrics, contact, linear_valid, verdict, tolerance, worst, tuple(findings), budget or {})


def _nan_to_zero(x: float) -> float:
    return 0.0 if np.isnan(x) else x


def _findings(metrics, contact, verdict, tolerance, worst, context, budget) -> list[str]:
    out = []
    m = metrics[worst]
    where = f"largest error on {worst}: {m.max_abs_error:.3g} {m.unit} at t = {m.max_error_time:.3f} s " \
            f"(NRMSE {100 * _nan_to_zero(m.nrmse):.3g}%, tolerance {100 * tolerance:g}%)"
    if context.get("kinematic", True):
        out.append(f"kinematic road, no contact: the difference is integration error of "
                   f"{context.get('integrator', '?')} at {context.get('timestep', float('nan')):g} s; {where}")
    else:
        out.append(where)
    if contact.applicable:
        if contact.lift_off:
            out.append(
                f"the tyre left the road at t = {contact.first_lift_off_s:.3f} s, {contact.airborne_phases} time(s), "
                f"{contact.airborne_time_s:.3f} s in all, up to {1000 * contact.max_gap_m:.1f} mm above it: "
                f"the linear model, whose tyre can pull, does not hold there")
        else:
            out.append(f"the tyre stayed on the road (no flight above {1000 * contact.lift_off_gap_m:g} mm; smallest "
                       f"contact force {contact.min_tyre_force_n:.0f} N of {contact.static_load_n:.0f} N static)")
        for t0, what in context.get("feature_times", ()):
            if abs(m.max_error_time - t0) < 0.05:
                out.append(f"the largest error falls within 50 ms of {what} (t = {t0:.3f} s): contact at an edge")
                break
    if worst in budget:
        parts = budget[worst]
        main = max(parts, key=lambda k: _nan_to_zero(parts[k]))
        labels = {"integration": "integration (a kinematic twin's)", "contact": "contact and the rest"}
        listed = ", ".join(f"{labels[k]} {100 * _nan_to_zero(v):.2g}%" for k, v in parts.items())
        out.append(f"error budget of {worst}, NRMSE by cause: {listed}; {main} dominates")
    if contact.reference_predicts_lift_off:
        out.append(f"the reference predicts lift-off: its tyre force would reach {contact.reference_min_tyre_force_n:.0f} N "
                   f"(pulling on the road)")
    if verdict == "fail":
        out.append(f"{worst} is outside the tolerance while the tyre stayed on the road")
    return out
