"""The paper's results in words: the terminal summary, the report's headline findings and the
labels both use. Every number comes from the analysis or from the constant it describes."""

from __future__ import annotations

from collections import Counter

import numpy as np

from qc_mujoco.grading.compare import VERDICTS
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.analyses.paper.analysis import PaperAnalysis
from qc_mujoco.analyses.paper.bands import COMFORT_BAND_HZ, NAMED_RANGE_HZ, band_text
from qc_mujoco.analyses.paper.bode import MAGNITUDE_LIMIT_DB, PHASE_CROSSOVER_DEG
from qc_mujoco.analyses.paper.claims import PRIMARY_BAND
from qc_mujoco.fileio.formatting import fmt, pair, percent, quantity, span


def bode_claim_labels() -> dict:
    """BodeClaims field -> the claim in words."""
    band = band_text(*COMFORT_BAND_HZ)
    return {
        "no_minus_180_crossover_in_band": f"no {quantity(PHASE_CROSSOVER_DEG, 'deg', 'g')} phase crossover in {band}",
        "magnitude_below_10db_in_band": f"magnitude below {quantity(MAGNITUDE_LIMIT_DB, 'dB', 'g')} in {band}",
        "ev_differs_slightly_in_band": f"EV differs only slightly in {band}",
        "ev_differs_only_in_band": f"... and only there ({band_text(*NAMED_RANGE_HZ)})",
    }


def holds(flag: bool) -> str:
    """"holds" or "does not hold"."""
    return "holds" if flag else "does not hold"


def verdict_counts(verdicts) -> str:
    """"N pass, M fail, ..." in compare.VERDICTS' order, then any other verdicts."""
    counts = Counter(verdicts)
    order = [v for v in VERDICTS if v in counts] + sorted(v for v in counts if v not in VERDICTS)
    return ", ".join(f"{counts[v]} {v}" for v in order)


def format_summary(a: PaperAnalysis) -> str:
    """A short plain-text summary for the terminal: the claims and the headline checks."""
    worst = max(s.max_nrmse for s in a.steps.values())
    primary = percent(PRIMARY_BAND)
    lines = [f"Settling-time claims (road step, exact reference; MuJoCo's step runs agree to NRMSE "
             f"{fmt(worst, '.1e')}):",
             f"  {'response':<27} {'paper ICE/EV':>13} {primary + ' ICE/EV':>13} {'closest ICE/EV':>15}  times  change"]
    for c in a.claims:
        cl, p, q = c.claim, c.primary, c.closest
        lines.append(f"  {cl.response:<27} {fmt(cl.ice_s, '>6g')}/{fmt(cl.ev_s, '<6g')} "
                     f"{fmt(p.ice_s, '6.3f')}/{fmt(p.ev_s, '<6.3f')} "
                     f"{fmt(q.ice_s, '7.3f')}/{fmt(q.ev_s, '<7.3f')}  {'yes' if c.reproduced_by else 'no':<5}  "
                     f"{fmt(c.change_pct, '+.1f')}% vs {cl.change_text}: {holds(c.change_holds)}")
    labels = bode_claim_labels()
    lines += ["Bode claims (seat displacement per road displacement):"]
    lines += [f"  {labels[k]}: {holds(v)}" for k, v in a.bode_checks.holds.items()]
    k = a.conclusion
    lines += ["Conclusion:",
              f"  EV slightly harsher: Bode peak {quantity(k.bode_peak_diff_db, 'dB', '+.2f')} "
              f"({holds(k.harsher_bode)}); "
              f"ISO 2631-1 a_w EV/ICE exact reference {span(k.a_w_ratio_ev_over_ice.reference, '.4f')} "
              f"({holds(k.harsher_iso2631_reference)}), MuJoCo {span(k.a_w_ratio_ev_over_ice.engine, '.4f')} "
              f"({holds(k.harsher_iso2631)})",
              f"  within the comfortable range: seat resonance "
              f"{pair(k.bode_peak_hz['ice'], k.bode_peak_hz['ev'], '.2f')} Hz "
              f"({', '.join(k.paper_band_of_peak[n] for n in VEHICLES)}; {holds(k.comfortable_paper_bands)}); "
              f"EV not uncomfortable (ISO 2631-1, MuJoCo) on {len(k.ev_roads_not_uncomfortable)} of "
              f"{len(k.ev_reactions)} roads",
              f"ISO roads and sweep, MuJoCo against the exact reference: {graded_runs(a)}"]
    return "\n".join(lines)


def graded_runs(a: PaperAnalysis) -> str:
    """The ISO-road and sweep runs' verdicts against their reference, and where the linear
    model holds, each run counted once (the sweep's runs at the cars' own masses are the
    road grid's)."""
    runs = a.roads + a.sweep.new_cases
    return (f"{len(runs)} runs, {verdict_counts(c.verdict for c in runs)}; the linear model holds on "
            f"{sum(c.linear_valid for c in runs)} of them")


def _iso_word(k) -> str:
    """The exact reference's EV / ICE a_w ratios on the ISO roads, in words."""
    ratios = np.asarray(k.a_w_ratio_ev_over_ice.reference, dtype=float)
    if k.harsher_iso2631_reference:
        return "slightly harsher"
    if ratios.size and np.all(ratios > 1.0):
        return "harsher"
    if ratios.size and np.all(ratios <= 1.0):
        return "not harsher"
    return "harsher on some roads only"


def summary_points(a: PaperAnalysis) -> list[str]:
    """The headline findings, each a sentence with its numbers."""
    claims = a.claims
    reproduced = [c for c in claims if c.reproduced_by]
    changes = [c for c in claims if c.change_holds]
    worst = max(claims, key=lambda c: c.closest.error)
    k, h = a.conclusion, a.bode_checks.holds
    diff = k.bode_peak_diff_db
    bode_word = ("slightly harsher by the Bode plot" if k.harsher_bode else
                 "harsher by the Bode plot, more than slightly" if diff > 0 else "not harsher by the Bode plot")
    bode_join = "and" if (k.harsher_bode == k.harsher_iso2631_reference) else "but"
    comfort = band_text(*COMFORT_BAND_HZ)
    inside = [n.upper() for n in VEHICLES if k.paper_band_of_peak[n] == "comfortable"]
    bands = (f"the seat resonance lies inside the paper's comfortable {comfort} band for {', '.join(inside)}"
             if inside else f"both seat resonances lie outside the paper's comfortable {comfort} band")
    first = claims[0]
    labels = bode_claim_labels()
    out = [
        f"Settling times: {len(reproduced)} of {len(claims)} of the paper's ICE/EV pairs are reproduced from its own "
        f"Table 2 under any searched criterion ({percent(PRIMARY_BAND)} band: e.g. {first.claim.response} "
        f"{pair(first.primary.ice_s, first.primary.ev_s, '.2f')} s against the paper's "
        f"{pair(first.claim.ice_s, first.claim.ev_s, 'g')} s; the worst, {worst.claim.response}, is "
        f"{percent(worst.closest.error, '.0f')} off even "
        f"under its closest criterion). The EV settles later in {sum(c.ev_slower for c in claims)} of {len(claims)}; "
        f"the stated change holds for {len(changes)} ({', '.join(c.claim.response for c in changes) or 'none'}).",
        "Bode (seat displacement per road displacement): "
        + "; ".join(f"{labels[key]}: {holds(ok)}" for key, ok in h.items()) + ".",
        f"Conclusion: the EV's seat resonance peak is {quantity(abs(diff), 'dB', '.2f')} "
        f"{'higher' if diff > 0 else 'lower'} than "
        f"the ICE's ({bode_word}), {bode_join} its ISO 2631-1 a_w is "
        f"{span(k.a_w_ratio_ev_over_ice.reference, '.4f')} x the ICE's on the ISO roads (the exact contact "
        f"reference, every road; MuJoCo {span(k.a_w_ratio_ev_over_ice.engine, '.4f')}, both cars' runs passing on "
        f"{len(k.passing_roads)} of {len(k.ev_reactions)} roads; the linear model "
        f"{span(k.a_w_ratio_ev_over_ice.linear, '.4f')}, holding for both cars on {len(k.linear_roads)}): "
        f"{_iso_word(k)}. "
        f"Seat resonances ICE {quantity(k.bode_peak_hz['ice'], 'Hz', '.2f')}, EV "
        f"{quantity(k.bode_peak_hz['ev'], 'Hz', '.2f')}: {bands}; "
        f"the EV is 'not uncomfortable' (ISO 2631-1, MuJoCo) on "
        f"{len(k.ev_roads_not_uncomfortable)} of {len(k.ev_reactions)} roads.",
    ]
    ratios = [c.engine.a_w / c.reference.a_w for c in a.roads]
    out.append(f"MuJoCo against the exact contact reference on the ISO roads and the sweep (each run counted once): "
               f"{graded_runs(a)}; a_w MuJoCo / reference {span(ratios, '.3f')}.")
    return out
