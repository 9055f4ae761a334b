"""``qc-mujoco paper``: the paper's ICE-vs-EV analysis, reproduced and checked, as a report.

The numbers come from qc_mujoco.paper, the figures from qc_mujoco.paper_plots; this module
only lays them out (Markdown tables, PNG figures, data.json) with qc_mujoco.report.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time

import numpy as np

from linear_ref import PRESETS
from qc_mujoco import paper
from qc_mujoco.errors import QcError
from qc_mujoco.report import VEHICLE_LABELS, Report, check_out_dir

DEFAULT_OUT = os.path.join("out", "paper")
DATA_STEP_S = 0.005  # step-response series in data.json every 5 ms (the runs are at 1 ms)


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "paper", help="reproduce and check the paper's ICE-vs-EV analysis (report with figures)",
        description="Reproduce Kulkarni et al. (2017) for the ICE and the EV with the exact linear reference "
                    "and MuJoCo: Table 2 and derived constants, the step responses of Figures 5-10, the Bode "
                    "plot of Figure 11, every claim checked with numbers, and beyond the paper ISO 2631-1 "
                    "comfort, road holding and working space on seeded ISO 8608 roads and over an "
                    "unsprung-mass sweep. Writes DIR/report.md, PNG figures and DIR/data.json.",
    )
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR", help=f"report folder [default: {DEFAULT_OUT}]")
    p.add_argument("--jobs", type=int, default=paper.FULL.jobs, metavar="N",
                   help=f"worker processes for the ISO-road runs [default: {paper.FULL.jobs}]")
    # A reduced configuration (one road, two masses, 2 s runs) for tests.
    p.add_argument("--quick", action="store_true", help=argparse.SUPPRESS)
    p.set_defaults(func=run)


def run(args) -> int:
    check_out_dir(args.out)  # a bad --out fails now, not after minutes of work
    if args.jobs < 1:
        raise QcError(f"--jobs must be at least 1, got {args.jobs}")
    config = paper.QUICK if args.quick else dataclasses.replace(paper.FULL, jobs=args.jobs)
    start = time.perf_counter()
    analysis = paper.analyse(config, progress=True)
    path = write_report(analysis, args.out, wall_s=time.perf_counter() - start)
    print(format_summary(analysis))
    print(f"\nreport: {path}  ({time.perf_counter() - start:.0f} s)")
    sys.stdout.flush()
    return 0


# --- formatting helpers -----------------------------------------------------------------


def _f(x, fmt: str = ".3g") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, fmt)


def _pair(a, b, fmt: str = ".3f") -> str:
    return f"{_f(a, fmt)} / {_f(b, fmt)}"


def _yes(flag: bool) -> str:
    return "yes" if flag else "**no**"


def _ratio(engine: float, reference: float) -> str:
    if reference == 0 or not (math.isfinite(engine) and math.isfinite(reference)):
        return "-"
    return f"{engine / reference:.3g}"


def _claim_row(c) -> list:
    cl, p, q = c.claim, c.primary, c.closest
    implied = f"{paper.change_of_ev(cl.ice_s, cl.ev_s):.1f}% of EV ({paper.change_of_ice(cl.ice_s, cl.ev_s):.0f}% of ICE)"
    by = c.reproduced_by
    times = "yes" if p.reproduces else ("only " + by[0].description if by else "**no**")
    change = f"{c.change_pct:+.1f}%" + (f" (within {c.change_tolerance_pct:.1f} points)"
                                        if math.isfinite(c.change_tolerance_pct) else " (at least the bound)")
    return [f"{cl.response} ({cl.figures})", _pair(cl.ice_s, cl.ev_s, "g"), _pair(p.ice_s, p.ev_s),
            _pair(*c.primary_mujoco), q.description, _pair(q.ice_s, q.ev_s), f"{100 * q.error:.0f}%",
            f"{cl.change_text}; its times: {implied}", change, _yes(c.ev_slower), times,
            _yes(c.change_holds)]


CLAIM_HEADER = ["response", "paper ICE / EV [s]", "testbed 2% ICE / EV [s]", "MuJoCo 2% ICE / EV [s]",
                "closest searched criterion", "its ICE / EV [s]", "its worst error", "paper's change",
                "testbed change (2%), of EV", "EV slower", "times reproduced (first criterion that does)",
                "change holds"]


BODE_CLAIM_LABELS = {
    "no_minus_180_crossover_in_band": "no -180 deg phase crossover in 1-1.5 Hz",
    "magnitude_below_10db_in_band": "magnitude below 10 dB in 1-1.5 Hz",
    "ev_differs_slightly_in_band": "EV differs only slightly in 1-1.5 Hz",
    "ev_differs_only_in_band": "... and only there (1-18 Hz)",
}


def format_summary(a: paper.PaperAnalysis) -> str:
    """A short plain-text summary for the terminal: the claims and the headline checks."""
    worst = max(s.max_nrmse for s in a.steps.values())
    lines = [f"Settling-time claims (road step, exact reference; MuJoCo's step runs agree to NRMSE {worst:.1e}):",
             f"  {'response':<27} {'paper ICE/EV':>13} {'2% ICE/EV':>13} {'closest ICE/EV':>15}  times  change"]
    for c in a.claims:
        cl, p, q = c.claim, c.primary, c.closest
        lines.append(f"  {cl.response:<27} {cl.ice_s:>6g}/{cl.ev_s:<6g} {p.ice_s:6.3f}/{p.ev_s:<6.3f} "
                     f"{q.ice_s:7.3f}/{q.ev_s:<7.3f}  {'yes' if c.reproduced_by else 'no':<5}  "
                     f"{c.change_pct:+.1f}% vs {cl.change_text}: {'holds' if c.change_holds else 'does not hold'}")
    h = a.bode_checks["holds"]
    lines += ["Bode claims (seat displacement per road displacement):"]
    lines += [f"  {BODE_CLAIM_LABELS[k]}: {'holds' if v else 'does not hold'}" for k, v in h.items()]
    k = a.conclusion
    lines += ["Conclusion:",
              f"  EV slightly harsher: Bode peak {k['bode_peak_diff_db']:+.2f} dB "
              f"({'holds' if k['harsher_bode'] else 'does not hold'}); ISO 2631-1 a_w EV/ICE (MuJoCo) "
              f"{_range(k['a_w_ratio_ev_over_ice']['engine'], '.4f')} "
              f"({'holds' if k['harsher_iso2631'] else 'does not hold'})",
              f"  within the comfortable range: seat resonance {_pair(*k['bode_peak_hz'].values(), '.2f')} Hz "
              f"({', '.join(k['paper_band_of_peak'].values())}; "
              f"{'holds' if k['comfortable_paper_bands'] else 'does not hold'}); EV not uncomfortable (ISO 2631-1, "
              f"MuJoCo) on {len(k['ev_roads_not_uncomfortable'])} of {len(k['ev_reactions'])} roads"]
    return "\n".join(lines)


def summary_points(a: paper.PaperAnalysis) -> list[str]:
    """The headline findings, each a sentence with its numbers."""
    claims = a.claims
    reproduced = [c for c in claims if c.reproduced_by]
    changes = [c for c in claims if c.change_holds]
    worst = max(claims, key=lambda c: c.closest.error)
    k, h = a.conclusion, a.bode_checks["holds"]
    eng_ratios = np.asarray(k["a_w_ratio_ev_over_ice"]["engine"], dtype=float)
    iso_word = ("slightly harsher" if k["harsher_iso2631"] else
                "harsher" if eng_ratios.size and np.all(eng_ratios > 1.0) else
                "not harsher" if eng_ratios.size and np.all(eng_ratios <= 1.0) else "harsher on some roads only")
    diff = k["bode_peak_diff_db"]
    bode_word = ("slightly harsher by the Bode plot" if k["harsher_bode"] else
                 "harsher by the Bode plot, more than slightly" if diff > 0 else "not harsher by the Bode plot")
    bode_join = "and" if (k["harsher_bode"] == k["harsher_iso2631"]) else "but"
    inside = [n.upper() for n in paper.VEHICLES if k["paper_band_of_peak"][n] == "comfortable"]
    bands = (f"the seat resonance lies inside the paper's comfortable 1-1.5 Hz band for {', '.join(inside)}" if inside
             else "both seat resonances lie outside the paper's comfortable 1-1.5 Hz band")
    out = [
        f"Settling times: {len(reproduced)} of {len(claims)} of the paper's ICE/EV pairs are reproduced from its own "
        f"Table 2 under any searched criterion (2% band: e.g. sprung-mass velocity {claims[0].primary.ice_s:.2f} / "
        f"{claims[0].primary.ev_s:.2f} s against the paper's {claims[0].claim.ice_s:g} / {claims[0].claim.ev_s:g} s; "
        f"the worst, {worst.claim.response}, is {100 * worst.closest.error:.0f}% off even under its closest criterion). "
        f"The EV settles later in {sum(c.ev_slower for c in claims)} of {len(claims)}; the stated change holds for "
        f"{len(changes)} ({', '.join(c.claim.response for c in changes) or 'none'}).",
        "Bode (seat displacement per road displacement): "
        + "; ".join(f"{BODE_CLAIM_LABELS[key]}: {'holds' if ok else 'does not hold'}" for key, ok in h.items()) + ".",
        f"Conclusion: the EV's seat resonance peak is {abs(diff):.2f} dB {'higher' if diff > 0 else 'lower'} than "
        f"the ICE's ({bode_word}), {bode_join} its ISO 2631-1 a_w is "
        f"{_range(k['a_w_ratio_ev_over_ice']['engine'], '.4f')} x the ICE's on the ISO roads (MuJoCo, every road; "
        f"the reference {_range(k['a_w_ratio_ev_over_ice_reference_linear'], '.4f')} on the "
        f"{len(k['linear_roads'])} where both runs are linear): {iso_word}. "
        f"Seat resonances ICE {k['bode_peak_hz']['ice']:.2f} Hz, EV {k['bode_peak_hz']['ev']:.2f} Hz: {bands}; "
        f"the EV is 'not uncomfortable' (ISO 2631-1, MuJoCo) on "
        f"{len(k['ev_roads_not_uncomfortable'])} of {len(k['ev_reactions'])} roads.",
    ]
    runs = a.roads + a.sweep.new_cases  # the sweep's cases at the cars' own masses are the grid's
    verdicts = [c.verdict for c in runs]
    counts = ", ".join(f"{verdicts.count(v)} {v}" for v in ("pass", "fail", "nonlinear") if verdicts.count(v))
    ratios = [c.engine.a_w / c.reference.a_w for c in a.roads]
    out.append(f"MuJoCo against the reference on the ISO roads and the sweep ({len(runs)} runs, each counted once): "
               f"{counts}; a_w MuJoCo / reference {_range(ratios, '.3f')}.")
    return out


def _range(values, fmt: str = ".3f") -> str:
    values = np.asarray(values, dtype=float)
    return "-" if values.size == 0 else f"{values.min():{fmt}}-{values.max():{fmt}}"


# --- the report -------------------------------------------------------------------------


def write_report(a: paper.PaperAnalysis, out_dir: str, *, wall_s: float) -> str:
    """Write the whole report folder; returns the path of report.md."""
    from qc_mujoco import paper_plots as plots

    cfg = a.config
    road_dt = a.roads[0].timestep if a.roads else float("nan")
    step_dts = sorted({s.timestep for s in a.steps.values()})
    with Report(out_dir, "The paper's ICE-vs-EV analysis, reproduced and checked") as rep:
        rep.text(
            "Kulkarni, Ranjha, Kapoor, *A quarter-car suspension model for dynamic evaluations of an in-wheel "
            "electric vehicle*, Proc IMechE Part D, 2017. Every number below is computed by this run: the exact "
            "linear reference (`linear_ref`) and MuJoCo (`qc_mujoco.runner`, RK4, each scenario's own timestep) "
            "on the same inputs.\n\n"
            f"Configuration: step responses {cfg.step_duration:g} s at a timestep of "
            f"{', '.join(f'{dt:g}' for dt in step_dts)} s; MuJoCo Bode points from kinematic "
            f"sine runs at {', '.join(f'{f:g}' for f in cfg.sine_freqs_hz)} Hz; ISO 8608 roads classes "
            f"{', '.join(cfg.road_classes)} at {', '.join(f'{s:g}' for s in cfg.speeds)} m/s, {cfg.road_duration:g} s "
            f"each (seed {cfg.seed}, the same road for both cars and every speed), timestep {road_dt:g} s; "
            f"unsprung-mass sweep {min(cfg.sweep_masses):g}-{max(cfg.sweep_masses):g} kg "
            f"({len(cfg.sweep_masses)} MuJoCo masses per body, the car's own taken from the road grid where it has that "
            f"road; {len(cfg.sweep_reference_masses)} reference points) on "
            f"class {cfg.sweep_class} at {cfg.sweep_speed:g} m/s. Computation {wall_s:.0f} s wall time "
            f"({', '.join(f'{k} {v:.0f} s' for k, v in a.wall_s.items())}; figures and files not counted).")
        rep.text("## Summary\n\n" + "\n".join(f"- {line}" for line in summary_points(a)))
        _constants_section(rep, a)
        _steps_section(rep, a, plots)
        _claims_section(rep, a, plots)
        _bode_section(rep, a, plots)
        _conclusion_section(rep, a)
        _roads_section(rep, a, plots)
        _sweep_section(rep, a, plots)
        rep.data("config", a.config.__dict__)
        rep.data("wall_s", dict(a.wall_s, total=wall_s))
    return os.path.join(out_dir, "report.md")


def _constants_section(rep: Report, a: paper.PaperAnalysis) -> None:
    k = a.constants
    rep.text("## Table 2 and derived constants")
    units = {"m_seat": ("Mds", "kg"), "m_body": ("Ms", "kg"), "m_wheel": ("Mu", "kg"), "k_seat": ("Kds", "N/m"),
             "k_susp": ("Ks", "N/m"), "k_tyre": ("Kt", "N/m"), "c_seat": ("Cds", "N s/m"),
             "c_susp": ("Cs", "N s/m"), "c_tyre": ("(none)", "N s/m"), "wheel_radius": ("(none)", "m")}
    rows = [[name, sym, f"{k['table2']['ice'][name]:g}", f"{k['table2']['ev'][name]:g}", unit]
            for name, (sym, unit) in units.items()]
    rep.table(["field", "paper", "ICE", "EV", "unit"], rows)
    rep.text("The tyre damping is zero as in the paper; the wheel radius is an assumption (the paper gives none: "
             "155/70 R14 for the ICE, a 17-inch wheel for the EV) and only shapes the MuJoCo geometry and the "
             "rolling-wheel road input.")
    coil, d = k["coil"], k["damping"]
    rows = [
        ["coil spring, eqs 1-3", "K = G d^4 / (64 n r^3), d 14 mm, r 60 mm, n 5, G 79.3 GPa",
         f"{coil['k_eqs_1_3']:.0f} N/m", f"Table 2: {coil['k_table2']:.0f} N/m "
         f"({100 * (coil['k_eqs_1_3'] / coil['k_table2'] - 1):+.3f}%)"],
    ]
    for v in paper.VEHICLES:
        p = PRESETS[v]
        rows += [
            [f"{v.upper()} Cs, eq 4 as printed", f"sqrt(Ks Ms) / sqrt 2 = sqrt({p.k_susp:g} x {p.m_body:g}) / sqrt 2",
             f"{d[v]['eq4_printed']:.0f} N s/m", f"Table 2: {d[v]['table2']:g} N s/m: the printed formula is a misprint"],
            [f"{v.upper()} Cs, the reading that gives Table 2", f"sqrt(Ks (Ms + Mds)) = sqrt({p.k_susp:g} x "
             f"{p.m_body + p.m_seat:g})", f"{d[v]['sqrt_ks_ms_plus_mds']:.1f} N s/m",
             f"damping ratio of Table 2's Cs on Ms + Mds: {d[v]['zeta_table2']:.3f}"
             + ("" if v == "ice" else " (the paper kept the ICE's 2969 N s/m for the EV)")],
        ]
    rows.append(["seat stiffness", "Kds / Ks", f"{k['seat']['k_seat_over_k_susp']:.4f}", "exactly 4; Cds has no "
                 f"derivation (damping ratio of the seat on the body {k['seat']['zeta_seat_on_body']:.2f})"])
    rep.table(["quantity", "formula", "value", "note"], rows)
    rows = [[VEHICLE_LABELS[v], m["label"], f"{m['freq_hz']:.3f}", f"{m['damping_ratio']:.3f}",
             paper.paper_band(m["freq_hz"])] for v in paper.VEHICLES for m in k["modes"][v]]
    rep.text("Vibration modes of the linear model (also printed by `qc-mujoco linear`), with the paper's comfort "
             "band each natural frequency falls in:")
    rep.table(["car", "mode", "natural frequency [Hz]", "damping ratio", "paper's band"], rows)
    rep.data("constants", k)


def _decimated(run) -> dict:
    keep = slice(None, None, max(1, int(round(DATA_STEP_S / (run.t[1] - run.t[0])))))
    return {"t": run.t[keep], "amplitude": run.amplitude,
            "engine": {n: run.engine[n][keep] for n in _STEP_CHANNELS},
            "reference": {n: run.reference[n][keep] for n in _STEP_CHANNELS}}


_STEP_CHANNELS = tuple(f"{m}_{q}" for m in ("seat", "body", "wheel") for q in ("disp", "vel"))


def _steps_section(rep: Report, a: paper.PaperAnalysis, plots) -> None:
    rep.text("## Step responses (Figures 5-10)\n\n"
             f"Road step: the paper's 100 mm pothole as a step ({a.config.step_height:g} m, kinematic road under the "
             "tyre spring), plotted per metre of step as the paper does (\"Xr equal to 1\"). Force steps: "
             f"{abs(a.config.step_force):g} N downward on one mass. MuJoCo solid, the exact reference dashed over it.")
    rows = [[paper.STEP_INPUT_LABELS[i], VEHICLE_LABELS[v], a.steps[(i, v)].verdict, f"{a.steps[(i, v)].max_nrmse:.1e}"]
            for i in paper.STEP_INPUTS for v in paper.VEHICLES]
    rep.table(["input", "car", "verdict", "worst displacement NRMSE, MuJoCo vs reference"], rows)
    for mass in plots.MASS_ORDER:
        claim = next(c for c in a.claims if c.claim.mass == mass)
        rep.figure(f"step_road_{mass}", plots.road_step_figure(a.steps, mass, a.claims),
                   data={v: _decimated(a.steps[("road", v)]) for v in paper.VEHICLES},
                   caption=f"{claim.claim.figures}: {paper.MASS_NAMES[mass]} velocity and displacement after a unit "
                           "road step, ICE (left) beside EV (right); dotted: the testbed's 2% settling time, dash-dot: "
                           "the paper's.")
    for target in ("body", "wheel", "seat"):
        rep.figure(f"step_force_{target}", plots.force_step_figure(a.steps, target),
                   data={v: _decimated(a.steps[(target, v)]) for v in paper.VEHICLES},
                   caption=f"Step force on the {paper.MASS_NAMES[target]}: velocity and displacement of every mass, "
                           "ICE and EV.")


def _claims_section(rep: Report, a: paper.PaperAnalysis, plots) -> None:
    bands = ", ".join(f"{b:.0%}" for b in paper.BANDS)
    rep.text(
        "## The paper's settling-time claims\n\n"
        "The paper does not state its settling criterion. The testbed's is the 2% band: the last time "
        "|y - final| exceeds 2% of |final| (of |peak| for a velocity, which returns to 0; for these responses "
        "this is also MATLAB stepinfo's 2% of the peak error), on the road step and the exact reference. "
        f"Searched for the closest match to the paper's pair of times: bands {bands}, relative to the final value "
        "or to the peak, on the road step and on a force step on that mass, and for a displacement also on the "
        "deflection of the spring below it (the paper's own states x2, x4, x6 are such relative displacements). "
        "\"Closest\" minimises the larger of the two cars' relative errors; a time is reproduced within "
        f"{paper.TIME_RESOLUTION_S:g} s (the paper quotes 0.1 s). The paper's percentages are (EV - ICE) / EV of its "
        "own times (0.3 / 1.8 = 16.7%, \"more than 16%\"); the testbed's change is given the same way; a \"more "
        "than X%\" change holds at X% or more (the paper's own \"greater than 20%\" is exactly 20% of its times), an "
        "\"about X%\" change within the shift that moving both of the paper's times by up to "
        f"{paper.TIME_RESOLUTION_S:g} s makes to it, plus {paper.CHANGE_ROUNDING_PCT:g} point of rounding (per claim "
        "in the table).")
    rep.table(CLAIM_HEADER, [_claim_row(c) for c in a.claims])
    rep.figure("claims", plots.claims_figure(a.claims),
               data=[_claim_data(c) for c in a.claims],
               caption="Settling times: the paper's (squares), the testbed's 2% band (circles), the closest searched "
                       "criterion (triangles).")


def _claim_data(c) -> dict:
    return {
        "claim": c.claim.__dict__, "change_pct_testbed": c.change_pct, "change_holds": c.change_holds,
        "ev_slower": c.ev_slower, "primary_mujoco_s": c.primary_mujoco, "closest_mujoco_s": c.closest_mujoco,
        "candidates": [{"criterion": r.description, "ice_s": r.ice_s, "ev_s": r.ev_s, "error": r.error,
                        "reproduces": r.reproduces} for r in c.candidates],
        "primary": c.primary.description, "closest": c.closest.description,
    }


def _bode_section(rep: Report, a: paper.PaperAnalysis, plots) -> None:
    ch = a.bode_checks
    v, d, h = ch["vehicles"], ch["difference"], ch["holds"]
    sines = a.sines
    dev_db = max(sines[n]["dev_db"] for n in paper.VEHICLES)
    dev_deg = max(sines[n]["dev_deg"] for n in paper.VEHICLES)
    rep.text(
        "## Bode plot (Figure 11)\n\n"
        "The paper does not say which transfer function it plotted (its B matrix and output equation match none; "
        "see paper-notes). The testbed's reading: seat displacement per road displacement, which is also seat "
        "velocity per road velocity. MuJoCo's points come from kinematic sine runs fitted over whole periods; they "
        f"agree with their runs' references within {dev_db:.1e} dB and {dev_deg:.1e} deg.")
    rep.figure("bode", plots.bode_figure(a.bode, a.sines, ch),
               data={"bode": {n: a.bode[n] for n in paper.VEHICLES},
                     "mujoco_sines": {n: {"freqs_hz": s["freqs_hz"], "engine_re": s["engine"].real,
                                          "engine_im": s["engine"].imag} for n, s in sines.items()}},
               caption="Seat displacement per road displacement, ICE and EV, with the paper's comfort bands shaded; "
                       "circles: MuJoCo sine runs.")
    lo, hi = paper.COMFORT_BAND_HZ
    rows = [
        [f"no -180 deg phase crossover in {lo:g}-{hi:g} Hz",
         f"phase {v['ice']['phase_min_deg']:.1f} to {v['ice']['phase_max_deg']:.1f} deg; -180 deg at "
         f"{v['ice']['minus_180_at_hz']:.2f} Hz",
         f"phase {v['ev']['phase_min_deg']:.1f} to {v['ev']['phase_max_deg']:.1f} deg; -180 deg at "
         f"{v['ev']['minus_180_at_hz']:.2f} Hz", _yes(h["no_minus_180_crossover_in_band"])],
        [f"magnitude below {paper.MAGNITUDE_LIMIT_DB:g} dB in {lo:g}-{hi:g} Hz",
         f"{v['ice']['magnitude_min_db']:.2f} to {v['ice']['magnitude_max_db']:.2f} dB",
         f"{v['ev']['magnitude_min_db']:.2f} to {v['ev']['magnitude_max_db']:.2f} dB",
         _yes(h["magnitude_below_10db_in_band"])],
        [f"EV differs only slightly in {lo:g}-{hi:g} Hz (<= {paper.SLIGHT_DB:g} dB, <= {paper.SLIGHT_PHASE_DEG:g} deg)",
         "EV - ICE:", f"up to {d['band_max_abs_db']:.2f} dB, {d['band_max_abs_deg']:.1f} deg",
         _yes(h["ev_differs_slightly_in_band"])],
        [f"... and only there (\"the small change ... only occurred in the 1-1.5 Hz range\"), "
         f"{d['range_hz'][0]:g}-{d['range_hz'][1]:g} Hz", "EV - ICE elsewhere:",
         f"up to {d['max_abs_db']:.2f} dB at {d['max_abs_db_at_hz']:.2f} Hz (magnitude compared where both gains are "
         f"above {d['significant_gain_db']:g} dB: {d['significant_hz'][0]:g}-{d['significant_hz'][1]:.2f} Hz), "
         f"{d['max_abs_deg']:.1f} deg at {d['max_abs_deg_at_hz']:.2f} Hz (phase over the whole range)",
         _yes(h["ev_differs_only_in_band"])],
    ]
    rep.table(["Bode claim", "ICE", "EV", "holds"], rows)
    rows = []
    for name, c in a.bode_checks_all.items():
        cv = c["vehicles"]
        rows.append([name, *(f"{cv[n]['magnitude_max_db']:.2f} dB, phase >= {cv[n]['phase_min_deg']:.1f} deg, peak "
                             f"{cv[n]['peak_db']:.2f} dB at {cv[n]['peak_hz']:.2f} Hz" for n in paper.VEHICLES),
                     f"{c['difference']['band_max_abs_db']:.2f} dB",
                     "; ".join(BODE_CLAIM_LABELS[k] for k, ok in c["holds"].items() if not ok) or "none"])
    rep.text("The same checks on the other displacements (per m of road):")
    rep.table(["output", f"ICE, max in {lo:g}-{hi:g} Hz", f"EV, max in {lo:g}-{hi:g} Hz", "EV - ICE in band",
               "claims that fail"], rows)
    rep.data("bode_checks", a.bode_checks_all)


def _conclusion_section(rep: Report, a: paper.PaperAnalysis) -> None:
    k = a.conclusion
    ratios = k["a_w_ratio_ev_over_ice"]
    not_unc = k["ev_roads_not_uncomfortable"]
    rows = [
        ["EV ride slightly harsher: Bode", f"seat resonance peak ICE {k['bode_peak_db']['ice']:.2f} dB, EV "
         f"{k['bode_peak_db']['ev']:.2f} dB: {k['bode_peak_diff_db']:+.2f} dB (slightly: 0 to {paper.SLIGHT_DB:g} dB)",
         _yes(k["harsher_bode"])],
        ["EV ride slightly harsher: ISO 2631-1 a_w on the ISO 8608 roads (MuJoCo, every road)",
         f"EV / ICE, MuJoCo {_range(ratios['engine'], '.4f')} on {len(ratios['engine'])} roads "
         f"(harsher: > 1; slightly: <= {10 ** (paper.SLIGHT_DB / 20):.2f})", _yes(k["harsher_iso2631"])],
        ["... the same from the reference, on the roads where both runs are linear",
         f"EV / ICE, reference {_range(k['a_w_ratio_ev_over_ice_reference_linear'], '.4f')} on "
         f"{len(k['linear_roads'])} roads (all roads: {_range(ratios['reference'], '.4f')})",
         _yes(k["harsher_iso2631_reference_linear"])],
        ["within the comfortable range: the paper's bands",
         f"seat resonance ICE {k['bode_peak_hz']['ice']:.2f} Hz ({k['paper_band_of_peak']['ice']}), EV "
         f"{k['bode_peak_hz']['ev']:.2f} Hz ({k['paper_band_of_peak']['ev']}); body mode ICE "
         f"{k['body_mode_hz']['ice']:.2f} Hz ({k['paper_band_of_body_mode']['ice']}), EV "
         f"{k['body_mode_hz']['ev']:.2f} Hz ({k['paper_band_of_body_mode']['ev']})", _yes(k["comfortable_paper_bands"])],
        ["within the comfortable range: ISO 2631-1 Annex C (EV, MuJoCo)",
         f"a_w below 0.315 m/s^2 (not uncomfortable) on {len(not_unc)} of {len(k['ev_reactions'])} roads"
         + (f" ({', '.join(f'{c} {s:g} m/s' for c, s in not_unc)})" if not_unc else "")
         + f"; EV a_w {_range([x[1] for x in k['ev_reactions']])} m/s^2", _yes(k["comfortable_iso2631"])],
    ]
    rep.text("## The paper's conclusion\n\n\"The ride in the EV was slightly harsher than in the ICE; but it was "
             "still within the recommended comfortable range\", checked three ways. The ISO 2631-1 checks use MuJoCo's "
             "a_w: on the roads where the tyre leaves the road (verdict nonlinear) the linear reference does not hold, "
             "and where it does the two agree.")
    rep.table(["claim", "measured", "holds"], rows)
    rep.data("conclusion", k)


def _road_rows(cases, metric_rows) -> list:
    rows = []
    for c in cases:
        row = [c.road_class, f"{c.speed:g}", VEHICLE_LABELS[c.vehicle]]
        for key, scale, fmt in metric_rows:
            e, r = scale * getattr(c.engine, key), scale * getattr(c.reference, key)
            row += [_f(r, fmt), _f(e, fmt), _ratio(e, r)]
        row += [c.verdict, f"{100 * c.max_nrmse:.2g}%"]
        rows.append(row)
    return rows


def _roads_section(rep: Report, a: paper.PaperAnalysis, plots) -> None:
    rep.text(
        "## Beyond the paper: seeded ISO 8608 roads\n\n"
        "Each car drives a seeded ISO 8608 road (MuJoCo: the tread on a heightfield; the reference: the same "
        "road's rolling-wheel input). Metrics over the record from the moment the wheel's footprint (its centre a "
        f"radius ahead) is past the road's {paper.ROAD_TAPER_M:g} m fade-in, on the full roughness: "
        "ISO 2631-1 Wk-weighted RMS seat acceleration a_w, its crest factor (VDV where it exceeds 9), road holding "
        "as the RMS dynamic tyre load over the static load and the time off the road in the same window (MuJoCo: out "
        f"of contact in flights that rise more than {1e3 * paper.LIFT_OFF_GAP_M:g} mm; the reference: where the linear "
        "tyre would have to pull, tyre force below minus the static load), and the suspension working space. Both numbers "
        "and their ratio (MuJoCo / reference) are given with the run's verdict, so that any disagreement shows.")
    cases = sorted(a.roads, key=lambda c: (c.road_class, c.speed, c.vehicle != "ice"))
    comfort = []
    for c in cases:
        vdv = [_f(x.vdv, ".3g") if x.vdv_needed else "-" for x in (c.reference, c.engine)]
        comfort.append([c.road_class, f"{c.speed:g}", VEHICLE_LABELS[c.vehicle], f"{c.reference.a_w:.3f}",
                        f"{c.engine.a_w:.3f}", _ratio(c.engine.a_w, c.reference.a_w),
                        _pair(c.reference.crest_factor, c.engine.crest_factor, ".2f"), " / ".join(vdv),
                        ", ".join(c.reference.reaction), c.verdict])
    rep.text("### Ride comfort (ISO 2631-1)")
    rep.table(["class", "speed [m/s]", "car", "a_w ref [m/s^2]", "a_w MuJoCo", "MuJoCo / ref",
               "crest factor ref / MuJoCo", "VDV ref / MuJoCo [m/s^1.75] (crest > 9 only)", "reaction (ref, Annex C)",
               "verdict"], comfort)
    rep.text("### Road holding")
    rep.table(["class", "speed [m/s]", "car", "RMS DTL / static ref [%]", "MuJoCo [%]", "MuJoCo / ref",
               "lift-off ref [s] (in window, tyre force < -static)",
               f"lift-off MuJoCo [s] (in window, flights > {1e3 * paper.LIFT_OFF_GAP_M:g} mm)", "MuJoCo / ref", "verdict",
               "worst disp. NRMSE"],
              _road_rows(cases, [("dtl_ratio", 100.0, ".2f"), ("lift_off_s", 1.0, ".3f")]))
    rep.text("### Suspension working space")
    rep.table(["class", "speed [m/s]", "car", "peak deflection ref [mm]", "MuJoCo [mm]", "MuJoCo / ref",
               "RMS defl ref [mm]", "MuJoCo [mm]", "MuJoCo / ref", "verdict", "worst disp. NRMSE"],
              _road_rows(cases, [("susp_peak_m", 1e3, ".2f"), ("susp_rms_m", 1e3, ".2f")]))
    rep.figure("iso_roads", plots.roads_figure(a.roads), data=[_case_data(c) for c in a.roads],
               caption="ISO 8608 roads: comfort, road holding and working space against speed per road class; "
                       "MuJoCo solid, reference dashed.")


def _case_data(c) -> dict:
    return {"vehicle": c.vehicle, "road_class": c.road_class, "speed": c.speed, "m_wheel": c.m_wheel,
            "m_body": c.m_body, "engine": c.engine.__dict__, "reference": c.reference.__dict__, "verdict": c.verdict,
            "max_nrmse": c.max_nrmse, "timestep": c.timestep, "start_s": c.start_s, "wall_s": c.wall_s}


def _sweep_section(rep: Report, a: paper.PaperAnalysis, plots) -> None:
    s = a.sweep
    rep.text(
        "## Beyond the paper: the unsprung mass swept\n\n"
        f"The paper's question, how the unsprung mass changes ride and road holding, answered directly: m_wheel "
        f"from {min(a.config.sweep_masses):g} to {max(a.config.sweep_masses):g} kg on each car's body, ISO 8608 class "
        f"{s.road_class} at {s.speed:g} m/s (same seed). MuJoCo at the marked masses, the reference on a finer grid; "
        f"{sum(s.from_grid)} of the {len(s.cases)} cases are the road grid's own runs (a car's own m_wheel on a road "
        "and speed of the grid), not run again. Lift-off in the window, as in the road-holding table.")
    cases = sorted(s.cases, key=lambda c: (c.vehicle != "ice", c.m_wheel))
    rows = []
    for c in cases:
        row = [VEHICLE_LABELS[c.vehicle], f"{c.m_wheel:g}"]
        for key, scale, fmt in (("a_w", 1.0, ".3f"), ("dtl_ratio", 100.0, ".2f"), ("lift_off_s", 1.0, ".3f"),
                                ("susp_peak_m", 1e3, ".2f"), ("susp_rms_m", 1e3, ".2f")):
            row.append(_pair(scale * getattr(c.reference, key), scale * getattr(c.engine, key), fmt))
        rows.append(row + [c.verdict])
    rep.table(["body", "m_wheel [kg]", "a_w ref / MuJoCo [m/s^2]", "RMS DTL / static ref / MuJoCo [%]",
               "lift-off ref / MuJoCo [s]", "peak deflection ref / MuJoCo [mm]", "RMS defl ref / MuJoCo [mm]", "verdict"],
              rows)
    rep.figure("mass_sweep", plots.sweep_figure(s),
               data={"cases": [_case_data(c) for c in s.cases], "reference_line": s.reference_line},
               caption="Unsprung-mass sweep: each metric against m_wheel, and comfort against road holding "
                       "(the trade-off); stars: the cars' own m_wheel.")
