"""``qc-mujoco sweep report DIR``: DIR/report/ (a metric against each axis, a heatmap over the first two,
a Pareto front) and DIR/results.csv; only the testbed's own files are replaced."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.csv as pacsv

from qc_mujoco.errors import QcError
from qc_mujoco.fileio.report import Report, check_out_dir
from qc_mujoco.analyses.sweep import analysis
from qc_mujoco.analyses.sweep.rows import STATUS_FAILED, STATUS_OK
from qc_mujoco.analyses.sweep.spec import parse_spec
from qc_mujoco.analyses.sweep.store import ResultStore, check_owned, remove_stale_temporaries, write_owned

__all__ = ["write_report", "CSV_NAME", "DEFAULT_METRIC", "DEFAULT_PARETO"]

CSV_NAME = "results.csv"
REPORT_DIR = "report"
DEFAULT_METRIC = "worst_displacement_nrmse"
DEFAULT_PARETO = ("engine_wall_time_s", "worst_displacement_nrmse")
MAX_LISTED = 10  # rows listed in a table (failed runs, the front)


def write_report(out, *, metric: str | None = None, pareto: tuple | None = None, what: str = "DIR") -> Path:
    """Write DIR/report/ and DIR/results.csv for the sweep in ``out`` (``what`` in messages); report.md."""
    store = ResultStore(out, what=what)
    out = store.out
    spec = parse_spec(store.spec_source(), origin=str(out / "spec.toml"))
    remove_stale_temporaries(out)
    check_owned(out, CSV_NAME)
    check_out_dir(out / REPORT_DIR)
    table = store.read()
    if table.num_rows == 0:
        raise QcError(f"{out}: no results stored yet")
    metric, pareto = metric or DEFAULT_METRIC, tuple(pareto or DEFAULT_PARETO)
    ok_table = table.filter(pc.equal(table.column("status"), STATUS_OK))
    for name, option in ((metric, "--metric"), *((n, "--pareto") for n in pareto)):
        if ok_table.num_rows and name not in ok_table.column_names:
            numeric = [f.name for f in ok_table.schema
                       if pa.types.is_floating(f.type) or pa.types.is_integer(f.type)]
            raise QcError(f"{option}: no column {name!r} in the results; numeric columns: "
                          f"{', '.join(numeric)}")
    write_owned(out, CSV_NAME, lambda tmp: pacsv.write_csv(table, tmp))

    status = analysis.column(table, "status")
    n_ok, n_failed = int(np.sum(status == STATUS_OK)), int(np.sum(status == STATUS_FAILED))
    lines = [spec.description, ""] if spec.description else []
    lines.append(f"{table.num_rows} of {spec.size} runs stored: {n_ok} ok, {n_failed} failed.")
    if spec.axes:
        lines.append(f"Axes: {', '.join(f'`{a}`' for a in spec.axes)}; fixed: "
                     f"{', '.join(f'`{n}` = {v}' for n, v in spec.fixed) or 'nothing'}.")
    verdict = analysis.column(table, "verdict")
    if counts := {v: int(np.sum(verdict == v)) for v in dict.fromkeys(verdict.tolist()) if v}:
        lines.append("Verdicts: " + ", ".join(f"{v} {n}" for v, n in counts.items()) + ".")
    wall = analysis.column(table, "wall_time_s") if "wall_time_s" in table.column_names else np.array([])
    if np.any(np.isfinite(wall)):
        lines.append(f"Wall time per run on its worker: median {np.nanmedian(wall):.3g} s, "
                     f"total {np.nansum(wall):.3g} s.")
    with Report(out / REPORT_DIR, f"Sweep: {spec.scenario}") as rep:
        rep.text("\n".join(lines))
        if n_failed:
            failed = [r for r in table.to_pylist() if r["status"] == STATUS_FAILED]
            rep.text(f"## Failed runs\n\n{len(failed)} runs raised (rerun them with `--retry-failed`)"
                     + (f"; the first {MAX_LISTED}:" if len(failed) > MAX_LISTED else ":"))
            rep.table(["index", "axes", "error"],
                      [[r["index"], _axes_of(r, spec), r["error"]] for r in failed[:MAX_LISTED]])
        if ok_table.num_rows:
            _per_axis(rep, spec, ok_table, metric)
            if len(spec.axes) >= 2:
                _heatmap(rep, spec, ok_table, metric)
            _pareto(rep, spec, ok_table, pareto)
        rep.text(f"Every row: `{CSV_NAME}` beside this folder, or "
                 f"`pyarrow.dataset.dataset('{out / 'results'}')`.")
    return out / REPORT_DIR / "report.md"


def _axes_of(row: dict, spec) -> str:
    return ", ".join(f"{a}={row[a]}" for a in spec.axes if a in row)


def _per_axis(rep, spec, table, metric) -> None:
    y = analysis.column(table, metric)
    rep.text(f"## `{metric}` against each axis\n\nDots: every run; line: the median per value (binned "
             f"into {analysis.BINS} when an axis has more than {analysis.MAX_LEVELS} values).")
    for axis in spec.axes:
        x = analysis.column(table, axis)
        g = analysis.group_by(x, y)
        fig, ax = plt.subplots(figsize=(6, 3.6))
        text = x.dtype == object
        pos = np.arange(len(g.labels), dtype=float) if text else g.centres
        ax.plot(g.level_of.astype(float) if text else x, y, "o", alpha=0.45, ms=4, label="runs")
        ax.plot(pos, g.median, "-", color="k", lw=1.5, label="median")
        if text:
            ax.set_xticks(pos, g.labels)
        _finish(ax, axis, metric, y)
        rep.figure(f"{metric}_vs_{axis}", fig, caption=f"{metric} against {axis}",
                   data={"labels": list(g.labels), "median": g.median, "min": g.lo, "max": g.hi,
                         "count": g.count})


def _finish(ax, xlabel: str, ylabel: str, y) -> None:
    """Labels, a legend, and a log y axis where ``y`` spans more than 30x."""
    ax.set(xlabel=xlabel, ylabel=ylabel)
    f = y[np.isfinite(y)]
    if f.size and f.min() > 0 and f.max() / f.min() > 30:
        ax.set_yscale("log")
    ax.legend(fontsize=8)


def _heatmap(rep, spec, table, metric) -> None:
    a, b = spec.axes[:2]
    la, lb, grid = analysis.group_by_two(analysis.column(table, a), analysis.column(table, b),
                                         analysis.column(table, metric))
    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * len(lb), 1.0 + 0.6 * len(la)))
    im = ax.imshow(grid, aspect="auto", origin="lower", cmap="viridis")
    ax.set_xticks(range(len(lb)), lb, rotation=45 if len(lb) > 4 else 0)
    ax.set_yticks(range(len(la)), la)
    ax.set(xlabel=b, ylabel=a)
    for (i, j), v in np.ndenumerate(grid):
        if math.isfinite(v):
            ax.text(j, i, f"{v:.3g}", ha="center", va="center", fontsize=7, color="w")
    fig.colorbar(im, ax=ax, label=f"median {metric}")
    rep.text(f"## `{metric}` over `{a}` x `{b}`\n\nMedian over the other axes in each cell.")
    rep.figure(f"{metric}_heatmap_{a}_{b}", fig, caption=f"median {metric} over {a} and {b}",
               data={a: list(la), b: list(lb), "median": grid})


def _pareto(rep, spec, table, names) -> None:
    xn, yn = names
    x, y = analysis.column(table, xn), analysis.column(table, yn)
    front = analysis.pareto_front(x, y)
    rows = table.to_pylist()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(x, y, "o", alpha=0.4, ms=4, label="runs")
    ax.plot(x[front], y[front], "-o", color="#d62728", ms=5, label="Pareto front")
    _finish(ax, xn, yn, y)
    rep.text(f"## Pareto front: `{xn}` against `{yn}` (both smaller is better)\n\n"
             f"{front.size} of {table.num_rows} runs are on the front"
             + (f"; the first {MAX_LISTED} by `{xn}`:" if front.size > MAX_LISTED else ":"))
    rep.figure(f"pareto_{xn}_{yn}", fig, caption=f"Pareto front of {xn} and {yn}",
               data={"index": [rows[i]["index"] for i in front], xn: x[front], yn: y[front]})
    rep.table(["index", "axes", xn, yn], [[rows[i]["index"], _axes_of(rows[i], spec), float(x[i]), float(y[i])]
                                          for i in front[:MAX_LISTED]])
