"""``qc-mujoco study engines``' entry (load, run) and its folder DIR/report/: report.md,
data.json and front_<engine>.png per engine, from what analyses.studies.engines measured,
put in place whole by Report. DIR must be new or empty: the run cache makes a rerun cheap."""

from __future__ import annotations

import math
from pathlib import Path

from qc_mujoco.errors import QcError
from qc_mujoco.fileio.report import Report, check_out_dir
from qc_mujoco.analyses.studies import engines as study

__all__ = ["check_out", "load", "run", "write_report"]

MARKERS = {"float64": "o", "float32": "s"}
SETTING_COLUMNS = ["precision", "integrator", "timestep [ms]", "worst NRMSE", "flights missed",
                   "lift-off error [ms]", "landing error [ms]", "carriage error [mm]", "cost [s/s]", "front"]


def check_out(out: Path) -> None:
    """QcError unless ``out`` is new or an empty folder where a report can go."""
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise QcError(f"--out {str(out)!r} exists and is not an empty folder: give a new one")
    check_out_dir(out / "report")


def load(quick: bool, engines: str | None = None) -> tuple[list, dict]:
    """engines.load (the same engines, quick or not)."""
    return study.load(engines)


def run(out: Path, *, quick: bool = False, engines: str | None = None, progress: bool = True,
        **options) -> Path:
    """Run the study (``options``: executor.run_tasks') and write its report; report.md's path."""
    check_out(out)
    return write_report(out, study.run(quick=quick, engines=engines, progress=progress, **options))


def _ms(x: float) -> float:
    return 1000 * x if math.isfinite(x) else math.nan


def _front_figure(engine: str, mine: list, front: list):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    for precision, marker in MARKERS.items():
        pts = [s for s in mine if s.precision == precision and math.isfinite(s.error)]
        if pts:
            ax.loglog([s.cost for s in pts], [s.error for s in pts], marker, alpha=0.6, ms=5, label=precision)
    ax.loglog([s.cost for s in front], [s.error for s in front], "-", color="#d62728", label="Pareto front")
    ax.axhline(study.TARGET, color="k", lw=0.6, ls=":")
    ax.set_xlabel(f"{engine}: engine time per simulated second [s/s]")
    ax.set_ylabel("worst displacement NRMSE")
    ax.legend(fontsize=8)
    return fig


def write_report(out: Path, measured: study.Measured) -> Path:
    """DIR/report/ of ``measured``; the path of its report.md."""
    rows, speed = list(measured.rows), list(measured.throughput)
    found = study.settings_of(rows)
    cases = study.CASES[measured.quick]
    with Report(out / "report", "Study: the engines under test against the exact reference") as rep:
        rep.text(f"{'Quick version (reduced grid). ' if measured.quick else ''}{len(rows)} runs of the "
                 f"{study.VEHICLE.upper()}: {len(found)} settings (engine x precision x integrator x "
                 f"timestep) on {', '.join(cases)}, each graded by the runner against the exact contact "
                 f"reference. Error: the worst displacement NRMSE over the cases; cost: engine seconds per "
                 f"simulated second (mean over the cases, compilation excluded) on this machine, load "
                 f"average {measured.load_average:.2f} at the start; carriage error: the largest distance "
                 f"from its nominal path.")
        findings = study.findings(found, speed, measured.skipped)
        rep.text("## Findings\n\n" + "\n".join(f"- {f}" for f in findings))
        for engine, front in study.fronts(found).items():
            mine = [s for s in found if s.engine == engine]
            rep.text(f"## {engine}")
            rep.table(SETTING_COLUMNS, [[s.precision, s.integrator, f"{1000 * s.timestep:g}",
                                         study.pct(s.error), s.flights_missed, _ms(s.lift_off_error_s),
                                         _ms(s.landing_error_s), _ms(s.carriage_error_m), s.cost,
                                         "yes" if s in front else ""] for s in mine])
            rep.figure(f"front_{engine}", _front_figure(engine, mine, front),
                       caption=f"{engine}: error against cost, {len(mine)} settings",
                       data={"labels": [s.label() for s in front], "cost": [s.cost for s in front],
                             "error": [s.error for s in front]})
        rep.text(f"## Batch throughput\n\n{study.THROUGHPUT_STEPS} Euler steps of "
                 f"{1000 * study.THROUGHPUT_DT:g} ms on the pothole road, one Engine.run_batch call per "
                 f"batch of identical worlds.")
        rep.table(["engine", "precision", "device", "batch", "wall [s]", "world-steps per s"],
                  [[r[k] for k in ("engine", "precision", "device", "batch", "wall_s", "world_steps_per_s")]
                   for r in speed])
        failed = [r for r in rows if r["status"] != "ok"]
        if failed:
            rep.table(["failed run", "error"], [[f"{r['engine']} {r['precision']} {r['integrator']} "
                                                 f"{1000 * r['timestep_s']:g} ms {r['case']}", r["error"]]
                                                for r in failed])
        for key, value in (("rows", rows), ("throughput", speed), ("skipped", measured.skipped),
                           ("settings", found), ("findings", findings)):
            rep.data(key, value)
    return out / "report" / "report.md"
