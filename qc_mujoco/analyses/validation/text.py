"""The words of ``qc-mujoco validate``: the terminal summary and the report's prose, written from
the computed results and the constants they describe."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from qc_mujoco.sim.linearise import METHOD_FD, METHOD_STEPS
from qc_mujoco.fileio.formatting import fmt, milliseconds, percent, quantity
from qc_mujoco.fileio.report import Report
from qc_mujoco.analyses.figures import Plot, add
from qc_mujoco.analyses.validation import matrix
from qc_mujoco.analyses.validation.agreement import agreement_summary
from qc_mujoco.analyses.validation.config import INTEGRATORS
from qc_mujoco.grading.flights import MIN_FLIGHT_S
from qc_mujoco.analyses.validation.convergence import ROUNDOFF_FLOOR
from qc_mujoco.analyses.validation.linear import BODE_OUTPUTS, FrequencyCheck
from qc_mujoco.analyses.validation.grading import cell_words, map_steps
from qc_mujoco.analyses.validation.sanity import STATIC_SECONDS

# Integration "is the smaller part" of the map's error when its share of every cell above
# the tolerance is below this fraction of the cell's NRMSE.
MINOR_SHARE = 0.5
COINCIDE_DB = 0.01  # dB: the cars' error curves "coincide" when closer than this everywhere
PLOTS = "qc_mujoco.analyses.validation.plots:"  # the drawing functions' module (matplotlib)


def _bode_caption(freq: FrequencyCheck) -> str:
    lag_deg = 360.0 * freq.band_hz[1] * freq.timestep / 2.0  # the hold's: half a step at the band's top
    caption = ("Engine transfer functions (Welch, H = Pxy/Pxx) over the analytic ones. The magnitude error is the "
               f"road's zero-order hold, sinc(f dt), and so is the phase lag growing to "
               f"{quantity(lag_deg, 'deg', '.2g')} at {quantity(freq.band_hz[1], 'Hz', 'g')} "
               f"(half a step)")
    diffs = [np.abs(freq.transfer(v, out).error_db - freq.transfer(freq.vehicles[0], out).error_db)
             for out in BODE_OUTPUTS for v in freq.vehicles[1:]]  # each other car against the first
    if diffs and all(np.nanmax(d) < COINCIDE_DB for d in diffs if np.any(np.isfinite(d))):
        caption += f"; {' and '.join(v.upper() for v in freq.vehicles)} coincide in the error and coherence rows"
    return caption + "."


def plots(result: matrix.Validation) -> dict:
    """Every figure of the report (name -> Plot), with its data and caption."""
    cfg, modes, amap = result.config, matrix.modes_dict(result.modes), matrix.agreement_dict(result.agreement)
    excluded = ", ".join(f"{k} ({v})" for k, v in result.modes.excluded.items()) or "none"
    return {p.name: p for p in [
        Plot("convergence", PLOTS + "convergence_figure", (result.convergence, cfg),
             f"Relative error against timestep; orders fitted over the filled points (error > "
             f"{fmt(ROUNDOFF_FLOOR, 'g')}; none finer after one below).", matrix.convergence_dict(result.convergence)),
        Plot("modes_frequency", PLOTS + "mode_error_figure", (result.modes, cfg, "frequency"),
             "Relative error of each mode's natural frequency; mjd_transitionFD excludes: " + excluded + ".", modes),
        Plot("modes_damping", PLOTS + "mode_error_figure", (result.modes, cfg, "damping"),
             "Relative error of each mode's damping ratio (same linearisations).", modes),
        Plot("frequency_response", PLOTS + "bode_figure", (result.frequency, cfg.bode_tolerance_db),
             _bode_caption(result.frequency), matrix.bode_dict(result.frequency)),
        Plot("agreement_nrmse", PLOTS + "agreement_nrmse_figure", (result.agreement,),
             "Largest displacement NRMSE per pothole cell against the exact contact reference: MuJoCo's and the "
             "linear model's rows, with the engine's and the exact reference's lift-off boundaries.", amap),
        Plot("agreement_lift_off", PLOTS + "agreement_lift_off_figure", (result.agreement,),
             "Lift-off in the engine against the exact contact reference.", amap),
        Plot("contact_convergence", PLOTS + "contact_convergence_figure", (result.contact,),
             "Displacement NRMSE against the exact contact reference over timestep; dotted: the levels whose "
             "largest timestep the report gives.", matrix.contact_dict(result.contact)),
    ]}


def _pct_of(cell, spec: str = ".3g") -> str:
    """'x% (CAR, speed, depth, length)' of a Cell ('-' for None)."""
    return "-" if cell is None else f"{percent(cell.nrmse, spec)} ({cell_words(cell)})"


def _stop_words(c) -> str:
    """A stops cell's grade and stops in words, from its numbers."""
    if c.run is None:
        return "diverged"
    engaged = ", ".join(f"{stop} {n}x" for stop, n in c.reference_engagements)
    ref, eng = dict(c.reference_max_travel_m), dict(c.engine_max_travel_m)
    travel = ", ".join(f"{stop} {quantity(ref[stop], 'mm', '.3g')} (engine {quantity(eng[stop], 'mm', '.3g')})"
                       for stop in ref)
    return (f"{c.run.verdict.upper()}, NRMSE {percent(c.run.nrmse, '.3g')} (linear model, which has no stops, "
            f"{percent(c.run.linear_model_nrmse, '.3g')}); reference engages {engaged}; largest travel past the "
            f"clearance {travel}; {c.run.missed_flights} flight(s) missed")


def format_summary(result: matrix.Validation, out: Path) -> str:
    """The terminal summary: the checks, then the headline numbers of each part."""
    cfg = result.config
    width = max(len(c.name) for c in result.checks)
    lines = [f"qc-mujoco validate ({cfg.name}): {result.runs} MuJoCo runs, {quantity(result.wall_time_s, 's', '.0f')}; "
             f"report in {out / 'report.md'}", "",
             f"{'check':<{width}}  result  detail"]
    lines += [f"{c.name:<{width}}  {'PASS' if c.passed else 'FAIL':<6}  {c.detail}" for c in result.checks]
    lines += ["", "convergence order (lowest-highest over cases):  " + ", ".join(
        f"{o.integrator} {fmt(o.lowest, '.2f')}-{fmt(o.highest, '.2f')}" for o in result.convergence.orders)]
    steps = cfg.mode_check_timesteps
    n_modes = len(result.modes.rows[0].labels) if result.modes.rows else 0
    lines += ["mode frequencies, MuJoCo's linearisation against the reference: largest |relative error| over "
              f"the {n_modes} modes",
              f"  {'car':<4}{'integrator':<13}" + "".join(f"{milliseconds(dt, 'g'):>11}" for dt in steps)]
    for vehicle in cfg.vehicles:
        for integ in INTEGRATORS:
            by_dt = result.modes.rows_of(vehicle, integ)
            cells = [f"{percent(abs(by_dt[dt].freq_rel_error).max(), '.3g'):>11}" if dt in by_dt else f"{'-':>11}"
                     for dt in steps]
            note = f"  ({METHOD_FD} refuses it: {METHOD_STEPS}, not graded)" if integ in result.modes.excluded else ""
            lines.append(f"  {vehicle.upper():<4}{integ:<13}" + "".join(cells) + note)
    f = result.frequency
    lines.append(f"frequency response: max |engine - analytic| {quantity(f.max_error_db, 'dB', '.3g')} over "
                 f"{fmt(f.band_hz[0], 'g')}-{quantity(f.band_hz[1], 'Hz', 'g')} where coherence > "
                 f"{fmt(f.coherence_min, 'g')}")
    s, a = agreement_summary(result.agreement), result.agreement
    linear = f"; worst without lift-off {_pct_of(s.worst_linear_cell, '.2g')}" if s.worst_linear_cell else ""
    lines.append(f"agreement map ({a.integrator} at {map_steps(a)}, against the exact contact "
                 f"reference): {s.passed} of {s.cells} pothole cells pass; worst NRMSE {_pct_of(s.worst_cell)}; "
                 f"{s.missed_flights} reference flight(s) missed; lift-off engine {s.engine_lift_off}, reference "
                 f"{s.reference_predicts_lift_off}, agree in {s.lift_off_agree}; linear model worst "
                 f"{_pct_of(s.worst_linear_model_cell)}, outside the {percent(a.tolerance, 'g')} tolerance in "
                 f"{s.linear_model_invalid} cells{linear}")
    lines += [f"stops cell {c.label}: {_stop_words(c)}" for c in a.stops]
    for s in result.contact.series:
        reach = ", ".join(f"{percent(level, 'g')} at {_ms(dt)}" for level, dt in s.largest_timestep_for)
        lines.append(f"contact convergence {s.vehicle.upper()} {s.case.name}: order {fmt(s.fit.order, '.2f')}, NRMSE "
                     + ", ".join(f"{percent(e, '.3g')}" for e in s.nrmse) + f" at "
                     + ", ".join(fmt(1e3 * dt, "g") for dt in s.timesteps) + f" ms; largest timestep for {reach}")
    lines += ["", "PASSED: every check" if result.passed else "FAILED: " + "; ".join(result.failed)]
    return "\n".join(lines)


def _ms(dt: float | None) -> str:
    return "none tested" if dt is None else milliseconds(dt, "g")


def _contact_section(report: Report, result: matrix.Validation, figs: dict) -> None:
    if not result.contact.series:
        return
    cars = "/".join(v.upper() for v in result.config.contact_cars)
    report.text("## 5. Contact convergence\n\n"
                f"Terrain runs, the tyre free to leave the road, for {cars} "
                f"at a ladder of timesteps, against the exact contact reference (linear_ref.simulate_contact: the "
                f"same three masses on a massless unilateral tyre, each phase propagated exactly, every lift-off "
                f"and landing located inside its sample interval) on the same enveloped road samples. Error: the "
                f"largest displacement NRMSE of seat, body and wheel. Order: fitted as in section 1. 'Largest "
                f"timestep for' a level: the largest timestep at which it and every smaller one tested meet the "
                f"level. Missed flights: reference flights of {milliseconds(MIN_FLIGHT_S, 'g')} or more during which "
                f"the engine's tyre never left the road, at each timestep (as the runner grades a run).")
    for s in result.contact.series:
        reach = ", ".join(f"{percent(level, 'g')}: {_ms(dt)}" for level, dt in s.largest_timestep_for)
        report.text(f"**{s.vehicle.upper()}, {s.case.name}** ({s.case.label}; {s.integrator}): fitted "
                    f"order {fmt(s.fit.order, '.2f')}; largest timestep for {reach}.")
        report.table(["timestep", "NRMSE", "worst channel", "reference flights", "missed flights"],
                     [[f"{milliseconds(dt, 'g')}", f"{percent(e, '.3g')}", w, int(nf), int(nm)]
                      for dt, e, w, nf, nm in zip(s.timesteps, s.nrmse, s.worst_channel, s.reference_flights,
                                                  s.missed_flights)])
    add(report, figs["contact_convergence"])


def _agreement_section(report: Report, result: matrix.Validation, figs: dict) -> None:
    s, a = agreement_summary(result.agreement), result.agreement
    flights = (f"lift-off times within {milliseconds(s.max_lift_off_time_error_s, '.2g')} and landings within "
               f"{milliseconds(s.max_landing_time_error_s, '.2g')} of the reference's (bound "
               f"{milliseconds(a.flight_time_tolerance_s, '.2g')})" if s.max_lift_off_time_error_s is not None
               else "no flight to time")
    report.text("## 4. Agreement map over the pothole\n\n"
                f"Sharp-edged potholes, {len(a.lengths_m)} lengths x {len(a.depths_m)} depths x {len(a.speeds_m_s)} "
                f"speeds per car ({s.cells} cells), each through the runner at the pothole's default settings "
                f"({a.integrator} at {map_steps(a)}) and graded against the exact contact reference "
                f"(linear_ref.simulate_contact on the same enveloped road): pass when every displacement NRMSE is "
                f"within {percent(a.tolerance, 'g')} and the flights agree. **{s.passed} of {s.cells} cells pass** "
                f"({s.failed} fail, {s.diverged} diverged); the worst NRMSE is {_pct_of(s.worst_cell)}. "
                f"{s.missed_flights} reference flight(s) of {milliseconds(MIN_FLIGHT_S, 'g')} or more were missed "
                f"({s.spurious_flights} spurious); {flights}. The engine's tyre leaves the road in "
                f"{s.engine_lift_off} cells, the reference's in {s.reference_predicts_lift_off}; they agree in "
                f"{s.lift_off_agree} (engine only: {s.engine_only}, reference only: {s.reference_only}). Of the "
                f"{s.linear_regime} cells with no lift-off on either side, {s.linear_regime_above_tolerance} exceed "
                f"the tolerance. {_integration_conclusion(s)}")
    report.text(f"The linear model (its tyre bilateral) under test against the same exact reference, the second "
                f"map: its worst displacement NRMSE is {_pct_of(s.worst_linear_model_cell)}, and it is outside "
                f"the {percent(a.tolerance, 'g')} tolerance in {s.linear_model_invalid} of {s.cells} cells"
                + (f", where MuJoCo's worst is {_pct_of(s.worst_cell)}." if s.worst_cell is not None else "."))
    if a.stops:
        report.text("Cells with bump and rebound stops (the presets have none; switched on here), graded alike, the "
                    "exact reference switching on the stops too:")
        report.table(["cell", "result"], [[c.label, _stop_words(c)] for c in a.stops])
    add(report, figs["agreement_nrmse"])
    add(report, figs["agreement_lift_off"])


def _integration_conclusion(s) -> str:
    """What the error budget says about the map (s: an AgreementSummary)."""
    head = (f"The runner's error budget (a kinematic twin on the same road samples) puts integration's share at "
            f"{percent(s.max_integration_nrmse, '.2g')} NRMSE at most")
    if s.max_integration_fraction is None:
        return head + "; no cell exceeds the tolerance."
    if s.max_integration_fraction < MINOR_SHARE:
        return (head + f", at most {percent(s.max_integration_fraction, '.2g')} of the NRMSE of any cell above the "
                f"tolerance: there the error is mostly contact at the sharp edges, the light tread and the "
                f"rolling-wheel input, not the integrator.")
    return (head + f"; in a cell above the tolerance integration is {percent(s.max_integration_fraction, '.2g')} "
            f"of its NRMSE: there the integrator's error is not the smaller part.")


def write_report(report: Report, result: matrix.Validation, data: dict) -> None:
    """The report folder's Markdown, figures and data.json (``data``: matrix.to_dict)."""
    cfg, m, figs = result.config, matrix.methods(result), plots(result)
    report.text(f"{'All checks pass.' if result.passed else 'FAILED: ' + '; '.join(result.failed)} "
                f"{result.runs} MuJoCo runs in {quantity(result.wall_time_s, 's', '.0f')} (matrix '{cfg.name}'). "
                f"MuJoCo {result.provenance.get('mujoco')}, qc_mujoco {result.provenance.get('qc_mujoco')}.")
    report.table(["check", "result", "detail"], [[c.name, "PASS" if c.passed else "**FAIL**", c.detail]
                                                 for c in result.checks])

    conv = result.convergence
    report.text("## 1. Integrator convergence\n\n"
                f"Kinematic {' and '.join(cfg.convergence_scenarios)} (no contact: the error is integration error "
                f"alone) with every integrator at {len(conv.timesteps)} timesteps ('-': not run, under the round-off "
                f"floor at a coarser one, or diverged). "
                f"Error: {m.convergence_error}. Order: {m.order_fit}.")
    header = ["integrator", "order (lowest)", "order (highest)"] + [f"{milliseconds(dt, 'g')}" for dt in conv.timesteps]
    report.table(header, [[o.integrator, o.lowest, o.highest] + [fmt(e, ".2e")
                                                                   for e in o.worst_error] for o in conv.orders])
    add(report, figs["convergence"])

    modes = result.modes
    excluded = "; ".join(f"**{k}**: `{v}` (its documentation says so too); it is linearised here by centred "
                         f"differences of `mj_step` instead, shown but not graded" for k, v in modes.excluded.items())
    report.text(f"## 2. Modes of MuJoCo's linearisation\n\n{m.modes}. "
                f"Excluded from {METHOD_FD}: {excluded or 'none'}. Signed relative errors of the natural "
                "frequency (f) and damping ratio (zeta), MuJoCo against linear_ref:")
    labels = modes.rows[0].labels
    for vehicle in cfg.vehicles:
        ref = modes.reference[vehicle]
        report.text(f"**{vehicle.upper()}**, reference: " + ", ".join(
            f"{lab} {quantity(ref.freqs_hz[i], 'Hz', '.3f')}, zeta {fmt(ref.damping_ratios[i], '.3f')}"
            for i, lab in enumerate(labels)))
        report.table(["integrator", "timestep"] + [f"{n} f" for n in labels] + [f"{n} zeta" for n in labels],
                     [[r.integrator, milliseconds(r.timestep, "g")]
                      + [percent(e, "+.3g") for e in (*r.freq_rel_error, *r.damping_rel_error)]
                      for r in modes.rows if r.vehicle == vehicle and r.timestep in cfg.mode_check_timesteps])
    add(report, figs["modes_frequency"])
    add(report, figs["modes_damping"])

    f = result.frequency
    report.text("## 3. Frequency response measured from the engine\n\n"
                f"The kinematic road carries a random-phase multisine ({f.lines} lines, {fmt(f.band_hz[0], 'g')}-"
                f"{quantity(f.band_hz[1], 'Hz', 'g')}, {quantity(cfg.fr_rms_m, 'mm', 'g')} RMS, period "
                f"{quantity(f.period_s, 's', 'g')}); after one period for the transient, {f.periods} periods are "
                f"analysed: {m.frequency_response}. Largest magnitude "
                f"error where the coherence exceeds {fmt(f.coherence_min, 'g')}: "
                f"**{quantity(f.max_error_db, 'dB', '.3g')}**.")
    report.table(["vehicle"] + [f"{n} [dB]" for n in BODE_OUTPUTS],
                 [[v.upper()] + [f.transfer(v, n).max_error_db for n in BODE_OUTPUTS] for v in f.vehicles])
    add(report, figs["frequency_response"])

    _agreement_section(report, result, figs)

    _contact_section(report, result, figs)

    sane = result.sanity
    report.text(f"## 6. Sanity checks\n\nStatic drift in {quantity(STATIC_SECONDS, 's', 'g')} on a flat road (largest "
                "displacement of any mass, and of the tread where there is contact):")
    report.table(["vehicle", "road", "integrator", "drift [m]"],
                 [[d.vehicle.upper(), d.road, d.integrator, fmt(d.drift_m, ".2g")] for d in sane.static_drift])
    if result.warned_runs:
        report.text("Runs with MuJoCo warnings:")
        report.table(["run", "warnings"], [[k, json.dumps(v)] for k, v in result.warned_runs.items()])
    report.text("## Provenance\n\n" + ", ".join(f"{k} {v}" for k, v in result.provenance.items()))
    report.data("summary", data)

