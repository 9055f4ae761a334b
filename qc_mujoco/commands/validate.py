"""``qc-mujoco validate``: the validation matrix, a report folder, a summary table.

Exit status 0 when every check passes, 1 when one fails (the summary names it), 2 on bad
input (the command line prints the QcError in one line).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from qc_mujoco import validate
from qc_mujoco.errors import QcError
from qc_mujoco.report import Progress, Report, check_out_dir

DEFAULT_OUT = "out/validate"
EXIT_PASS, EXIT_FAIL = 0, 1


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "validate", help="run the validation matrix and write a report",
        description="Run the validation matrix (integrator convergence, MuJoCo's linearised modes, the engine's "
                    "frequency response, an agreement map over the pothole, sanity checks) and write a report "
                    "(report.md, PNG figures, data.json) to --out. Exit status 0 when every check passes, 1 when "
                    "one fails, 2 on bad input.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--quick", action="store_true", help="smaller matrix (under 2 minutes on 2 cores)")
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR", help="report folder (replaced whole)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the summary table")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    config = validate.QUICK if args.quick else validate.FULL
    out = Path(args.out)
    check_out_dir(out)  # a bad --out fails now, not after the matrix
    with Report(out, f"qc-mujoco validation ({config.name})") as report:  # fails here, early, on a bad --out
        bar = Progress(validate.work(config), f"validate ({config.name})")
        result = validate.run_matrix(config, progress=bar.step)
        data = validate.to_dict(result)
        data["report"] = str(out / "report.md")
        _write(report, result, data)
    if args.json:
        print(json.dumps(data, indent=1, allow_nan=False))
    else:
        print(format_summary(result, out))
    return EXIT_PASS if result.passed else EXIT_FAIL


# --------------------------------------------------------------------------------------
# Text


def _pct(x: float, digits: int = 3) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{100 * x:+.{digits}g}%"


def format_summary(result: validate.Validation, out: Path) -> str:
    cfg = result.config
    width = max(len(c.name) for c in result.checks)
    lines = [f"qc-mujoco validate ({cfg.name}): {result.runs} MuJoCo runs, {result.wall_time_s:.0f} s; "
             f"report in {out / 'report.md'}", "",
             f"{'check':<{width}}  result  detail"]
    for c in result.checks:
        lines.append(f"{c.name:<{width}}  {'PASS' if c.passed else 'FAIL':<6}  {c.detail}")
    lines += ["", "convergence order (lowest-highest over cases):  " + ", ".join(
        f"{i} {lo:.2f}-{hi:.2f}" for i, (lo, hi) in result.convergence.orders.items())]
    steps = cfg.mode_check_timesteps
    lines.append("mode frequencies, MuJoCo's linearisation against the reference: largest |relative error| over "
                 "the 3 modes")
    lines.append(f"  {'car':<4}{'integrator':<13}" + "".join(f"{f'{dt * 1e3:g} ms':>11}" for dt in steps))
    for vehicle in cfg.vehicles:
        for integ in validate.INTEGRATORS:
            by_dt = {r.timestep: r for r in result.modes.rows if r.vehicle == vehicle and r.integrator == integ}
            cells = [f"{100 * abs(by_dt[dt].freq_rel_error).max():>10.3g}%" if dt in by_dt else f"{'-':>11}"
                     for dt in steps]
            note = "  (mjd_transitionFD refuses it: mj_step differences, not graded)" \
                if integ in result.modes.excluded else ""
            lines.append(f"  {vehicle.upper():<4}{integ:<13}" + "".join(cells) + note)
    f = result.frequency
    lines.append(f"frequency response: max |engine - analytic| {f.max_error_db:.3g} dB over {f.band_hz[0]:g}-"
                 f"{f.band_hz[1]:g} Hz where coherence > {f.coherence_min:g}")
    s = validate.agreement_summary(result.agreement)
    w = s["worst_linear_cell"]
    worst = (f"; worst without lift-off {100 * w['nrmse']:.2g}% ({w['vehicle'].upper()}, {w['speed_m_s']:g} m/s, "
             f"{100 * w['depth_m']:g} cm deep, {100 * w['length_m']:g} cm long)") if w else ""
    lines.append(f"agreement map: {s['cells']} pothole cells; lift-off engine {s['engine_lift_off']}, reference "
                 f"{s['reference_predicts_lift_off']}, agree in {s['lift_off_agree']}; "
                 f"{s['linear_regime_above_tolerance']} of {s['linear_regime']} cells without lift-off above the "
                 f"{100 * result.agreement.tolerance:g}% NRMSE tolerance{worst} (not graded)")
    lines += ["", "PASSED: every check" if result.passed else "FAILED: " + "; ".join(result.failed)]
    return "\n".join(lines)


# --------------------------------------------------------------------------------------
# The report folder


def _write(report: Report, result: validate.Validation, data: dict) -> None:
    from qc_mujoco import validate_plots

    cfg = result.config
    figs = {f.name: f for f in validate_plots.figures(result)}
    report.text(f"{'All checks pass.' if result.passed else 'FAILED: ' + '; '.join(result.failed)} "
                f"{result.runs} MuJoCo runs in {result.wall_time_s:.0f} s (matrix '{cfg.name}'). "
                f"MuJoCo {result.provenance.get('mujoco')}, qc_mujoco {result.provenance.get('qc_mujoco')}.")
    report.table(["check", "result", "detail"], [[c.name, "PASS" if c.passed else "**FAIL**", c.detail]
                                                 for c in result.checks])

    conv = result.convergence
    report.text("## 1. Integrator convergence\n\n"
                f"Kinematic {' and '.join(cfg.convergence_scenarios)} (no contact: the error is integration error "
                f"alone) with every integrator at {len(conv.timesteps)} timesteps. Error: "
                + data["method"]["convergence_error"] + ". Order: " + data["method"]["order_fit"] + ".")
    header = ["integrator", "order (lowest)", "order (highest)"] + [f"{dt * 1e3:g} ms" for dt in conv.timesteps]
    rows = []
    for integ, entry in data["convergence"].items():
        rows.append([integ, entry["order"], entry["order_max"]] + [
            f"{e:.2e}" if e is not None else "-" for e in entry["error"]])
    report.table(header, rows)
    _figure(report, figs["convergence"])

    modes = result.modes
    excluded = "; ".join(f"**{k}**: `{v}` (its documentation says so too); it is linearised here by centred "
                         f"differences of `mj_step` instead, shown but not graded" for k, v in modes.excluded.items())
    report.text("## 2. Modes of MuJoCo's linearisation\n\n" + data["method"]["modes"] + ". "
                f"Excluded from mjd_transitionFD: {excluded or 'none'}. Signed relative errors of the natural "
                "frequency (f) and damping ratio (zeta), MuJoCo against linear_ref:")
    for vehicle in cfg.vehicles:
        ref = modes.reference[vehicle]
        labels = modes.rows[0].labels
        report.text(f"**{vehicle.upper()}**, reference: " + ", ".join(
            f"{lab} {ref.freqs_hz[i]:.3f} Hz, zeta {ref.damping_ratios[i]:.3f}" for i, lab in enumerate(labels)))
        header = ["integrator", "timestep"] + [f"{lab} f" for lab in labels] + [f"{lab} zeta" for lab in labels]
        rows = [[r.integrator, f"{r.timestep * 1e3:g} ms"] + [_pct(e) for e in r.freq_rel_error]
                + [_pct(e) for e in r.damping_rel_error]
                for r in modes.rows if r.vehicle == vehicle and r.timestep in cfg.mode_check_timesteps]
        report.table(header, rows)
    _figure(report, figs["modes_frequency"])
    _figure(report, figs["modes_damping"])

    f = result.frequency
    report.text("## 3. Frequency response measured from the engine\n\n"
                f"The kinematic road carries a random-phase multisine ({f.lines} lines, {f.band_hz[0]:g}-"
                f"{f.band_hz[1]:g} Hz, {cfg.fr_rms_m * 1e3:g} mm RMS, period {f.period_s:g} s); after one period "
                f"for the transient, {f.periods} periods are analysed: " + data["method"]["frequency_response"]
                + f". Largest magnitude error where the coherence exceeds {f.coherence_min:g}: "
                  f"**{f.max_error_db:.3g} dB**.")
    per = data["frequency_response"]["max_error_db_by_output"]
    report.table(["vehicle"] + [f"{n} [dB]" for n in validate.BODE_OUTPUTS],
                 [[v.upper()] + [per[v][n] for n in validate.BODE_OUTPUTS] for v in per])
    _figure(report, figs["frequency_response"])

    s = data["agreement_map"]["summary"]
    a = result.agreement
    report.text("## 4. Agreement map over the pothole\n\n"
                f"Sharp-edged potholes, {len(a.lengths_m)} lengths x {len(a.depths_m)} depths x {len(a.speeds_m_s)} "
                f"speeds per car ({s['cells']} cells), each through the runner (engine, reference, comparison). "
                f"The engine's tyre leaves the road in {s['engine_lift_off']} cells, the reference predicts it in "
                f"{s['reference_predicts_lift_off']}; they agree in {s['lift_off_agree']} (engine only: "
                f"{s['engine_only']}, reference only: {s['reference_only']}). Of the {s['linear_regime']} cells "
                f"with no lift-off on either side, {s['linear_regime_above_tolerance']} exceed the "
                f"{100 * a.tolerance:g}% NRMSE tolerance. The runner's error budget (a kinematic twin on the same "
                f"road samples) puts integration's share at {_share(s['max_integration_nrmse'])} NRMSE at most: "
                f"the rest is contact at the sharp edges, the light tread and the rolling-wheel input, i.e. the "
                f"limits of the linear model, not of the integrator. This map is a finding, not a graded check.")
    _figure(report, figs["agreement_nrmse"])
    _figure(report, figs["agreement_lift_off"])

    sane = result.sanity
    report.text("## 5. Sanity checks\n\nStatic drift in 1 s on a flat road (largest displacement of any mass, "
                "and of the tread where there is contact):")
    report.table(["vehicle", "road", "integrator", "drift [m]"],
                 [[v.upper(), road, i, f"{d:.2g}"] for (v, road, i), d in sane.static_drift_m.items()])
    if result.warned_runs:
        report.text("Runs with MuJoCo warnings:")
        report.table(["run", "warnings"], [[k, json.dumps(v)] for k, v in result.warned_runs.items()])
    report.text("## Provenance\n\n" + ", ".join(f"{k} {v}" for k, v in result.provenance.items()))
    report.data("summary", data)


def _share(x) -> str:
    return "-" if x is None else f"{100 * x:.2g}%"


def _figure(report: Report, figure) -> None:
    report.figure(figure.name, figure.fig, data=figure.data, caption=figure.caption)

