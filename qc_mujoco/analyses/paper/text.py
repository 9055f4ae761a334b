"""The paper's results in words: the terminal summary, the report's headline findings and its sentences
on how MuJoCo, the reference and the linear model agree."""

from __future__ import annotations

import math
from collections import Counter

import numpy as np

from qc_mujoco.grading.compare import VERDICTS
from qc_mujoco.grading.findings import REFERENCE_LABELS
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.analysis import PaperAnalysis
from qc_mujoco.analyses.paper.bode import (
    COMFORT_BAND_HZ, MAGNITUDE_LIMIT_DB, NAMED_RANGE_HZ, PHASE_CROSSOVER_DEG, band_text,
)
from qc_mujoco.analyses.paper.claims import PRIMARY_BAND
from qc_mujoco.analyses.paper.conclusion import road_pairs
from qc_mujoco.fileio.formatting import fmt, pair, percent, quantity, span
from qc_mujoco.fileio.report import VEHICLE_LABELS


def bode_claim_labels() -> dict:
    band = band_text(*COMFORT_BAND_HZ)
    crossover, limit = quantity(PHASE_CROSSOVER_DEG, 'deg', 'g'), quantity(MAGNITUDE_LIMIT_DB, 'dB', 'g')
    return {
        "no_minus_180_crossover_in_band": f"no {crossover} phase crossover in {band}",
        "magnitude_below_10db_in_band": f"magnitude below {limit} in {band}",
        "ev_differs_slightly_in_band": f"EV differs only slightly in {band}",
        "ev_differs_only_in_band": f"... and only there ({band_text(*NAMED_RANGE_HZ)})",
    }


def holds(flag: bool) -> str:
    return "holds" if flag else "does not hold"


def verdict_counts(verdicts) -> str:
    """"N pass, M fail, ..." in compare.VERDICTS' order, then any other verdicts."""
    counts = Counter(verdicts)
    order = [v for v in VERDICTS if v in counts] + sorted(v for v in counts if v not in VERDICTS)
    return ", ".join(f"{counts[v]} {v}" for v in order)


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


def failures(cases) -> str:
    """"; failing: <run>: <reason>; ..." for the cases that fail, or "" when none does."""
    failed = [f"{VEHICLE_LABELS[c.vehicle]} class {c.road_class} at {quantity(c.speed, 'm/s', 'g')}, "
              f"m_wheel {quantity(c.m_wheel, 'kg', 'g')}: {c.verdict_reason or c.verdict}"
              for c in cases if c.verdict != "pass"]
    return "; failing: " + "; ".join(failed) if failed else ""


def format_summary(a: PaperAnalysis) -> str:
    """The terminal summary: the claims and the headline checks."""
    primary = percent(PRIMARY_BAND)
    lines = [f"Settling-time claims (road step, exact reference; MuJoCo's step runs agree to NRMSE "
             f"{fmt(max(s.max_nrmse for s in a.steps.values()), '.1e')}):",
             f"  {'response':<27} {'paper ICE/EV':>13} {primary + ' ICE/EV':>13} {'closest ICE/EV':>15}  "
             "times  change"]
    for c in a.claims:
        cl, p, q = c.claim, c.primary, c.closest
        lines.append(f"  {cl.response:<27} {fmt(cl.ice_s, '>6g')}/{fmt(cl.ev_s, '<6g')} "
                     f"{fmt(p.ice_s, '6.3f')}/{fmt(p.ev_s, '<6.3f')} "
                     f"{fmt(q.ice_s, '7.3f')}/{fmt(q.ev_s, '<7.3f')}  "
                     f"{'yes' if c.reproduced_by else 'no':<5}  {fmt(c.change_pct, '+.1f')}% vs "
                     f"{cl.change_text}: {holds(c.change_holds)}")
    labels, k = bode_claim_labels(), a.conclusion
    lines += ["Bode claims (seat displacement per road displacement):"]
    lines += [f"  {labels[key]}: {holds(v)}" for key, v in a.bode_checks.holds.items()]
    lines += ["Conclusion:",
              f"  EV slightly harsher: Bode peak {quantity(k.bode_peak_diff_db, 'dB', '+.2f')} "
              f"({holds(k.harsher_bode)}); ISO 2631-1 a_w EV/ICE exact reference "
              f"{span(k.a_w_ratio_ev_over_ice.reference, '.4f')} ({holds(k.harsher_iso2631_reference)}), "
              f"MuJoCo {span(k.a_w_ratio_ev_over_ice.engine, '.4f')} ({holds(k.harsher_iso2631)})",
              f"  within the comfortable range: seat resonance "
              f"{pair(k.bode_peak_hz['ice'], k.bode_peak_hz['ev'], '.2f')} Hz "
              f"({', '.join(k.paper_band_of_peak[n] for n in VEHICLES)}; "
              f"{holds(k.comfortable_paper_bands)}); "
              f"EV not uncomfortable (ISO 2631-1, MuJoCo) on {len(k.ev_roads_not_uncomfortable)} of "
              f"{len(k.ev_reactions)} roads",
              f"ISO roads and sweep, MuJoCo against the exact reference: {graded_runs(a)}"]
    return "\n".join(lines)


def graded_runs(a: PaperAnalysis) -> str:
    """The ISO-road and sweep runs' verdicts and linear model, each run once (the sweep reuses the grid's)."""
    runs = a.roads + a.sweep.new_cases
    return (f"{len(runs)} runs, {verdict_counts(c.verdict for c in runs)}; the linear model holds on "
            f"{sum(c.linear_valid for c in runs)} of them")


def summary_points(a: PaperAnalysis) -> list[str]:
    claims, k = a.claims, a.conclusion
    reproduced = [c for c in claims if c.reproduced_by]
    changes = [c for c in claims if c.change_holds]
    worst = max(claims, key=lambda c: c.closest.error)
    diff, ratios = k.bode_peak_diff_db, k.a_w_ratio_ev_over_ice
    ref = np.asarray(ratios.reference, dtype=float)  # the exact reference's, in words:
    iso_word = ("slightly harsher" if k.harsher_iso2631_reference
                else "harsher" if ref.size and np.all(ref > 1)
                else "not harsher" if ref.size and np.all(ref <= 1) else "harsher on some roads only")
    bode_word = ("slightly harsher by the Bode plot" if k.harsher_bode
                 else "harsher by the Bode plot, more than slightly" if diff > 0
                 else "not harsher by the Bode plot")
    comfort = band_text(*COMFORT_BAND_HZ)
    inside = [n.upper() for n in VEHICLES if k.paper_band_of_peak[n] == "comfortable"]
    bands = (f"the seat resonance lies inside the paper's comfortable {comfort} band for {', '.join(inside)}"
             if inside else f"both seat resonances lie outside the paper's comfortable {comfort} band")
    first, labels = claims[0], bode_claim_labels()
    return [
        f"Settling times: {len(reproduced)} of {len(claims)} of the paper's ICE/EV pairs are reproduced from "
        f"its own Table 2 under any searched criterion ({percent(PRIMARY_BAND)} band: e.g. "
        f"{first.claim.response} {pair(first.primary.ice_s, first.primary.ev_s, '.2f')} s against the "
        f"paper's {pair(first.claim.ice_s, first.claim.ev_s, 'g')} s; the worst, {worst.claim.response}, is "
        f"{percent(worst.closest.error, '.0f')} off even under its closest criterion). The EV settles later "
        f"in {sum(c.ev_slower for c in claims)} of {len(claims)}; the stated change holds for {len(changes)} "
        f"({', '.join(c.claim.response for c in changes) or 'none'}).",
        "Bode (seat displacement per road displacement): "
        + "; ".join(f"{labels[key]}: {holds(ok)}" for key, ok in a.bode_checks.holds.items()) + ".",
        f"Conclusion: the EV's seat resonance peak is {quantity(abs(diff), 'dB', '.2f')} "
        f"{'higher' if diff > 0 else 'lower'} than the ICE's ({bode_word}), "
        f"{'and' if k.harsher_bode == k.harsher_iso2631_reference else 'but'} its ISO 2631-1 a_w is "
        f"{span(ratios.reference, '.4f')} x the ICE's on the ISO roads (the exact contact reference, every "
        f"road; MuJoCo {span(ratios.engine, '.4f')}, both cars' runs passing on {len(k.passing_roads)} of "
        f"{len(k.ev_reactions)} roads; the linear model {span(ratios.linear, '.4f')}, holding for both cars "
        f"on {len(k.linear_roads)}): {iso_word}. Seat resonances ICE "
        f"{quantity(k.bode_peak_hz['ice'], 'Hz', '.2f')}, EV {quantity(k.bode_peak_hz['ev'], 'Hz', '.2f')}: "
        f"{bands}; the EV is 'not uncomfortable' (ISO 2631-1, MuJoCo) on {len(k.ev_roads_not_uncomfortable)} "
        f"of {len(k.ev_reactions)} roads.",
        "MuJoCo against the exact contact reference on the ISO roads and the sweep (each run counted once): "
        f"{graded_runs(a)}; a_w MuJoCo / reference "
        f"{span([c.engine.a_w / c.reference.a_w for c in a.roads], '.3f')}.",
    ]
