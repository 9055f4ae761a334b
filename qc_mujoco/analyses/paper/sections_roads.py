"""The sections of the paper's report.md on the ISO 8608 roads: the paper's conclusion (checked on
the Bode plot and on the roads), the road grid, the unsprung-mass sweep (the rules: sections')."""

from __future__ import annotations

import math

from qc_mujoco.analyses.figures import Plot, add
from qc_mujoco.analyses.paper.analysis import PaperAnalysis
from qc_mujoco.analyses.paper.bode import SLIGHT_DB
from qc_mujoco.analyses.paper.conclusion import NOT_UNCOMFORTABLE_BELOW, SLIGHT_RATIO, road_pairs
from qc_mujoco.analyses.paper.roads import METRICS
from qc_mujoco.analyses.paper.sections import PLOTS, yes
from qc_mujoco.analyses.paper.text import holds, verdict_counts
from qc_mujoco.fileio.formatting import fmt, pair, quantity, ratio, span
from qc_mujoco.fileio.report import VEHICLE_LABELS, Report
from qc_mujoco.grading.compare import LIFT_OFF_GAP_M
from qc_mujoco.grading.findings import REFERENCE_LABELS
from qc_mujoco.scenario.scenarios import ISO_ROAD_TAPER_M  # an iso_road is flat to x = 0, then fades in
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.standards.iso2631 import CREST_FACTOR_LIMIT


def reference_labels(cases) -> str:
    models = sorted({c.reference_model for c in cases})
    return " and ".join(REFERENCE_LABELS.get(m, m) for m in models) or "no reference"


def _worst_a_w_error(cases, source: str) -> float:
    """The largest |a_w of ``source`` / the reference's a_w - 1| [-] over cases (nan: none)."""
    return max((abs(getattr(c, source).a_w / c.reference.a_w - 1.0) for c in cases
                if getattr(c, source) is not None), default=math.nan)


def _paired(a: PaperAnalysis, *, linear_only: bool = False) -> list:
    """The road cases of roads with both cars (where the linear model holds for both, if asked)."""
    return [c for _, both in road_pairs(a.roads) for c in both.values()
            if not linear_only or all(x.linear_valid for x in both.values())]


def engine_agreement(a: PaperAnalysis) -> str:
    """How MuJoCo's a_w and the reference's compare on every road, with the runs' grades."""
    cases = _paired(a)
    if not cases:
        return "no road has both cars"
    n = len(cases) // len(VEHICLES)
    return (f"against {reference_labels(cases)}, MuJoCo's a_w is within "
            f"{fmt(_worst_a_w_error(cases, 'engine'), '.2%')} of it on "
            f"{'the 1 road' if n == 1 else f'all {n} roads'} (its runs graded against it: "
            f"{verdict_counts(c.verdict for c in cases)})")


def linear_agreement(a: PaperAnalysis) -> str:
    """MuJoCo's a_w and the linear model's against the reference's where the linear model holds."""
    linear = _paired(a, linear_only=True)
    if not linear:
        return "the linear model holds on none of these roads"
    n = len(linear) // len(VEHICLES)
    text = (f"on the {n} road{'s' if n != 1 else ''} where it holds, MuJoCo's a_w is within "
            f"{fmt(_worst_a_w_error(linear, 'engine'), '.2%')} of the reference's")
    own = _worst_a_w_error(linear, "linear")
    return text if math.isnan(own) else text + f" and the linear model's within {fmt(own, '.2%')}"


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


def _failures(cases) -> str:
    """"; failing: <run>: <reason>; ..." for the cases that fail, or "" when none does."""
    failed = [f"{VEHICLE_LABELS[c.vehicle]} class {c.road_class} at {quantity(c.speed, 'm/s', 'g')}, "
              f"m_wheel {quantity(c.m_wheel, 'kg', 'g')}: {c.verdict_reason or c.verdict}"
              for c in cases if c.verdict != "pass"]
    return "; failing: " + "; ".join(failed) if failed else ""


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
        f"Verdicts: {verdict_counts(c.verdict for c in a.roads)}{_failures(a.roads)}.")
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
        f"{verdict_counts(c.verdict for c in s.cases)}{_failures(s.new_cases)}; the reference alone on a "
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
