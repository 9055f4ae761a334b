"""The sections of the paper's report.md: each writes its prose and tables from the analysis.

Every number printed comes from a computed value or from the constant it describes; a
sentence that judges the numbers is chosen by them.
"""

from __future__ import annotations

import math

from qc_mujoco.pipeline import runner
from qc_mujoco.grading.compare import LIFT_OFF_GAP_M
from qc_mujoco.grading.findings import REFERENCE_LABELS
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper import plots
from qc_mujoco.analyses.paper.analysis import PaperAnalysis
from qc_mujoco.analyses.paper.bands import COMFORT_BAND_HZ, band_text, paper_band
from qc_mujoco.analyses.paper.bode import PHASE_CROSSOVER_DEG, SLIGHT_DB, SLIGHT_PHASE_DEG
from qc_mujoco.analyses.paper.claims import (
    BANDS, CHANGE_ROUNDING_PCT, PAPER_TIME_STEP_S, PRIMARY_BAND, TIME_RESOLUTION_S, change_of_ev, change_of_ice,
)
from qc_mujoco.analyses.paper.conclusion import NOT_UNCOMFORTABLE_BELOW, SLIGHT_RATIO, road_pairs
from qc_mujoco.fileio.formatting import fmt, pair, percent, ratio, span
from qc_mujoco.analyses.paper.roads import ROAD_TAPER_M
from qc_mujoco.analyses.paper.steps import MASS_NAMES, STEP_INPUT_LABELS, STEP_INPUTS
from qc_mujoco.analyses.paper.text import bode_claim_labels, summary_points, verdict_counts
from qc_mujoco.fileio.report import VEHICLE_LABELS, Report
from qc_mujoco.standards.iso2631 import CREST_FACTOR_LIMIT


def yes(flag: bool) -> str:
    """A table cell for a claim that holds ("yes") or not (bold "no")."""
    return "yes" if flag else "**no**"


def introduction(rep: Report, a: PaperAnalysis) -> None:
    cfg = a.config
    road_dt = a.roads[0].timestep if a.roads else math.nan
    step_dts = sorted({s.timestep for s in a.steps.values()})
    rep.text(
        "Kulkarni, Ranjha, Kapoor, *A quarter-car suspension model for dynamic evaluations of an in-wheel "
        "electric vehicle*, Proc IMechE Part D, 2017. Every number below is computed by this run: the exact "
        f"linear reference (`linear_ref`) and MuJoCo (`qc_mujoco.pipeline.runner`, {runner.DEFAULT_INTEGRATOR}, each "
        "scenario's own timestep) on the same inputs.\n\n"
        f"Configuration: step responses {cfg.step_duration:g} s at a timestep of "
        f"{', '.join(f'{dt:g}' for dt in step_dts)} s; MuJoCo Bode points from kinematic "
        f"sine runs at {', '.join(f'{f:g}' for f in cfg.sine_freqs_hz)} Hz; ISO 8608 roads classes "
        f"{', '.join(cfg.road_classes)} at {', '.join(f'{s:g}' for s in cfg.speeds)} m/s, {cfg.road_duration:g} s "
        f"each (seed {cfg.seed}, the same road for both cars and every speed), timestep {fmt(road_dt, 'g')} s; "
        f"unsprung-mass sweep {min(cfg.sweep_masses):g}-{max(cfg.sweep_masses):g} kg "
        f"({len(cfg.sweep_masses)} MuJoCo masses per body, the car's own taken from the road grid where it has that "
        f"road; {len(cfg.sweep_reference_masses)} reference points) on "
        f"class {cfg.sweep_class} at {cfg.sweep_speed:g} m/s; {cfg.jobs} worker process"
        f"{'es' if cfg.jobs != 1 else ''}. Computation {a.wall_s.total:.0f} s wall time "
        f"(steps {a.wall_s.steps:.0f} s, bode {a.wall_s.bode:.0f} s, roads {a.wall_s.roads:.0f} s, sweep "
        f"{a.wall_s.sweep:.0f} s; figures and files not counted).")


def summary(rep: Report, a: PaperAnalysis) -> None:
    rep.text("## Summary\n\n" + "\n".join(f"- {line}" for line in summary_points(a)))


PARAM_SYMBOLS = {"m_seat": ("Mds", "kg"), "m_body": ("Ms", "kg"), "m_wheel": ("Mu", "kg"), "k_seat": ("Kds", "N/m"),
                 "k_susp": ("Ks", "N/m"), "k_tyre": ("Kt", "N/m"), "c_seat": ("Cds", "N s/m"),
                 "c_susp": ("Cs", "N s/m"), "c_tyre": ("(none)", "N s/m"), "wheel_radius": ("(none)", "m")}


def constants(rep: Report, a: PaperAnalysis) -> None:
    k = a.constants
    t2 = k.table2
    rep.text("## Table 2 and derived constants")
    rep.table(["field", "paper", "ICE", "EV", "unit"],
              [[name, sym, f"{getattr(t2['ice'], name):g}", f"{getattr(t2['ev'], name):g}", unit]
               for name, (sym, unit) in PARAM_SYMBOLS.items()])
    tyre = ("The tyre damping is zero, as in the paper" if all(t2[v].c_tyre == 0 for v in VEHICLES) else
            f"The tyre damping is {pair(t2['ice'].c_tyre, t2['ev'].c_tyre, 'g')} N s/m (ICE / EV; the paper has none)")
    rep.text(f"{tyre}. The wheel radius, ICE {t2['ice'].wheel_radius:g} m and EV {t2['ev'].wheel_radius:g} m, is an "
             "assumption (the paper gives none; `linear_ref.params` says where each comes from) and only shapes the "
             "MuJoCo geometry and the rolling-wheel road input.")
    coil, d = k.coil, k.damping
    rows = [["coil spring, eqs 1-3", f"K = G d^4 / (64 n r^3), d {1e3 * coil.wire_diameter:g} mm, r "
             f"{1e3 * coil.coil_radius:g} mm, n {coil.n_coils:g}, G {coil.shear_modulus / 1e9:g} GPa",
             f"{coil.k_eqs_1_3:.0f} N/m", f"Table 2: {coil.k_table2:.0f} N/m "
             f"({100 * (coil.k_eqs_1_3 / coil.k_table2 - 1):+.3f}%)"]]
    for v in VEHICLES:
        p = t2[v]
        kept = (f" (the paper kept the ICE's {t2['ice'].c_susp:g} N s/m for the EV)"
                if v != "ice" and p.c_susp == t2["ice"].c_susp else "")
        rows += [
            [f"{v.upper()} Cs, eq 4 as printed", f"sqrt(Ks Ms) / sqrt 2 = sqrt({p.k_susp:g} x {p.m_body:g}) / sqrt 2",
             f"{d[v].eq4_printed:.0f} N s/m", f"Table 2: {d[v].table2:g} N s/m: the printed formula is a misprint"],
            [f"{v.upper()} Cs, the reading that gives Table 2", f"sqrt(Ks (Ms + Mds)) = sqrt({p.k_susp:g} x "
             f"{p.m_body + p.m_seat:g})", f"{d[v].sqrt_ks_ms_plus_mds:.1f} N s/m",
             f"damping ratio of Table 2's Cs on Ms + Mds: {d[v].zeta_table2:.3f}{kept}"],
        ]
    n = k.seat.k_seat_over_k_susp
    multiple = f"exactly {n:g} Ks" if float(n).is_integer() else f"{n:.4g} Ks, no round multiple"
    rows.append(["seat stiffness", "Kds / Ks", f"{n:.4f}", f"{multiple}; Cds has no derivation (damping ratio of the "
                 f"seat on the body {k.seat.zeta_seat_on_body:.2f})"])
    rep.table(["quantity", "formula", "value", "note"], rows)
    rows = [[VEHICLE_LABELS[v], m.label, f"{m.freq_hz:.3f}", f"{m.damping_ratio:.3f}", paper_band(m.freq_hz)]
            for v in VEHICLES for m in k.modes[v]]
    rep.text("Vibration modes of the linear model (also printed by `qc-mujoco linear`), with the paper's comfort "
             "band each natural frequency falls in:")
    rep.table(["car", "mode", "natural frequency [Hz]", "damping ratio", "paper's band"], rows)


def steps(rep: Report, a: PaperAnalysis) -> None:
    cfg = a.config
    direction = "downward" if cfg.step_force < 0 else "upward"
    rep.text("## Step responses (Figures 5-10)\n\n"
             f"Road step: the paper's pothole as a step of {cfg.step_height:g} m (kinematic road under the tyre "
             "spring), plotted per metre of step as the paper does (\"Xr equal to 1\"). Force steps: "
             f"{abs(cfg.step_force):g} N {direction} on one mass. MuJoCo solid, the exact reference dashed over it.")
    rows = [[STEP_INPUT_LABELS[i], VEHICLE_LABELS[v], a.steps[(i, v)].verdict, f"{a.steps[(i, v)].max_nrmse:.1e}"]
            for i in STEP_INPUTS for v in VEHICLES]
    rep.table(["input", "car", "verdict", "worst displacement NRMSE, MuJoCo vs reference"], rows)
    primary = percent(PRIMARY_BAND)
    for mass in plots.MASS_ORDER:
        claim = next(c for c in a.claims if c.claim.mass == mass)
        rep.figure(f"step_road_{mass}", plots.road_step_figure(a.steps, mass, a.claims),
                   caption=f"{claim.claim.figures}: {MASS_NAMES[mass]} velocity and displacement after a unit "
                           f"road step, ICE (left) beside EV (right); dotted: the testbed's {primary} settling time, "
                           "dash-dot: the paper's.")
    for target in plots.MASS_ORDER:
        rep.figure(f"step_force_{target}", plots.force_step_figure(a.steps, target),
                   caption=f"Step force on the {MASS_NAMES[target]}: velocity and displacement of every mass, "
                           "ICE and EV.")


def claim_header() -> list[str]:
    primary = percent(PRIMARY_BAND)
    return ["response", "paper ICE / EV [s]", f"testbed {primary} ICE / EV [s]", f"MuJoCo {primary} ICE / EV [s]",
            "closest searched criterion", "its ICE / EV [s]", "its worst error", "paper's change",
            f"testbed change ({primary}), of EV", "EV slower", "times reproduced (first criterion that does)",
            "change holds"]


def claim_row(c) -> list:
    cl, p, q = c.claim, c.primary, c.closest
    implied = f"{change_of_ev(cl.ice_s, cl.ev_s):.1f}% of EV ({change_of_ice(cl.ice_s, cl.ev_s):.0f}% of ICE)"
    by = c.reproduced_by
    times = "yes" if p.reproduces else ("only " + by[0].description if by else "**no**")
    change = f"{c.change_pct:+.1f}%" + (f" (within {c.change_tolerance_pct:.1f} points)"
                                        if math.isfinite(c.change_tolerance_pct) else " (at least the bound)")
    return [f"{cl.response} ({cl.figures})", pair(cl.ice_s, cl.ev_s, "g"), pair(p.ice_s, p.ev_s),
            pair(*c.primary_mujoco), q.description, pair(q.ice_s, q.ev_s), f"{100 * q.error:.0f}%",
            f"{cl.change_text}; its times: {implied}", change, yes(c.ev_slower), times, yes(c.change_holds)]


def claims(rep: Report, a: PaperAnalysis) -> None:
    bands = ", ".join(percent(b) for b in BANDS)
    primary = percent(PRIMARY_BAND)
    first = a.claims[0].claim
    example = (f"{first.ev_s - first.ice_s:g} / {first.ev_s:g} = {change_of_ev(first.ice_s, first.ev_s):.1f}%, "
               f"\"{first.change_text}\"")
    exact = next((c.claim for c in a.claims if c.claim.change_kind == "more than"
                  and abs(change_of_ev(c.claim.ice_s, c.claim.ev_s) - c.claim.change_pct) < 1e-9), None)
    exact_text = (f" (the paper's own \"{exact.change_text}\" is exactly {exact.change_pct:g}% of its times)"
                  if exact is not None else "")
    rep.text(
        "## The paper's settling-time claims\n\n"
        f"The paper does not state its settling criterion. The testbed's is the {primary} band: the last time "
        f"|y - final| exceeds {primary} of |final| (of |peak| for a velocity, which returns to 0; for these responses "
        f"this is also MATLAB stepinfo's {primary} of the peak error), on the road step and the exact reference. "
        f"Searched for the closest match to the paper's pair of times: bands {bands}, relative to the final value "
        "or to the peak, on the road step and on a force step on that mass, and for a displacement also on the "
        "deflection of the spring below it (the paper's own states x2, x4, x6 are such relative displacements). "
        "\"Closest\" minimises the larger of the two cars' relative errors; a time is reproduced within "
        f"{TIME_RESOLUTION_S:g} s (the paper quotes {PAPER_TIME_STEP_S:g} s). The paper's percentages are "
        f"(EV - ICE) / EV of its own times ({example}); the testbed's change is given the same way; a \"more "
        f"than X%\" change holds at X% or more{exact_text}, an \"about X%\" change within the shift that moving both "
        f"of the paper's times by up to {TIME_RESOLUTION_S:g} s makes to it, plus {CHANGE_ROUNDING_PCT:g} point of "
        "rounding (per claim in the table).")
    rep.table(claim_header(), [claim_row(c) for c in a.claims])
    rep.figure("claims", plots.claims_figure(a.claims),
               caption=f"Settling times: the paper's (squares), the testbed's {primary} band (circles), the closest "
                       "searched criterion (triangles).")


def bode(rep: Report, a: PaperAnalysis) -> None:
    ch = a.bode_checks
    v, d, h = ch.vehicles, ch.difference, ch.holds
    labels = bode_claim_labels()
    dev_db = max(a.sines[n].dev_db for n in VEHICLES)
    dev_deg = max(a.sines[n].dev_deg for n in VEHICLES)
    rep.text(
        "## Bode plot (Figure 11)\n\n"
        "The paper does not say which transfer function it plotted (its B matrix and output equation match none; "
        "see paper-notes). The testbed's reading: seat displacement per road displacement, which is also seat "
        "velocity per road velocity. MuJoCo's points come from kinematic sine runs fitted over whole periods; they "
        f"agree with their runs' references within {dev_db:.1e} dB and {dev_deg:.1e} deg.")
    rep.figure("bode", plots.bode_figure(a.bode, a.sines, ch),
               caption="Seat displacement per road displacement, ICE and EV, with the paper's comfort bands shaded; "
                       "circles: MuJoCo sine runs.")
    band = band_text(*COMFORT_BAND_HZ)

    def crossing(c) -> str:
        return (f"phase {c.phase_min_deg:.1f} to {c.phase_max_deg:.1f} deg; {PHASE_CROSSOVER_DEG:g} deg at "
                f"{fmt(c.minus_180_at_hz, '.2f')} Hz")

    rows = [
        [labels["no_minus_180_crossover_in_band"], crossing(v["ice"]), crossing(v["ev"]),
         yes(h.no_minus_180_crossover_in_band)],
        [labels["magnitude_below_10db_in_band"], f"{v['ice'].magnitude_min_db:.2f} to {v['ice'].magnitude_max_db:.2f} dB",
         f"{v['ev'].magnitude_min_db:.2f} to {v['ev'].magnitude_max_db:.2f} dB", yes(h.magnitude_below_10db_in_band)],
        [f"{labels['ev_differs_slightly_in_band']} (<= {SLIGHT_DB:g} dB, <= {SLIGHT_PHASE_DEG:g} deg)", "EV - ICE:",
         f"up to {d.band_max_abs_db:.2f} dB, {d.band_max_abs_deg:.1f} deg", yes(h.ev_differs_slightly_in_band)],
        [f"... and only there (\"the small change ... only occurred in the {band} range\"), "
         f"{band_text(*d.range_hz)}", "EV - ICE elsewhere:",
         f"up to {d.max_abs_db:.2f} dB at {d.max_abs_db_at_hz:.2f} Hz (magnitude compared where both gains are "
         f"above {d.significant_gain_db:g} dB: {d.significant_hz[0]:g}-{d.significant_hz[1]:.2f} Hz), "
         f"{d.max_abs_deg:.1f} deg at {d.max_abs_deg_at_hz:.2f} Hz (phase over the whole range)",
         yes(h.ev_differs_only_in_band)],
    ]
    rep.table(["Bode claim", "ICE", "EV", "holds"], rows)
    rows = []
    for name, c in a.bode_checks_all.items():
        cv = c.vehicles
        rows.append([name, *(f"{cv[n].magnitude_max_db:.2f} dB, phase >= {cv[n].phase_min_deg:.1f} deg, peak "
                             f"{cv[n].peak_db:.2f} dB at {cv[n].peak_hz:.2f} Hz" for n in VEHICLES),
                     f"{c.difference.band_max_abs_db:.2f} dB",
                     "; ".join(labels[k] for k, ok in c.holds.items() if not ok) or "none"])
    rep.text("The same checks on the other displacements (per m of road):")
    rep.table(["output", f"ICE, max in {band}", f"EV, max in {band}", "EV - ICE in band", "claims that fail"], rows)


def reference_labels(cases) -> str:
    """The references ``cases`` were graded against, in words (findings.REFERENCE_LABELS)."""
    models = sorted({c.reference_model for c in cases})
    return " and ".join(REFERENCE_LABELS.get(m, m) for m in models) or "no reference"


def _worst_a_w_error(cases, source: str) -> float:
    """The largest |a_w of ``source`` / the reference's a_w - 1| [-] over cases (nan: none)."""
    errors = [abs(getattr(c, source).a_w / c.reference.a_w - 1.0) for c in cases if getattr(c, source) is not None]
    return max(errors) if errors else math.nan


def engine_agreement(a: PaperAnalysis) -> str:
    """How MuJoCo's a_w and the reference's compare on every road, with the runs' grades."""
    cases = [c for _, both in road_pairs(a.roads) for c in both.values()]
    if not cases:
        return "no road has both cars"
    n = len(cases) // len(VEHICLES)
    roads = "the 1 road" if n == 1 else f"all {n} roads"
    return (f"against {reference_labels(cases)}, MuJoCo's a_w is within {_worst_a_w_error(cases, 'engine'):.2%} of "
            f"it on {roads} (its runs graded against it: {verdict_counts(c.verdict for c in cases)})")


def linear_agreement(a: PaperAnalysis) -> str:
    """How MuJoCo's a_w and the reference's compare where the linear model holds (its
    displacements within the runs' tolerance of the exact reference, on both cars), and the
    linear model's own a_w there, in words."""
    linear = [c for _, both in road_pairs(a.roads) for c in both.values() if all(x.linear_valid for x in both.values())]
    if not linear:
        return "the linear model holds on none of these roads"
    worst = _worst_a_w_error(linear, "engine")
    n = len(linear) // len(VEHICLES)
    text = f"on the {n} road{'s' if n != 1 else ''} where it holds, MuJoCo's a_w is within {worst:.2%} of the reference's"
    own = _worst_a_w_error(linear, "linear")
    return text if math.isnan(own) else text + f" and the linear model's within {own:.2%}"


def conclusion(rep: Report, a: PaperAnalysis) -> None:
    k = a.conclusion
    ratios = k.a_w_ratio_ev_over_ice
    not_unc = k.ev_roads_not_uncomfortable
    rows = [
        ["EV ride slightly harsher: Bode", f"seat resonance peak ICE {k.bode_peak_db['ice']:.2f} dB, EV "
         f"{k.bode_peak_db['ev']:.2f} dB: {k.bode_peak_diff_db:+.2f} dB (slightly: 0 to {SLIGHT_DB:g} dB)",
         yes(k.harsher_bode)],
        [f"EV ride slightly harsher: ISO 2631-1 a_w on the ISO 8608 roads ({reference_labels(a.roads)}, every road)",
         f"EV / ICE, reference {span(ratios.reference, '.4f')} on {len(ratios.reference)} roads "
         f"(harsher: > 1; slightly: <= {SLIGHT_RATIO:.2f}; the linear model {span(ratios.linear, '.4f')})",
         yes(k.harsher_iso2631_reference)],
        ["... the same from MuJoCo, every road",
         f"EV / ICE, MuJoCo {span(ratios.engine, '.4f')} on {len(ratios.engine)} roads (both cars' runs pass "
         f"against the reference on {len(k.passing_roads)})", yes(k.harsher_iso2631)],
        ["... the same from the reference, on the roads where the linear model holds for both cars",
         f"EV / ICE, reference {span(k.a_w_ratio_ev_over_ice_reference_linear, '.4f')} on "
         f"{len(k.linear_roads)} roads (all roads: {span(ratios.reference, '.4f')})",
         yes(k.harsher_iso2631_reference_linear)],
        ["within the comfortable range: the paper's bands",
         f"seat resonance ICE {k.bode_peak_hz['ice']:.2f} Hz ({k.paper_band_of_peak['ice']}), EV "
         f"{k.bode_peak_hz['ev']:.2f} Hz ({k.paper_band_of_peak['ev']}); body mode ICE "
         f"{k.body_mode_hz['ice']:.2f} Hz ({k.paper_band_of_body_mode['ice']}), EV "
         f"{k.body_mode_hz['ev']:.2f} Hz ({k.paper_band_of_body_mode['ev']})", yes(k.comfortable_paper_bands)],
        ["within the comfortable range: ISO 2631-1 Annex C (EV, MuJoCo)",
         f"a_w below {NOT_UNCOMFORTABLE_BELOW:g} m/s^2 (not uncomfortable) on {len(not_unc)} of {len(k.ev_reactions)} "
         "roads" + (f" ({', '.join(f'{r.road_class} {r.speed:g} m/s' for r in not_unc)})" if not_unc else "")
         + f"; EV a_w {span([r.a_w for r in k.ev_reactions])} m/s^2", yes(k.comfortable_iso2631)],
    ]
    rep.text("## The paper's conclusion\n\n\"The ride in the EV was slightly harsher than in the ICE; but it was "
             "still within the recommended comfortable range\", checked three ways. The ISO 2631-1 checks are "
             f"given from the runs' reference and from MuJoCo: {engine_agreement(a)}; the linear model "
             f"(whose tyre can pull on the road) is a model under test: {linear_agreement(a)}.")
    rep.table(["claim", "measured", "holds"], rows)


def _road_rows(cases, metric_rows) -> list:
    rows = []
    for c in cases:
        row = [c.road_class, f"{c.speed:g}", VEHICLE_LABELS[c.vehicle]]
        for key, scale, spec in metric_rows:
            e, r = scale * getattr(c.engine, key), scale * getattr(c.reference, key)
            lin = math.nan if c.linear is None else scale * getattr(c.linear, key)
            row += [fmt(r, spec), fmt(e, spec), ratio(e, r), fmt(lin, spec)]
        row += [c.verdict, f"{100 * c.max_nrmse:.2g}%", _linear_cell(c)]
        rows.append(row)
    return rows


def _linear_cell(c) -> str:
    """The linear model on one run: its worst displacement NRMSE against the reference, and
    whether it holds."""
    holds = "holds" if c.linear_valid else "does not hold"
    return holds if math.isnan(c.linear_max_nrmse) else f"{100 * c.linear_max_nrmse:.2g}%, {holds}"


def _failures(cases) -> str:
    """"; failing: <run>: <reason>; ..." for the cases that fail, or "" when none does."""
    failed = [f"{VEHICLE_LABELS[c.vehicle]} class {c.road_class} at {c.speed:g} m/s, m_wheel {c.m_wheel:g} kg: "
              f"{c.verdict_reason or c.verdict}" for c in cases if c.verdict != "pass"]
    return "; failing: " + "; ".join(failed) if failed else ""


def roads(rep: Report, a: PaperAnalysis) -> None:
    gap_mm = f"{1e3 * LIFT_OFF_GAP_M:g} mm"
    refs = reference_labels(a.roads)
    rep.text(
        "## Beyond the paper: seeded ISO 8608 roads\n\n"
        "Each car drives a seeded ISO 8608 road (MuJoCo: the tread on a heightfield; \"ref\": "
        f"{refs}, on the same road's rolling-wheel input, against which each MuJoCo run is graded; \"linear\": the "
        "linear model, whose tyre can pull on the road, on the same input). Metrics over the record from the moment "
        f"the wheel's footprint (its centre a radius ahead) is past the road's {ROAD_TAPER_M:g} m fade-in, on the full "
        f"roughness: ISO 2631-1 Wk-weighted RMS seat acceleration a_w, its crest factor (VDV where it exceeds "
        f"{CREST_FACTOR_LIMIT:g}), road holding as the RMS dynamic tyre load over the static load and the time off the "
        f"road in the same window (MuJoCo: out of contact in flights that rise more than {gap_mm}; the reference: its "
        "own flights, clipped to the window; the linear model: where its tyre would have to pull, tyre force below "
        "minus the static load), and the suspension working space. MuJoCo's and the reference's numbers and their "
        "ratio (MuJoCo / reference) are given with the run's verdict against the reference, so that any disagreement "
        "shows; the linear model's beside them, with its own worst displacement NRMSE against the reference and "
        "whether it holds. Verdicts: "
        f"{verdict_counts(c.verdict for c in a.roads)}{_failures(a.roads)}.")
    cases = sorted(a.roads, key=lambda c: (c.road_class, c.speed, c.vehicle != "ice"))
    comfort = []
    for c in cases:
        vdv = [fmt(x.vdv, ".3g") if x.vdv_needed else "-" for x in (c.reference, c.engine)]
        comfort.append([c.road_class, f"{c.speed:g}", VEHICLE_LABELS[c.vehicle], f"{c.reference.a_w:.3f}",
                        f"{c.engine.a_w:.3f}", ratio(c.engine.a_w, c.reference.a_w),
                        fmt(math.nan if c.linear is None else c.linear.a_w, ".3f"),
                        pair(c.reference.crest_factor, c.engine.crest_factor, ".2f"), " / ".join(vdv),
                        ", ".join(c.reference.reaction), c.verdict])
    rep.text("### Ride comfort (ISO 2631-1)")
    rep.table(["class", "speed [m/s]", "car", "a_w ref [m/s^2]", "a_w MuJoCo", "MuJoCo / ref", "a_w linear",
               "crest factor ref / MuJoCo", f"VDV ref / MuJoCo [m/s^1.75] (crest > {CREST_FACTOR_LIMIT:g} only)",
               "reaction (ref, Annex C)", "verdict"], comfort)
    tail = ["verdict", "worst disp. NRMSE", "linear: worst disp. NRMSE"]
    rep.text("### Road holding")
    rep.table(["class", "speed [m/s]", "car", "RMS DTL / static ref [%]", "MuJoCo [%]", "MuJoCo / ref", "linear [%]",
               "lift-off ref [s] (in window, its flights)",
               f"lift-off MuJoCo [s] (in window, flights > {gap_mm})", "MuJoCo / ref",
               "linear tyre pulls [s] (in window, tyre force < -static)", *tail],
              _road_rows(cases, [("dtl_ratio", 100.0, ".2f"), ("lift_off_s", 1.0, ".3f")]))
    rep.text("### Suspension working space")
    rep.table(["class", "speed [m/s]", "car", "peak deflection ref [mm]", "MuJoCo [mm]", "MuJoCo / ref", "linear [mm]",
               "RMS defl ref [mm]", "MuJoCo [mm]", "MuJoCo / ref", "linear [mm]", *tail],
              _road_rows(cases, [("susp_peak_m", 1e3, ".2f"), ("susp_rms_m", 1e3, ".2f")]))
    rep.figure("iso_roads", plots.roads_figure(a.roads),
               caption=f"ISO 8608 roads: comfort, road holding and working space against speed per road class; "
                       f"MuJoCo solid, {refs} dashed.")


def sweep(rep: Report, a: PaperAnalysis) -> None:
    s = a.sweep
    rep.text(
        "## Beyond the paper: the unsprung mass swept\n\n"
        f"The paper's question, how the unsprung mass changes ride and road holding, answered directly: m_wheel "
        f"from {min(a.config.sweep_masses):g} to {max(a.config.sweep_masses):g} kg on each car's body, ISO 8608 class "
        f"{s.road_class} at {s.speed:g} m/s (same seed). MuJoCo at the marked masses, graded against "
        f"{reference_labels(s.cases)}: {verdict_counts(c.verdict for c in s.cases)}{_failures(s.new_cases)}; the "
        "reference alone on a finer "
        "grid; "
        f"{sum(s.from_grid)} of the {len(s.cases)} cases are the road grid's own runs (a car's own m_wheel on a road "
        "and speed of the grid), not run again. Lift-off in the window, as in the road-holding table.")
    rows = []
    for c in sorted(s.cases, key=lambda c: (c.vehicle != "ice", c.m_wheel)):
        row = [VEHICLE_LABELS[c.vehicle], f"{c.m_wheel:g}"]
        for key, scale, spec in (("a_w", 1.0, ".3f"), ("dtl_ratio", 100.0, ".2f"), ("lift_off_s", 1.0, ".3f"),
                                 ("susp_peak_m", 1e3, ".2f"), ("susp_rms_m", 1e3, ".2f")):
            row.append(pair(scale * getattr(c.reference, key), scale * getattr(c.engine, key), spec))
        rows.append(row + [c.verdict])
    rep.table(["body", "m_wheel [kg]", "a_w ref / MuJoCo [m/s^2]", "RMS DTL / static ref / MuJoCo [%]",
               "lift-off ref / MuJoCo [s]", "peak deflection ref / MuJoCo [mm]", "RMS defl ref / MuJoCo [mm]", "verdict"],
              rows)
    rep.figure("mass_sweep", plots.sweep_figure(s),
               caption="Unsprung-mass sweep: each metric against m_wheel, and comfort against road holding "
                       "(the trade-off); stars: the cars' own m_wheel.")
