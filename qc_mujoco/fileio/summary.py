"""A RunResult as a readable table and as a JSON-safe dict (no numerics, no I/O)."""

from __future__ import annotations

import math

from qc_mujoco.grading.findings import advice_findings
from qc_mujoco.fileio.jsonable import fields_json, to_json
from qc_mujoco.fileio.formatting import fmt, milliseconds, nan_to_zero, percent, quantity
from qc_mujoco.pipeline.result import RunResult


def to_dict(result: RunResult) -> dict:
    """What ``qc-mujoco run --json`` prints. Wall-clock figures are only in ``timing`` and in
    ``settings_advice`` (its rungs' measured costs; null unless qc.run(..., advice=True))."""
    c = result.comparison
    contact = fields_json(c.contact)
    if c.flights is not None:
        f = c.flights
        contact.update(fields_json(f, {"time_tolerance_s": "flight_time_tolerance_s", "agree": None,
                                       "late_events": None, "graded_flights": None}))
        contact["late_flight_events"] = [{"event": w, "reference_s": at, "error_s": e, "tolerance_s": tol}
                                         for w, at, e, tol in f.late_events]
        contact["flights_agree"] = f.agree
    lm = c.linear_model
    if lm is not None:  # its fields, each channel's NRMSE as {"nrmse": value}
        lm = {**fields_json(lm), "channels": {n: {"nrmse": v} for n, v in lm.channels.items()}}
    s = result.scenario
    return to_json({
        "vehicle": result.vehicle, "scenario": s.name, "scenario_options": s.options, "duration_s": s.duration,
        "integrator": result.integrator, "timestep": result.timestep, "params": result.params.to_dict(),
        "reference_model": c.reference_model, "channels": c.channels, "contact": contact,
        "linear_valid": c.linear_valid, "linear_model": lm, "budget": c.budget,
        "verdict": c.verdict, "verdict_reason": c.verdict_reason, "tolerance_nrmse": c.tolerance,
        "findings": list(c.findings), "settings_advice": advice_dict(getattr(result, "settings_advice", None)),
        "mujoco_warnings": result.engine.warnings, "provenance": result.provenance,
        "timing": {"engine_wall_time_s": result.engine.wall_time_s, "cached": result.cached},
    })


def advice_dict(ladder) -> dict | None:
    """An advice.Ladder as JSON (a rung's cost as ``cost_s_per_s``), its cheapest passing rung,
    the one cheaper than the run (if any), the front (rung indices) and the findings."""
    if ladder is None:
        return None

    def rung(r):
        return None if r is None else fields_json(r, {"cost": "cost_s_per_s"})

    out = fields_json(ladder, {"rungs": None, "predicted": "predicted_timesteps"})
    out.update({
        "rungs": [rung(r) for r in ladder.rungs], "cheapest_pass": rung(ladder.cheapest_pass),
        "cheaper_pass": rung(ladder.cheaper_pass), "front": [ladder.rungs.index(r) for r in ladder.front],
        "findings": advice_findings(ladder)})
    return to_json(out)


def format_ladder(ladder) -> str:
    """The rungs as a table, cheapest first: '*' the speed-accuracy front, '->' the cheapest pass."""
    front, best = set(map(id, ladder.front)), ladder.cheapest_pass
    lines = [f"settings graded on this scenario (NRMSE: worst displacement against the exact reference, tolerance "
             f"{percent(ladder.tolerance, 'g')}; cost: MuJoCo seconds per simulated second, measured; * the front, "
             f"-> the cheapest pass):",
             f"  {'integrator':<13} {'timestep':>10} {'NRMSE':>9} {'flights':>9} {'verdict':>9} {'cost':>8}  role"]
    for r in sorted(ladder.rungs, key=lambda r: (math.isnan(r.cost), nan_to_zero(r.cost), r.timestep)):
        flights = "-" if r.flights_agree is None else "agree" if r.flights_agree else "disagree"
        lines.append(f"{'->' if r is best else '  '}{r.integrator:<13} {quantity(r.timestep, 'ms', 'g'):>10} "
                     f"{percent(r.nrmse, '.3g'):>9} {flights:>9} {r.verdict:>9} {fmt(r.cost, '.2g'):>8}"
                     f"{'*' if id(r) in front else ' '} {r.role}" + (f": {r.note}" if r.note else ""))
    return "\n".join(lines)


def format_run(result: RunResult) -> str:
    """The plain-text report: header, per-channel table, contact, flights, findings, verdict."""
    s, c, p = result.scenario, result.comparison, result.provenance
    opts = ", ".join(f"{k}={fmt(v, 'g')}" if isinstance(v, float) else f"{k}={v}" for k, v in s.options.items())
    lines = [
        f"qc-mujoco run: {result.vehicle.upper()} {s.name} ({opts}), {quantity(s.duration, 's', 'g')}, "
        f"{result.integrator} at {quantity(result.timestep, 's', 'g')}" + ("" if p.get("engine", "mujoco") == "mujoco"
                                else f", in {p['engine']} {p['engine_version']} ({p['precision']}, {p['device']})"),
        "",
        f"{'channel':<12} {'unit':<6} {'peak engine':>12} {'peak ref':>12} {'max |err|':>11} {'RMS err':>11} "
        f"{'NRMSE':>9} {'dt peak [s]':>11}",
    ]
    for name, m in c.channels.items():
        lines.append(
            f"{name:<12} {m.unit:<6} {fmt(m.peak_engine, '.4g'):>12} {fmt(m.peak_reference, '.4g'):>12} "
            f"{fmt(m.max_abs_error, '.4g'):>11} {fmt(m.rms_error, '.4g'):>11} {percent(m.nrmse, '.3g'):>9} "
            f"{fmt(m.peak_time_difference, '>11.4f')}")
    k = c.contact
    lines.append("")
    if k.applicable:
        lift = f"yes, first at t = {quantity(k.first_lift_off_s, 's', '.3f')}" if k.lift_off else "no"
        lines += [
            "contact:",
            f"  tyre left the road          {lift}",
            f"  airborne time               {quantity(k.airborne_time_s, 's', '.3f')} in {k.airborne_phases} phase(s)",
            f"  largest gap                 {quantity(k.max_gap_m, 'mm', '.2f')}",
            f"  smallest tyre force         {quantity(k.min_tyre_force_n, 'N', '.1f')} "
            f"(static load {quantity(k.static_load_n, 'N', '.1f')})",
        ]
        if k.chatter_phases:
            lines.append(f"  contact chatter             {k.chatter_phases} separation(s) below "
                         f"{quantity(k.lift_off_gap_m, 'mm', 'g')}, largest {quantity(k.chatter_max_gap_m, 'um', '.1f')} "
                         f"(not lift-off)")
    else:
        lines.append("contact: none modelled (kinematic road under the tyre spring)")
    if c.flights is not None:
        f = c.flights

        def times(flights):
            return ", ".join(f"{fmt(x.lift_off_s, '.4f')}-{'end' if x.landing_s is None else fmt(x.landing_s, '.4f')} s"
                             for x in flights[:4]) + (" ..." if len(flights) > 4 else "") or "none"

        lines += [
            f"  exact reference flights     {len(f.reference_flights)}: {times(f.reference_flights)}",
            f"  engine flights              {len(f.engine_flights)}: {times(f.engine_flights)}",
            f"  missed / spurious flights   {len(f.missed_flights)} / {len(f.spurious_flights)}",
            f"  lift-off / landing error    {milliseconds(f.lift_off_time_error_s)} / "
            f"{milliseconds(f.landing_time_error_s)} (tolerance {milliseconds(f.time_tolerance_s)} "
            f"+ gap term); airborne time {milliseconds(f.airborne_time_error_s, '+.2f')}",
        ]
    else:
        lines.append(f"  linear tyre would pull      {'yes' if k.reference_predicts_lift_off else 'no'} "
                     f"(its smallest tyre force {quantity(k.reference_min_tyre_force_n, 'N', '.1f')})")
    ladder = getattr(result, "settings_advice", None)
    advice = [] if ladder is None else advice_findings(ladder)
    lines += ["", "findings:", *(f"  - {f}" for f in (*c.findings, *advice)), "", f"reference: {c.reference_model}",
              f"linear_valid: {str(c.linear_valid).lower()}", f"verdict: {c.verdict.upper()} ({c.verdict_reason})"]
    if ladder is not None:
        lines += ["", format_ladder(ladder)]
    return "\n".join(lines)

