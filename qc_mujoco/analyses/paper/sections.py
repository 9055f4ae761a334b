"""The paper's report folder (report.md, PNGs, data.json), written whole or not at all, and its sections:
the paper itself, its conclusion (checked on the Bode plot and on the ISO 8608 roads), the road grid and
the unsprung-mass sweep. Every number printed is computed or is the constant it describes; a judging
sentence is chosen by them."""

from __future__ import annotations

import math
import os

from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.figures import Plot, add
from qc_mujoco.analyses.paper.analysis import PaperAnalysis
from qc_mujoco.analyses.paper.bode import (
    COMFORT_BAND_HZ, PHASE_CROSSOVER_DEG, SLIGHT_DB, SLIGHT_PHASE_DEG, band_text, paper_band,
)
from qc_mujoco.analyses.paper.claims import (
    BANDS, CHANGE_ROUNDING_PCT, MASS_NAMES, MASS_ORDER, PAPER_TIME_STEP_S, PRIMARY_BAND, STEP_INPUT_LABELS,
    STEP_INPUTS, TIME_RESOLUTION_S, change_of_ev, change_of_ice, thinned,
)
from qc_mujoco.analyses.paper.conclusion import NOT_UNCOMFORTABLE_BELOW, SLIGHT_RATIO
from qc_mujoco.analyses.paper.roads import METRICS
from qc_mujoco.analyses.paper.text import (bode_claim_labels, engine_agreement, failures, holds,
                                           linear_agreement, reference_labels, summary_points, verdict_counts)
from qc_mujoco.fileio.formatting import fmt, pair, percent, quantity, ratio, span
from qc_mujoco.fileio.jsonable import to_json
from qc_mujoco.fileio.report import VEHICLE_LABELS, Report
from qc_mujoco.grading.compare import LIFT_OFF_GAP_M
from qc_mujoco.pipeline.cache import open_cache
from qc_mujoco.scenario.scenarios import ISO_ROAD_TAPER_M  # an iso_road is flat to x = 0, then fades in
from qc_mujoco.standards.iso2631 import CREST_FACTOR_LIMIT

PLOTS = "qc_mujoco.analyses.paper.plots:"  # the drawing functions' module (matplotlib)
DATA_STEP_S = 0.005  # step-response series in data.json every 5 ms (the runs are at 1 ms)
TITLE = "The paper's ICE-vs-EV analysis, reproduced and checked"
PARAM_SYMBOLS = {"m_seat": ("Mds", "kg"), "m_body": ("Ms", "kg"), "m_wheel": ("Mu", "kg"),
                 "k_seat": ("Kds", "N/m"), "k_susp": ("Ks", "N/m"), "k_tyre": ("Kt", "N/m"),
                 "c_seat": ("Cds", "N s/m"), "c_susp": ("Cs", "N s/m"), "c_tyre": ("(none)", "N s/m"),
                 "wheel_radius": ("(none)", "m")}


def yes(flag: bool) -> str:
    return "yes" if flag else "**no**"


def _values(xs) -> str:
    return ", ".join(fmt(x, 'g') for x in xs)


def introduction(rep: Report, a: PaperAnalysis) -> None:
    cfg, w = a.config, a.wall_s
    road_dt = a.roads[0].timestep if a.roads else math.nan
    rep.text(
        "Kulkarni, Ranjha, Kapoor, *A quarter-car suspension model for dynamic evaluations of an "
        "in-wheel electric vehicle*, Proc IMechE Part D, 2017. Every number below is computed by this "
        "run: the exact linear reference (`linear_ref`) and MuJoCo (`qc_mujoco.pipeline.runner`, each "
        "scenario's own integrator and timestep: RK4 for the kinematic runs, Euler on terrain) on the "
        "same inputs.\n\n"
        f"Configuration: step responses {quantity(cfg.step_duration, 's', 'g')} at a timestep of "
        f"{_values(sorted({s.timestep for s in a.steps.values()}))} s; MuJoCo Bode points from "
        f"kinematic sine runs at {_values(cfg.sine_freqs_hz)} Hz; ISO 8608 roads classes "
        f"{', '.join(cfg.road_classes)} at {_values(cfg.speeds)} m/s, "
        f"{quantity(cfg.road_duration, 's', 'g')} each (seed {cfg.seed}, the same road for both cars "
        f"and every speed), timestep {quantity(road_dt, 's', 'g')}; unsprung-mass sweep "
        f"{fmt(min(cfg.sweep_masses), 'g')}-{quantity(max(cfg.sweep_masses), 'kg', 'g')} "
        f"({len(cfg.sweep_masses)} MuJoCo masses per body, the car's own taken from the road grid "
        f"where it has that road; {len(cfg.sweep_reference_masses)} reference points) on class "
        f"{cfg.sweep_class} at {quantity(cfg.sweep_speed, 'm/s', 'g')}; {cfg.jobs} worker "
        f"process{'es' if cfg.jobs != 1 else ''}. Computation {quantity(w.total, 's', '.0f')} wall "
        f"time (steps {quantity(w.steps, 's', '.0f')}, bode {quantity(w.bode, 's', '.0f')}, roads "
        f"{quantity(w.roads, 's', '.0f')}, sweep {quantity(w.sweep, 's', '.0f')}; figures and files "
        "not counted).")


def summary(rep: Report, a: PaperAnalysis) -> None:
    rep.text("## Summary\n\n" + "\n".join(f"- {line}" for line in summary_points(a)))


def constants(rep: Report, a: PaperAnalysis) -> None:
    k = a.constants
    t2, coil, d = k.table2, k.coil, k.damping
    rep.text("## Table 2 and derived constants")
    rep.table(["field", "paper", "ICE", "EV", "unit"],
              [[name, sym, fmt(getattr(t2['ice'], name), 'g'), fmt(getattr(t2['ev'], name), 'g'), unit]
               for name, (sym, unit) in PARAM_SYMBOLS.items()])
    tyre = ("The tyre damping is zero, as in the paper" if all(t2[v].c_tyre == 0 for v in VEHICLES) else
            f"The tyre damping is {pair(t2['ice'].c_tyre, t2['ev'].c_tyre, 'g')} N s/m (ICE / EV; "
            "the paper has none)")
    rep.text(f"{tyre}. The wheel radius, ICE {quantity(t2['ice'].wheel_radius, 'm', 'g')} and EV "
             f"{quantity(t2['ev'].wheel_radius, 'm', 'g')}, is an assumption (the paper gives none; "
             "`linear_ref.params` says where each comes from) and only shapes the MuJoCo geometry and "
             "the rolling-wheel road input.")
    off = fmt(100 * (coil.k_eqs_1_3 / coil.k_table2 - 1), '+.3f')
    rows = [["coil spring, eqs 1-3", f"K = G d^4 / (64 n r^3), d {quantity(coil.wire_diameter, 'mm', 'g')}, "
             f"r {quantity(coil.coil_radius, 'mm', 'g')}, n {fmt(coil.n_coils, 'g')}, G "
             f"{quantity(coil.shear_modulus / 1e9, 'GPa', 'g')}", f"{quantity(coil.k_eqs_1_3, 'N/m', '.0f')}",
             f"Table 2: {quantity(coil.k_table2, 'N/m', '.0f')} ({off}%)"]]
    for v in VEHICLES:
        p = t2[v]
        kept = (f" (the paper kept the ICE's {quantity(t2['ice'].c_susp, 'N s/m', 'g')} for the EV)"
                if v != "ice" and p.c_susp == t2["ice"].c_susp else "")
        rows += [
            [f"{v.upper()} Cs, eq 4 as printed", f"sqrt(Ks Ms) / sqrt 2 = sqrt({fmt(p.k_susp, 'g')} x "
             f"{fmt(p.m_body, 'g')}) / sqrt 2", f"{quantity(d[v].eq4_printed, 'N s/m', '.0f')}",
             f"Table 2: {quantity(d[v].table2, 'N s/m', 'g')}: the printed formula is a misprint"],
            [f"{v.upper()} Cs, the reading that gives Table 2",
             f"sqrt(Ks (Ms + Mds)) = sqrt({fmt(p.k_susp, 'g')} x {fmt(p.m_body + p.m_seat, 'g')})",
             f"{quantity(d[v].sqrt_ks_ms_plus_mds, 'N s/m', '.1f')}",
             f"damping ratio of Table 2's Cs on Ms + Mds: {fmt(d[v].zeta_table2, '.3f')}{kept}"],
        ]
    n = k.seat.k_seat_over_k_susp
    multiple = (f"exactly {fmt(n, 'g')} Ks" if float(n).is_integer() else
                f"{fmt(n, '.4g')} Ks, no round multiple")
    rows.append(["seat stiffness", "Kds / Ks", fmt(n, '.4f'), f"{multiple}; Cds has no derivation "
                 f"(damping ratio of the seat on the body {fmt(k.seat.zeta_seat_on_body, '.2f')})"])
    rep.table(["quantity", "formula", "value", "note"], rows)
    rep.text("Vibration modes of the linear model (also printed by `qc-mujoco linear`), with the paper's "
             "comfort band each natural frequency falls in:")
    rep.table(["car", "mode", "natural frequency [Hz]", "damping ratio", "paper's band"],
              [[VEHICLE_LABELS[v], m.label, fmt(m.freq_hz, '.3f'), fmt(m.damping_ratio, '.3f'),
                paper_band(m.freq_hz)] for v in VEHICLES for m in k.modes[v]])


def steps(rep: Report, a: PaperAnalysis) -> None:
    cfg = a.config
    rep.text("## Step responses (Figures 5-10)\n\n"
             f"Road step: the paper's pothole as a step of {quantity(cfg.step_height, 'm', 'g')} "
             "(kinematic road under the tyre spring), plotted per metre of step as the paper does "
             f"(\"Xr equal to 1\"). Force steps: {quantity(abs(cfg.step_force), 'N', 'g')} "
             f"{'downward' if cfg.step_force < 0 else 'upward'} on one mass. MuJoCo solid, the exact "
             "reference dashed over it.")
    rep.table(["input", "car", "verdict", "worst displacement NRMSE, MuJoCo vs reference"],
              [[STEP_INPUT_LABELS[i], VEHICLE_LABELS[v], a.steps[(i, v)].verdict,
                fmt(a.steps[(i, v)].max_nrmse, '.1e')] for i in STEP_INPUTS for v in VEHICLES])
    primary = percent(PRIMARY_BAND)
    of = {i: {k: run for k, run in a.steps.items() if k[0] == i} for i in STEP_INPUTS}  # each figure's
    for mass in MASS_ORDER:
        claim = next(c for c in a.claims if c.claim.mass == mass)
        add(rep, Plot(f"step_road_{mass}", PLOTS + "road_step_figure", (of["road"], mass, a.claims),
                      caption=f"{claim.claim.figures}: {MASS_NAMES[mass]} velocity and displacement after "
                              "a unit road step, ICE (left) beside EV (right); dotted: the testbed's "
                              f"{primary} settling time, dash-dot: the paper's."))
    for target in MASS_ORDER:
        add(rep, Plot(f"step_force_{target}", PLOTS + "force_step_figure", (of[target], target),
                      caption=f"Step force on the {MASS_NAMES[target]}: velocity and displacement of every "
                              "mass, ICE and EV."))


def claim_row(c) -> list:
    cl, p, q = c.claim, c.primary, c.closest
    implied = (f"{fmt(change_of_ev(cl.ice_s, cl.ev_s), '.1f')}% of EV "
               f"({fmt(change_of_ice(cl.ice_s, cl.ev_s), '.0f')}% of ICE)")
    by = c.reproduced_by
    times = "yes" if p.reproduces else ("only " + by[0].description if by else "**no**")
    bound = (f" (within {fmt(c.change_tolerance_pct, '.1f')} points)" if math.isfinite(c.change_tolerance_pct)
             else " (at least the bound)")
    return [f"{cl.response} ({cl.figures})", pair(cl.ice_s, cl.ev_s, "g"), pair(p.ice_s, p.ev_s),
            pair(*c.primary_mujoco), q.description, pair(q.ice_s, q.ev_s), f"{fmt(100 * q.error, '.0f')}%",
            f"{cl.change_text}; its times: {implied}", f"{fmt(c.change_pct, '+.1f')}%{bound}",
            yes(c.ev_slower), times, yes(c.change_holds)]


def claims(rep: Report, a: PaperAnalysis) -> None:
    primary, first, step = percent(PRIMARY_BAND), a.claims[0].claim, quantity(TIME_RESOLUTION_S, 's', 'g')
    example = (f"{fmt(first.ev_s - first.ice_s, 'g')} / {fmt(first.ev_s, 'g')} = "
               f"{fmt(change_of_ev(first.ice_s, first.ev_s), '.1f')}%, \"{first.change_text}\"")
    exact = next((c.claim for c in a.claims if c.claim.change_kind == "more than"
                  and abs(change_of_ev(c.claim.ice_s, c.claim.ev_s) - c.claim.change_pct) < 1e-9), None)
    exact_text = ("" if exact is None else f" (the paper's own \"{exact.change_text}\" is exactly "
                  f"{fmt(exact.change_pct, 'g')}% of its times)")
    rep.text(
        "## The paper's settling-time claims\n\n"
        "The paper does not state its settling criterion. The testbed's is the "
        f"{primary} band: the last time |y - final| exceeds {primary} of |final| (of |peak| for a "
        "velocity, which returns to 0; for these responses this is also MATLAB stepinfo's "
        f"{primary} of the peak error), on the road step and the exact reference. Searched for the "
        f"closest match to the paper's pair of times: bands {', '.join(percent(b) for b in BANDS)}, "
        "relative to the final value or to the peak, on the road step and on a force step on that mass, "
        "and for a displacement also on the deflection of the spring below it (the paper's own states "
        "x2, x4, x6 are such relative displacements). \"Closest\" minimises the larger of the two cars' "
        f"relative errors; a time is reproduced within {step} (the paper quotes "
        f"{quantity(PAPER_TIME_STEP_S, 's', 'g')}). The paper's percentages are (EV - ICE) / EV of its "
        f"own times ({example}); the testbed's change is given the same way; a \"more than X%\" change "
        f"holds at X% or more{exact_text}, an \"about X%\" change within the shift that moving both of "
        f"the paper's times by up to {step} makes to it, plus {fmt(CHANGE_ROUNDING_PCT, 'g')} point of "
        "rounding (per claim in the table).")
    rep.table(["response", "paper ICE / EV [s]", f"testbed {primary} ICE / EV [s]",
               f"MuJoCo {primary} ICE / EV [s]", "closest searched criterion", "its ICE / EV [s]",
               "its worst error", "paper's change", f"testbed change ({primary}), of EV", "EV slower",
               "times reproduced (first criterion that does)", "change holds"],
              [claim_row(c) for c in a.claims])
    add(rep, Plot("claims", PLOTS + "claims_figure", (a.claims,),
                  caption=f"Settling times: the paper's (squares), the testbed's {primary} band (circles), "
                          "the closest searched criterion (triangles)."))


def _db_range(c) -> str:
    return f"{fmt(c.magnitude_min_db, '.2f')} to {quantity(c.magnitude_max_db, 'dB', '.2f')}"


def _crossing(c) -> str:
    return (f"phase {fmt(c.phase_min_deg, '.1f')} to {quantity(c.phase_max_deg, 'deg', '.1f')}; "
            f"{quantity(PHASE_CROSSOVER_DEG, 'deg', 'g')} at {quantity(c.minus_180_at_hz, 'Hz', '.2f')}")


def _vehicle_cell(c) -> str:
    return (f"{quantity(c.magnitude_max_db, 'dB', '.2f')}, phase >= "
            f"{quantity(c.phase_min_deg, 'deg', '.1f')}, peak {quantity(c.peak_db, 'dB', '.2f')} at "
            f"{quantity(c.peak_hz, 'Hz', '.2f')}")


def bode(rep: Report, a: PaperAnalysis) -> None:
    ch = a.bode_checks
    v, d, h = ch.vehicles, ch.difference, ch.holds
    labels, band = bode_claim_labels(), band_text(*COMFORT_BAND_HZ)
    rep.text(
        "## Bode plot (Figure 11)\n\n"
        "The paper does not say which transfer function it plotted (its B matrix and output equation "
        "match none; see paper-notes). The testbed's reading: seat displacement per road displacement, "
        "which is also seat velocity per road velocity. MuJoCo's points come from kinematic sine runs "
        "fitted over whole periods; they agree with their runs' references within "
        f"{quantity(max(a.sines[n].dev_db for n in VEHICLES), 'dB', '.1e')} and "
        f"{quantity(max(a.sines[n].dev_deg for n in VEHICLES), 'deg', '.1e')}.")
    add(rep, Plot("bode", PLOTS + "bode_figure", (a.bode, a.sines, ch),
                  caption="Seat displacement per road displacement, ICE and EV, with the paper's comfort "
                          "bands shaded; circles: MuJoCo sine runs."))
    rep.table(["Bode claim", "ICE", "EV", "holds"], [
        [labels["no_minus_180_crossover_in_band"], _crossing(v["ice"]), _crossing(v["ev"]),
         yes(h.no_minus_180_crossover_in_band)],
        [labels["magnitude_below_10db_in_band"], _db_range(v["ice"]), _db_range(v["ev"]),
         yes(h.magnitude_below_10db_in_band)],
        [f"{labels['ev_differs_slightly_in_band']} (<= {quantity(SLIGHT_DB, 'dB', 'g')}, <= "
         f"{quantity(SLIGHT_PHASE_DEG, 'deg', 'g')})", "EV - ICE:",
         f"up to {quantity(d.band_max_abs_db, 'dB', '.2f')}, {quantity(d.band_max_abs_deg, 'deg', '.1f')}",
         yes(h.ev_differs_slightly_in_band)],
        [f"... and only there (\"the small change ... only occurred in the {band} range\"), "
         f"{band_text(*d.range_hz)}", "EV - ICE elsewhere:",
         f"up to {quantity(d.max_abs_db, 'dB', '.2f')} at {quantity(d.max_abs_db_at_hz, 'Hz', '.2f')} "
         f"(magnitude compared where both gains are above {quantity(d.significant_gain_db, 'dB', 'g')}: "
         f"{fmt(d.significant_hz[0], 'g')}-{quantity(d.significant_hz[1], 'Hz', '.2f')}), "
         f"{quantity(d.max_abs_deg, 'deg', '.1f')} at {quantity(d.max_abs_deg_at_hz, 'Hz', '.2f')} "
         "(phase over the whole range)", yes(h.ev_differs_only_in_band)],
    ])
    rep.text("The same checks on the other displacements (per m of road):")
    rep.table(["output", f"ICE, max in {band}", f"EV, max in {band}", "EV - ICE in band", "claims that fail"],
              [[name, *(_vehicle_cell(c.vehicles[n]) for n in VEHICLES),
                f"{quantity(c.difference.band_max_abs_db, 'dB', '.2f')}",
                "; ".join(labels[k] for k, ok in c.holds.items() if not ok) or "none"]
               for name, c in a.bode_checks_all.items()])


def conclusion(rep: Report, a: PaperAnalysis) -> None:
    k = a.conclusion
    ratios, not_unc = k.a_w_ratio_ev_over_ice, k.ev_roads_not_uncomfortable
    peak, mode, band_of = k.bode_peak_hz, k.body_mode_hz, k.paper_band_of_body_mode
    listed = ", ".join(f"{r.road_class} {quantity(r.speed, 'm/s', 'g')}" for r in not_unc)
    rows = [
        ["EV ride slightly harsher: Bode", "seat resonance peak ICE "
         f"{quantity(k.bode_peak_db['ice'], 'dB', '.2f')}, EV {quantity(k.bode_peak_db['ev'], 'dB', '.2f')}: "
         f"{quantity(k.bode_peak_diff_db, 'dB', '+.2f')} "
         f"(slightly: 0 to {quantity(SLIGHT_DB, 'dB', 'g')})", yes(k.harsher_bode)],
        [f"EV ride slightly harsher: ISO 2631-1 a_w on the ISO 8608 roads ({reference_labels(a.roads)}, "
         "every road)", f"EV / ICE, reference {span(ratios.reference, '.4f')} on {len(ratios.reference)} "
         f"roads (harsher: > 1; slightly: <= {fmt(SLIGHT_RATIO, '.2f')}; the linear model "
         f"{span(ratios.linear, '.4f')})",
         yes(k.harsher_iso2631_reference)],
        ["... the same from MuJoCo, every road", f"EV / ICE, MuJoCo {span(ratios.engine, '.4f')} on "
         f"{len(ratios.engine)} roads (both cars' runs pass against the reference on "
         f"{len(k.passing_roads)})",
         yes(k.harsher_iso2631)],
        ["... the same from the reference, on the roads where the linear model holds for both cars",
         f"EV / ICE, reference {span(k.a_w_ratio_ev_over_ice_reference_linear, '.4f')} on "
         f"{len(k.linear_roads)} roads (all roads: {span(ratios.reference, '.4f')})",
         yes(k.harsher_iso2631_reference_linear)],
        ["within the comfortable range: the paper's bands",
         f"seat resonance ICE {quantity(peak['ice'], 'Hz', '.2f')} ({k.paper_band_of_peak['ice']}), EV "
         f"{quantity(peak['ev'], 'Hz', '.2f')} ({k.paper_band_of_peak['ev']}); body mode ICE "
         f"{quantity(mode['ice'], 'Hz', '.2f')} ({band_of['ice']}), EV {quantity(mode['ev'], 'Hz', '.2f')} "
         f"({band_of['ev']})", yes(k.comfortable_paper_bands)],
        ["within the comfortable range: ISO 2631-1 Annex C (EV, MuJoCo)",
         f"a_w below {quantity(NOT_UNCOMFORTABLE_BELOW, 'm/s^2', 'g')} (not uncomfortable) on "
         f"{len(not_unc)} of {len(k.ev_reactions)} roads{f' ({listed})' if not_unc else ''}; EV a_w "
         f"{span([r.a_w for r in k.ev_reactions])} m/s^2", yes(k.comfortable_iso2631)],
    ]
    rep.text("## The paper's conclusion\n\n\"The ride in the EV was slightly harsher than in the ICE; but "
             "it was still within the recommended comfortable range\", checked three ways. The ISO 2631-1 "
             f"checks are given from the runs' reference and from MuJoCo: {engine_agreement(a)}; the linear "
             f"model (whose tyre can pull on the road) is a model under test: {linear_agreement(a)}.")
    rep.table(["claim", "measured", "holds"], rows)


def _road_rows(cases, columns) -> list:
    rows = []
    for c in cases:
        row = [c.road_class, fmt(c.speed, 'g'), VEHICLE_LABELS[c.vehicle]]
        for key, scale, spec, _ in columns:
            e, r = scale * getattr(c.engine, key), scale * getattr(c.reference, key)
            row += [fmt(r, spec), fmt(e, spec), ratio(e, r),
                    fmt(math.nan if c.linear is None else scale * getattr(c.linear, key), spec)]
        nrmse, state = c.linear_max_nrmse, holds(c.linear_valid)
        linear = state if math.isnan(nrmse) else f"{fmt(100 * nrmse, '.2g')}%, {state}"
        rows.append(row + [c.verdict, f"{fmt(100 * c.max_nrmse, '.2g')}%", linear])
    return rows


def roads(rep: Report, a: PaperAnalysis) -> None:
    gap_mm, refs = quantity(LIFT_OFF_GAP_M, 'mm', 'g'), reference_labels(a.roads)
    rep.text(
        "## Beyond the paper: seeded ISO 8608 roads\n\n"
        "Each car drives a seeded ISO 8608 road (MuJoCo: the tread on a heightfield; \"ref\": "
        f"{refs}, on the same road's rolling-wheel input, against which each MuJoCo run is graded; "
        "\"linear\": the linear model, whose tyre can pull on the road, on the same input). Metrics over "
        "the record from the moment the wheel's footprint (its centre a radius ahead) is past the road's "
        f"{quantity(ISO_ROAD_TAPER_M, 'm', 'g')} fade-in, on the full roughness: ISO 2631-1 Wk-weighted "
        "RMS seat acceleration a_w, its crest factor (VDV where it exceeds "
        f"{fmt(CREST_FACTOR_LIMIT, 'g')}), road holding as the RMS dynamic tyre load over the static load "
        "and the time off the road in the same window (MuJoCo: out of contact in flights that rise more "
        f"than {gap_mm}; the reference: its own flights, clipped to the window; the linear model: where its "
        "tyre would have to pull, tyre force below minus the static load), and the suspension working "
        "space. MuJoCo's and the reference's numbers and their ratio (MuJoCo / reference) are given with "
        "the run's verdict against the reference, so that any disagreement shows; the linear model's "
        "beside them, with its own worst displacement NRMSE against the reference and whether it holds. "
        f"Verdicts: {verdict_counts(c.verdict for c in a.roads)}{failures(a.roads)}.")
    cases = sorted(a.roads, key=lambda c: (c.road_class, c.speed, c.vehicle != "ice"))
    comfort = [[c.road_class, fmt(c.speed, 'g'), VEHICLE_LABELS[c.vehicle], fmt(c.reference.a_w, '.3f'),
                fmt(c.engine.a_w, '.3f'), ratio(c.engine.a_w, c.reference.a_w),
                fmt(math.nan if c.linear is None else c.linear.a_w, ".3f"),
                pair(c.reference.crest_factor, c.engine.crest_factor, ".2f"),
                " / ".join(fmt(x.vdv, ".3g") if x.vdv_needed else "-" for x in (c.reference, c.engine)),
                ", ".join(c.reference.reaction), c.verdict] for c in cases]
    rep.text("### Ride comfort (ISO 2631-1)")
    rep.table(["class", "speed [m/s]", "car", "a_w ref [m/s^2]", "a_w MuJoCo", "MuJoCo / ref", "a_w linear",
               "crest factor ref / MuJoCo",
               f"VDV ref / MuJoCo [m/s^1.75] (crest > {fmt(CREST_FACTOR_LIMIT, 'g')} only)",
               "reaction (ref, Annex C)", "verdict"], comfort)
    head = ["class", "speed [m/s]", "car"]
    tail = ["verdict", "worst disp. NRMSE", "linear: worst disp. NRMSE"]
    rep.text("### Road holding")
    rep.table([*head, "RMS DTL / static ref [%]", "MuJoCo [%]", "MuJoCo / ref", "linear [%]",
               "lift-off ref [s] (in window, its flights)",
               f"lift-off MuJoCo [s] (in window, flights > {gap_mm})",
               "MuJoCo / ref", "linear tyre pulls [s] (in window, tyre force < -static)", *tail],
              _road_rows(cases, METRICS[1:3]))
    rep.text("### Suspension working space")
    rep.table([*head, "peak deflection ref [mm]", "MuJoCo [mm]", "MuJoCo / ref", "linear [mm]",
               "RMS defl ref [mm]", "MuJoCo [mm]", "MuJoCo / ref", "linear [mm]", *tail],
              _road_rows(cases, METRICS[3:]))
    add(rep, Plot("iso_roads", PLOTS + "roads_figure", (a.roads,),
                  caption="ISO 8608 roads: comfort, road holding and working space against speed per road "
                          f"class; MuJoCo solid, {refs} dashed."))


def sweep(rep: Report, a: PaperAnalysis) -> None:
    s, cfg = a.sweep, a.config
    rep.text(
        "## Beyond the paper: the unsprung mass swept\n\n"
        "The paper's question, how the unsprung mass changes ride and road holding, answered directly: "
        f"m_wheel from {fmt(min(cfg.sweep_masses), 'g')} to {quantity(max(cfg.sweep_masses), 'kg', 'g')} "
        f"on each car's body, ISO 8608 class {s.road_class} at {quantity(s.speed, 'm/s', 'g')} (same seed). "
        f"MuJoCo at the marked masses, graded against {reference_labels(s.cases)}: "
        f"{verdict_counts(c.verdict for c in s.cases)}{failures(s.new_cases)}; the reference alone on a "
        f"finer grid; {sum(s.from_grid)} of the {len(s.cases)} cases are the road grid's own runs (a car's "
        "own m_wheel on a road and speed of the grid), not run again. Lift-off in the window, as in the "
        "road-holding table.")
    rows = [[VEHICLE_LABELS[c.vehicle], fmt(c.m_wheel, 'g'),
             *(pair(scale * getattr(c.reference, key), scale * getattr(c.engine, key), spec)
               for key, scale, spec, _ in METRICS), c.verdict]
            for c in sorted(s.cases, key=lambda c: (c.vehicle != "ice", c.m_wheel))]
    rep.table(["body", "m_wheel [kg]", "a_w ref / MuJoCo [m/s^2]", "RMS DTL / static ref / MuJoCo [%]",
               "lift-off ref / MuJoCo [s]", "peak deflection ref / MuJoCo [mm]",
               "RMS defl ref / MuJoCo [mm]", "verdict"], rows)
    add(rep, Plot("mass_sweep", PLOTS + "sweep_figure", (s,),
                  caption="Unsprung-mass sweep: each metric against m_wheel, and comfort against road "
                          "holding (the trade-off); stars: the cars' own m_wheel."))


SECTIONS = (introduction, summary, constants, steps, claims, bode, conclusion, roads, sweep)


def report_data(a: PaperAnalysis, *, plain: bool = True) -> dict:
    """data.json: key -> plain JSON value (``plain``), else the analysis' objects it holds."""
    series = {i: {v: thinned(a.steps[(i, v)], DATA_STEP_S) for v in VEHICLES} for i in ("road", *MASS_ORDER)}
    data = {"constants": a.constants, **{f"step_road_{mass}": series["road"] for mass in MASS_ORDER},
            **{f"step_force_{target}": series[target] for target in MASS_ORDER}, "claims": a.claims,
            "bode": {"bode": a.bode, "mujoco_sines": a.sines}, "bode_checks": a.bode_checks_all,
            "conclusion": a.conclusion, "iso_roads": a.roads, "mass_sweep": a.sweep, "config": a.config,
            "wall_s": a.wall_s}
    return to_json(data) if plain else data


def write_report(a: PaperAnalysis, out_dir: str | os.PathLike, *, cache=False) -> str:
    """Write the report folder (``cache``: its figures', analyses.figures); the path of report.md."""
    with Report(out_dir, TITLE, cache=open_cache(cache), workers=a.config.jobs) as rep:
        for write in SECTIONS:
            write(rep, a)
        for key, value in report_data(a, plain=False).items():  # through to_json once, in rep.data
            rep.data(key, value)
    return os.path.join(os.fspath(out_dir), "report.md")
