"""A RunResult as a readable table and as a JSON-safe dict (no numerics, no I/O)."""

from __future__ import annotations

import math

from qc_mujoco.report import to_jsonable
from qc_mujoco.runner import RunResult


def to_dict(result: RunResult) -> dict:
    """The run as one JSON-safe object (what ``qc-mujoco run --json`` prints)."""
    c = result.comparison
    return to_jsonable({
        "vehicle": result.vehicle,
        "scenario": result.scenario.name,
        "scenario_options": result.scenario.options,
        "duration_s": result.scenario.duration,
        "integrator": result.integrator,
        "timestep": result.timestep,
        "params": result.params.to_dict(),
        "channels": {name: m.to_dict() for name, m in c.channels.items()},
        "contact": c.contact.to_dict(),
        "linear_valid": c.linear_valid,
        "verdict": c.verdict,
        "tolerance_nrmse": c.tolerance,
        "findings": list(c.findings),
        "engine_wall_time_s": result.engine.wall_time_s,
        "mujoco_warnings": result.engine.warnings,
        "provenance": result.provenance,
    })


def _fmt(x: float) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.4g}"


def format_run(result: RunResult) -> str:
    """A plain-text report: header, per-channel table, contact diagnostics, verdict."""
    s, c = result.scenario, result.comparison
    opts = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}" for k, v in s.options.items())
    lines = [
        f"qc-mujoco run: {result.vehicle.upper()} {s.name} ({opts}), {s.duration:g} s, "
        f"{result.integrator} at {result.timestep:g} s",
        "",
        f"{'channel':<12} {'unit':<6} {'peak engine':>12} {'peak ref':>12} {'max |err|':>11} {'RMS err':>11} "
        f"{'NRMSE':>9} {'dt peak [s]':>11}",
    ]
    for name, m in c.channels.items():
        lines.append(
            f"{name:<12} {m.unit:<6} {_fmt(m.peak_engine):>12} {_fmt(m.peak_reference):>12} {_fmt(m.max_abs_error):>11} "
            f"{_fmt(m.rms_error):>11} {_pct(m.nrmse):>9} {m.peak_time_difference:>11.4f}")
    k = c.contact
    lines.append("")
    if k.applicable:
        lift = f"yes, first at t = {k.first_lift_off_s:.3f} s" if k.lift_off else "no"
        lines += [
            "contact:",
            f"  tyre left the road          {lift}",
            f"  airborne time               {k.airborne_time_s:.3f} s in {k.airborne_phases} phase(s)",
            f"  largest gap                 {1000 * k.max_gap_m:.2f} mm",
            f"  smallest tyre force         {k.min_tyre_force_n:.1f} N (static load {k.static_load_n:.1f} N)",
        ]
        if k.chatter_phases:
            lines.append(f"  contact chatter             {k.chatter_phases} separation(s) below "
                         f"{1000 * k.lift_off_gap_m:g} mm, largest {1e6 * k.chatter_max_gap_m:.1f} um (not lift-off)")
    else:
        lines.append("contact: none modelled (kinematic road under the tyre spring)")
    lines.append(f"  reference predicts lift-off {'yes' if k.reference_predicts_lift_off else 'no'} "
                 f"(its smallest tyre force {k.reference_min_tyre_force_n:.1f} N)")
    lines += ["", "findings:"] + [f"  - {f}" for f in c.findings]
    why = {
        "pass": f"in the linear regime, every displacement NRMSE <= {100 * c.tolerance:g}%",
        "fail": f"in the linear regime, but {c.worst_displacement} NRMSE > {100 * c.tolerance:g}%",
        "nonlinear": "the tyre left the road: the linear reference does not apply",
    }[c.verdict]
    lines += ["", f"linear_valid: {str(c.linear_valid).lower()}", f"verdict: {c.verdict.upper()} ({why})"]
    return "\n".join(lines)


def _pct(x: float) -> str:
    return "-" if x is None or math.isnan(x) else f"{100 * x:.3g}%"
