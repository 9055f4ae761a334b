"""``qc-mujoco study ev-retune``: the suspension that gives the in-wheel-motor EV back the ICE's
ride comfort, road holding and working space: a dense k_susp x c_susp grid on the exact linear
model (ev_linear) with its 3-D Pareto front and a seat scan at the best point, Gobbi and
Mastinu's closed forms (ev_linear) beside its optimum, and MuJoCo (one sweep each, ``extras = ["ride"]``) on
the ICE, the EV preset and the best EV settings, measured in the engine and the reference."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from linear_ref import EV, ICE
from qc_mujoco.grading import ride
from qc_mujoco.fileio.report import Report
from qc_mujoco.analyses.studies import common, ev_linear

__all__ = ["Candidate", "load", "run", "candidates", "write_report"]

FILES = {False: "ev_retune.toml", True: "ev_retune_quick.toml"}
RIDE = tuple(ride.COLUMNS)  # the sweep rows' ride columns: a_w, DLC, RMS and peak working space
LABELS = {"a_w": "a_w (ISO 2631-1)", "dtl_ratio": "DLC (road holding)", "susp_rms_m": "RMS working space"}


@dataclass(frozen=True)
class Candidate:
    """A suspension run in MuJoCo: its sweep folder name ('ice', 'ev-preset', 'ev-best-1', ...),
    vehicle, params ((field, value), ...) overriding the preset [SI], and linear_ratio (S, 3) the
    linear model's ratios to the ICE at each grid speed."""

    name: str
    vehicle: str
    params: tuple
    linear_ratio: np.ndarray


def _geom(spec) -> np.ndarray:
    lo, hi, n = spec
    return np.geomspace(float(lo), float(hi), int(n))


def load(quick: bool) -> dict:
    """The study file (checked by building the grid's axes)."""
    data = common.load_study_file(FILES[quick])
    for key in ("k_factors", "c_factors", "seat_factors"):
        _geom(data["linear"][key])
    return data


def candidates(grid: ev_linear.LinearGrid, n: int) -> list[Candidate]:
    """The ICE, the EV preset and the n EV settings with the smallest worst ratio."""
    out = [Candidate("ice", "ice", (), np.ones_like(grid.preset)),
           Candidate("ev-preset", "ev", (), grid.preset)]
    for rank, flat in enumerate(np.argsort(grid.worst, axis=None)[:n], start=1):
        i, j = np.unravel_index(flat, grid.worst.shape)
        out.append(Candidate(f"ev-best-{rank}", "ev", (("k_susp", float(grid.k_susp[i])),
                                                       ("c_susp", float(grid.c_susp[j]))), grid.ratio[i, j]))
    return out


def _best(grid: ev_linear.LinearGrid) -> tuple:
    """(i, j): the grid point with the smallest worst ratio."""
    return np.unravel_index(np.argmin(grid.worst), grid.worst.shape)


def _seat_scan(grid: ev_linear.LinearGrid, factors: np.ndarray) -> tuple[float, float, float]:
    """(best worst ratio, k_seat factor, c_seat factor) at the grid's best k_susp, c_susp."""
    i, j = _best(grid)
    base = EV.replace(k_susp=float(grid.k_susp[i]), c_susp=float(grid.c_susp[j]))
    best = (float(grid.worst[i, j]), 1.0, 1.0)
    for fk, fc in itertools.product(map(float, factors), repeat=2):
        p = base.replace(k_seat=EV.k_seat * fk, c_seat=EV.c_seat * fc)
        worst = float((ev_linear.spectral_metrics(p, grid.speeds) / grid.ice).max())
        if worst < best[0]:
            best = (worst, fk, fc)
    return best


def run(out: Path, *, quick: bool = False, progress: bool = True, **options) -> Path:
    """Run the study's sweeps (``options``: driver.run_sweeps') and write its report; its path."""
    data = load(quick)
    lin = data["linear"]
    grid = ev_linear.linear_grid(EV, ICE, k_factors=_geom(lin["k_factors"]),
                                 c_factors=_geom(lin["c_factors"]), speeds=lin["speeds"])
    v = data["verify"]
    cands = candidates(grid, int(v["candidates"]))
    specs = {c.name: common.sweep_spec(
        {"scenario": "iso_road", "description": f"study ev-retune: {c.name}", "extras": ["ride"],
         "grid": dict(v["grid"]),
         "fixed": {"vehicle": c.vehicle, **dict(v.get("fixed", {})), **dict(c.params)}},
        origin=f"{FILES[quick]}: {c.name}") for c in cands}
    common.run_sweeps(specs, out, progress=progress, **options)
    return write_report(out, data, grid, cands, quick=quick)


def _ratios_text(ratios) -> str:
    return ", ".join(f"{LABELS[m]} {ratios[k]:.3f}x" for k, m in enumerate(ev_linear.METRICS)) + "."


def write_report(out: Path, data: dict, grid: ev_linear.LinearGrid, cands: list[Candidate], *,
                 quick: bool) -> Path:
    import matplotlib.pyplot as plt

    feasible = grid.worst <= 1.0
    i, j = _best(grid)
    with Report(out / "report", "Study: retuning the EV's suspension") as rep:
        rep.text(f"{data['description']}. {'Quick version (reduced grid). ' if quick else ''}"
                 f"Dense grid ({grid.k_susp.size} x {grid.c_susp.size} k_susp x c_susp) on the exact linear "
                 "model, closed form over the ISO 8608 PSD at "
                 f"{', '.join(f'{v:g}' for v in grid.speeds)} m/s (ratios to the ICE are the same on every "
                 f"road class); MuJoCo (sweeps under `{common.SWEEPS_DIR}/`) on {len(cands)} suspensions.")
        rep.text("## The EV preset against the ICE (linear model, worst over speeds)\n\n"
                 + _ratios_text(grid.preset.max(axis=0)))
        rep.text(f"## The grid\n\n{int(feasible.sum())} of {feasible.size} settings match or beat the ICE on "
                 f"all three at every speed. Best (smallest worst ratio {grid.worst[i, j]:.4f}): k_susp = "
                 f"{grid.k_susp[i]:.4g} N/m ({grid.k_susp[i] / EV.k_susp:.3g}x the EV's), c_susp = "
                 f"{grid.c_susp[j]:.4g} N s/m ({grid.c_susp[j] / EV.c_susp:.3g}x): "
                 + _ratios_text(grid.ratio[i, j].max(axis=0)))
        edges = [name for name, idx, n in (("k_susp", i, grid.k_susp.size), ("c_susp", j, grid.c_susp.size))
                 if idx in (0, n - 1)]
        if edges:
            rep.text(f"The best point lies on the grid's edge in {' and '.join(edges)}: a wider grid may do "
                     "better (and a softer spring means more static sag, which this study does not bound).")
        _grid_figures(rep, plt, grid, feasible)
        factors = _geom(data["linear"]["seat_factors"])
        seat = _seat_scan(grid, factors)
        rep.text(f"Seat retune at that point (k_seat, c_seat x {', '.join(f'{f:.3g}' for f in factors)}): "
                 f"best worst ratio {seat[0]:.4f} at k_seat x {seat[1]:.3g}, c_seat x {seat[2]:.3g} "
                 f"({'it pays' if seat[0] < grid.worst[i, j] - 1e-4 else 'no gain'}: "
                 f"{grid.worst[i, j] - seat[0]:.2g} off the worst ratio).")
        _gobbi_mastinu(rep, plt, grid)
        _verify(rep, out, cands)
    return out / "report" / "report.md"


def _grid_figures(rep, plt, grid, feasible) -> None:
    fig, ax = plt.subplots(figsize=(6, 4.5))
    kf, cf = grid.k_susp / EV.k_susp, grid.c_susp / EV.c_susp
    im = ax.pcolormesh(cf, kf, grid.worst, shading="nearest", cmap="viridis")
    if feasible.any() and not feasible.all():
        ax.contour(cf, kf, grid.worst, levels=[1.0], colors="w")
    ax.plot([1], [1], "r*", ms=12, label="EV preset")
    ax.set(xscale="log", yscale="log", xlabel="c_susp / EV's", ylabel="k_susp / EV's")
    fig.colorbar(im, ax=ax, label="worst ratio to the ICE (<= 1: matches or beats it)")
    ax.legend(fontsize=8)
    rep.figure("worst_ratio_grid", fig,
               caption="worst ratio to the ICE over a_w, DLC and working space and speeds",
               data={"k_susp": grid.k_susp, "c_susp": grid.c_susp, "worst": grid.worst})
    pts = np.exp(np.log(grid.ratio).mean(axis=2)).reshape(-1, 3)  # each ratio's geometric mean over speeds
    front = ev_linear.pareto_3d(pts)
    fig, ax = plt.subplots(figsize=(6, 4.5))
    sc = ax.scatter(pts[:, 0], pts[:, 1], c=pts[:, 2], s=8, cmap="plasma", alpha=0.6)
    ax.plot(pts[front, 0], pts[front, 1], "o", mfc="none", mec="k", ms=6, label="Pareto front (3 metrics)")
    ax.plot([1], [1], "ks", ms=9, label="ICE")
    ax.plot(*np.exp(np.log(grid.preset).mean(axis=0))[:2], "r*", ms=12, label="EV preset")
    ax.set(xlabel="a_w / ICE's (geometric mean over speeds)", ylabel="DLC / ICE's")
    fig.colorbar(sc, ax=ax, label="RMS working space / ICE's")
    ax.legend(fontsize=8)
    rep.figure("pareto_ride_holding", fig,
               caption=f"{front.size} of {len(pts)} settings on the 3-metric Pareto front",
               data={"front": pts[front]})


def _gobbi_mastinu(rep, plt, grid) -> None:
    m_s, m_u = EV.m_seat + EV.m_body, EV.m_wheel
    c_star = ev_linear.optimal_damping(m_s=m_s, m_u=m_u, k=grid.k_susp, k_t=EV.k_tyre)
    c_grid = grid.c_susp[np.argmin(grid.ev[:, :, :, 0].mean(axis=2), axis=1)]  # a_w-optimal per spring
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog(grid.k_susp, c_grid, "o-", label="grid: c_susp minimising a_w (3 DOF, seat, Wk)")
    ax.loglog(grid.k_susp, c_star, "k--", label="Gobbi & Mastinu: c* = k sqrt((m_s + m_u) / k_t) (2 DOF)")
    ax.set(xlabel="k_susp [N/m]", ylabel="c_susp [N s/m]")
    ax.legend(fontsize=8)
    interior = (c_grid > grid.c_susp[0]) & (c_grid < grid.c_susp[-1])
    ratio = c_grid[interior] / c_star[interior]
    rep.text("## Against Gobbi and Mastinu (2001)\n\nTheir two-degree-of-freedom closed forms (white road "
             "velocity): the working space depends on the damper alone, var = W/2 (m_s + m_u) / c, and the "
             "body acceleration is least at c* = k sqrt((m_s + m_u) / k_t). "
             + (f"The grid's a_w-optimal damping is {ratio.min():.2f}-{ratio.max():.2f}x c* over the springs "
                "where it lies inside the grid: the seat, the Wk weighting and the tyre damping shift it."
                if ratio.size else
                "The grid's a_w-optimal damping lies on the grid's edge for every spring."))
    rep.figure("gobbi_mastinu", fig, caption="a_w-optimal damping against the two-DOF closed form",
               data={"k_susp": grid.k_susp, "c_grid": c_grid, "c_star": c_star})


def _verify(rep, out: Path, cands: list[Candidate]) -> None:
    """MuJoCo's and the reference's ratios {name: {column: (engine, reference)}}: each candidate's
    ride metrics over the ICE's, per road averaged over seeds, worst over the roads."""
    means = {}  # name -> {(road_class, speed): {column: mean over seeds}}
    for c in cands:
        roads: dict = {}
        for r in common.read_sweep(out, c.name)[1].to_pylist():
            if r["status"] == "ok":
                roads.setdefault((r["road_class"], r["speed"]), []).append(r)
        means[c.name] = {key: {k: np.mean([r[k] for r in rows]) for k in (*RIDE, *(f"ref_{k}" for k in RIDE))}
                         for key, rows in roads.items()}
    ice, ratios = means["ice"], {}
    for c in cands:
        ratios[c.name] = {}
        for col in RIDE:
            worst = [(m[col] / ice[key][col], m[f"ref_{col}"] / ice[key][f"ref_{col}"])
                     for key, m in means[c.name].items() if key in ice]
            ratios[c.name][col] = tuple(np.max(worst, axis=0)) if worst else (math.nan, math.nan)
    rep.text("## Verified in MuJoCo\n\nWorst over the roads of each metric's ratio to the ICE on the same "
             "roads (seed-averaged), in MuJoCo and in the reference on the same road input; the linear "
             "grid's prediction beside (worst over its speeds).")
    rows = []
    for c in cands[1:]:
        r, lin = ratios[c.name], c.linear_ratio.max(axis=0)
        rows.append([c.name, ", ".join(f"{k}={v:.4g}" for k, v in c.params) or "preset",
                     *(f"{r[col][0]:.3f} / {r[col][1]:.3f} / {lin[k]:.3f}" for k, col in enumerate(RIDE[:3])),
                     "{:.3f} / {:.3f}".format(*r["ride_sws_peak"])])
    rep.table(["suspension", "settings", "a_w (MuJoCo / ref / linear)", "DLC", "RMS working space",
               "peak working space (MuJoCo / ref)"], rows)
    beats = {c.name: all(ratios[c.name][col][0] <= 1.0 for col in RIDE[:3]) for c in cands[1:]}
    rep.text("\n".join(f"- {name}: {'matches or beats' if ok else 'does not beat'} the ICE on all three in "
                       "MuJoCo" for name, ok in beats.items()))
    rep.data("mujoco_ratios", {n: {k: list(v) for k, v in r.items()} for n, r in ratios.items()})
