"""Plain words for a comparison: the verdict's reason and the findings, every number computed
from the metrics (compare's and flights' data objects, read by attribute) they describe."""

from __future__ import annotations

import math

from qc_mujoco.fileio.formatting import fmt, milliseconds, nan_to_zero, percent, quantity

REFERENCE_LABELS = {"contact": "the exact contact reference (its tyre can leave the road)",
                    "linear": "the exact linear reference"}
CAUSE_LABELS = {"integration": "integration (a kinematic twin's)",
                "contact": "contact (engine vs exact, less integration)",
                "linearisation": "linearisation (the linear model vs exact)"}


def _pct(x: float) -> str:
    return percent(x, ".3g") if x is None or not math.isnan(x) else "n/a (flat reference)"


def verdict_reason(metrics: dict, worst: str, tolerance: float, flights, reference_model: str, *,
                   flat_tolerance: float) -> str:
    """One sentence: why the run passes or fails."""
    m = metrics[worst]
    against = REFERENCE_LABELS[reference_model]
    problems = []
    if math.isnan(m.nrmse) and m.max_abs_error > flat_tolerance:
        problems.append(f"the reference's {worst} is flat and the engine's is off by "
                        f"{quantity(m.max_abs_error, m.unit)} (> {quantity(flat_tolerance, m.unit, 'g')})")
    if nan_to_zero(m.nrmse) > tolerance:
        problems.append(f"{worst} NRMSE {_pct(m.nrmse)} > {percent(tolerance, 'g')} against {against}")
    if flights is not None:
        if flights.missed_flights:
            f = flights.missed_flights[0]
            problems.append(f"the engine missed {len(flights.missed_flights)} flight(s) of the exact reference "
                            f"(first: lift-off at t = {quantity(f.lift_off_s, 's', '.4f')}, up to "
                            f"{quantity(f.max_gap_m, 'mm', '.2f')})")
        if flights.spurious_flights:
            f = flights.spurious_flights[0]
            problems.append(f"the engine's tyre left the road {len(flights.spurious_flights)} time(s) where the exact "
                            f"reference's stays on it (first at t = {quantity(f.lift_off_s, 's', '.4f')})")
        if flights.late_events:
            what, at, err, tol = max(flights.late_events, key=lambda e: e[2] / e[3])
            problems.append(f"{len(flights.late_events)} lift-off/landing time(s) off by more than their tolerance "
                            f"(worst: {what} at t = {quantity(at, 's', '.4f')} off by {milliseconds(err)}, "
                            f"tolerance {milliseconds(tol)})")
    if problems:
        return "; ".join(problems)
    flown = ("" if flights is None
             else f", and the {flights.graded_flights} graded flight(s) agree" if flights.graded_flights
             else ", and neither tyre left the road" if not flights.reference_flights
             else ", and no flight was long and high enough to grade")
    if any(math.isnan(x.nrmse) for x in metrics.values() if x.unit == "m"):
        return (f"every displacement within {percent(tolerance, 'g')} NRMSE, or {quantity(flat_tolerance, 'm', 'g')} "
                f"where the reference is flat, against {against}{flown}")
    return f"every displacement NRMSE <= {percent(tolerance, 'g')} against {against}{flown}"


def findings(metrics, contact, tolerance, worst, context, budget, flights, linear_model) -> list[str]:
    """Where and why engine and reference disagree, as plain sentences."""
    m = metrics[worst]
    where = (f"largest error on {worst}: {quantity(m.max_abs_error, m.unit)} at t = "
             f"{quantity(m.max_error_time, 's', '.3f')} (NRMSE {_pct(m.nrmse)}, tolerance {percent(tolerance, 'g')})")
    out = [f"kinematic road, no contact: the difference is integration error of "
           f"{context.get('integrator', '?')} at {quantity(context.get('timestep'), 's', 'g')}; {where}"
           if context.get("kinematic", True) else where]
    if contact.applicable:
        if contact.lift_off:
            out.append(f"the engine's tyre left the road at t = {quantity(contact.first_lift_off_s, 's', '.3f')}, "
                       f"{contact.airborne_phases} time(s), {quantity(contact.airborne_time_s, 's', '.3f')} in all, "
                       f"up to {quantity(contact.max_gap_m, 'mm', '.1f')} above it")
        else:
            out.append(f"the engine's tyre stayed on the road (no flight above "
                       f"{quantity(contact.lift_off_gap_m, 'mm', 'g')}; smallest contact force "
                       f"{quantity(contact.min_tyre_force_n, 'N', '.0f')} of "
                       f"{quantity(contact.static_load_n, 'N', '.0f')} static)")
        for t0, what in context.get("feature_times", ()):
            if abs(m.max_error_time - t0) < 0.05:
                out.append(f"the largest error falls within 50 ms of {what} (t = {quantity(t0, 's', '.3f')}): "
                           f"contact at an edge")
                break
    if flights is not None:
        out += _flight_findings(flights)
    if (share := budget.get(worst)) is not None:
        out += _budget_findings(worst, share)
    if linear_model is not None:
        out += _linear_findings(linear_model, tolerance, context.get("kinematic", True))
    return out


def _budget_findings(name: str, share) -> list[str]:
    """The engine's error by integration and contact; beside it the linear model's own."""
    engine_parts = {k: getattr(share, k) for k in ("integration", "contact") if not math.isnan(getattr(share, k))}
    if not engine_parts:  # a flat reference: every NRMSE is nan
        return []
    main = max(engine_parts, key=lambda k: nan_to_zero(engine_parts[k]))
    listed = ", ".join(f"{CAUSE_LABELS[k]} {percent(nan_to_zero(v), '.2g')}" for k, v in engine_parts.items())
    line = f"error budget of {name}, NRMSE by cause: {listed}; {main} is the larger"
    if not math.isnan(share.linearisation):
        line += (f"; the linear model's own error here ({CAUSE_LABELS['linearisation']}) is "
                 f"{percent(share.linearisation, '.2g')}")
    return [line]


def _flight_findings(flights) -> list[str]:
    ref = flights.reference_flights
    if not ref:
        return ["the exact reference's tyre stays on the road throughout"]
    total = sum((f.landing_s if f.landing_s is not None else math.nan) - f.lift_off_s for f in ref)
    out = [f"the exact reference's tyre leaves the road {len(ref)} time(s), first at t = "
           f"{quantity(ref[0].lift_off_s, 's', '.4f')}, up to {quantity(max(f.max_gap_m for f in ref), 'mm', '.2f')}"
           + ("" if math.isnan(total) else f", {quantity(total, 's', '.4f')} in all")]
    if not math.isnan(flights.lift_off_time_error_s):
        out.append(f"flight times, engine against exact: lift-off within {milliseconds(flights.lift_off_time_error_s)}"
                   + ("" if math.isnan(flights.landing_time_error_s)
                      else f", landing within {milliseconds(flights.landing_time_error_s)}")
                   + f", airborne time {milliseconds(flights.airborne_time_error_s, '+.2f')} "
                     f"(tolerance {milliseconds(flights.time_tolerance_s)} plus the lift-off gap over the rate at "
                     f"which the exact gap opens or closes)")
    return out


def _linear_findings(lm, tolerance: float, kinematic: bool) -> list[str]:
    if kinematic:
        if lm.tyre_pulls:
            return [f"the linear tyre pulls on the road from t = {quantity(lm.first_pull_s, 's', '.3f')} (its force "
                    f"reaches {quantity(lm.min_tyre_force_n, 'N', '.0f')}): a real tyre would leave the road there, so "
                    f"this kinematic run tests the integrator, not a car"]
        return []
    worst = max(("seat_disp", "body_disp", "wheel_disp"), key=lambda n: nan_to_zero(lm.channels.get(n, math.nan)))
    err = lm.channels.get(worst, math.nan)
    state = "holds" if lm.valid else "does not hold"
    pull = (f"; its tyre would pull on the road (down to {quantity(lm.min_tyre_force_n, 'N', '.0f')}) from t = "
            f"{quantity(lm.first_pull_s, 's', '.3f')}" if lm.tyre_pulls else "")
    return [f"the linear model {state} here: {worst} NRMSE {_pct(err)} against the exact contact reference "
            f"(tolerance {percent(tolerance, 'g')}){pull}"]


def advice_findings(ladder) -> list[str]:
    """From an advice.Ladder: on a fail the cheapest setting measured to pass (or that none
    did); on a pass a cheaper one that still passes."""
    run, best = ladder.run, ladder.cheapest_pass
    tried = f"{len(ladder.rungs) - 1} other setting(s) graded on this scenario, listed below"
    out = []
    order = ladder.orders.get(run.integrator, math.nan)
    if not math.isnan(order) and not run.passed:
        step = ladder.predicted.get(run.integrator)
        out.append(f"the error of {run.integrator} here falls at order {fmt(order, '.2g')} in the timestep"
                   + ("" if step is None else f"; that order predicts {percent(ladder.target, 'g')} NRMSE at "
                                              f"{quantity(step, 'ms', 'g')}, run to confirm"))
    if not run.passed:
        out.append(f"the cheapest setting measured to pass this scenario: {_setting(best, run)}; {tried}"
                   if best is not None else
                   f"no setting tried passes this scenario ({tried}): try qc-mujoco run --find-settings, or a "
                   f"smaller --timestep")
    elif ladder.cheaper_pass is not None:
        out.append(f"a cheaper setting still passes: {_setting(ladder.cheaper_pass, run)}")
    else:
        out.append(f"no cheaper setting tried passes ({tried})")
    return out


def _setting(rung, run) -> str:
    """'--integrator Euler --timestep 8.3e-05 (body_disp NRMSE 1.21%, flights agree), ...'."""
    flights = "" if rung.flights_agree is None else ", flights agree" if rung.flights_agree else ", flights disagree"
    return (f"--integrator {rung.integrator} --timestep {fmt(rung.timestep, 'g')} ({rung.worst} NRMSE "
            f"{_pct(rung.nrmse)}{flights}), {fmt(rung.cost, '.2g')} s of MuJoCo per simulated second, "
            f"{fmt(rung.cost / run.cost, '.2g')}x the run's")
