"""``qc-mujoco study engines``: the engines under test (sim.engines), each engine x precision x
integrator x timestep a *setting*, run on cells of validate's pothole map and an ISO 8608 road,
graded by the runner (tasks on the one executor, cached), and each engine's batch throughput
(measured now, never cached). Rows are plain dicts, reduced by :func:`settings_of`,
:func:`fronts` and :func:`findings` into DIR/report/ (report.md, data.json, front_<engine>.png)."""

from __future__ import annotations

import itertools
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qc_mujoco import arguments
from qc_mujoco.errors import QcError
from qc_mujoco.fileio.report import Report, check_out_dir
from qc_mujoco.pipeline import executor, runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim import engines as registry
from qc_mujoco.analyses.studies.common import pct
from qc_mujoco.analyses.sweep.analysis import pareto_front
from qc_mujoco.analyses.sweep.rows import metrics_from_comparison

__all__ = ["Measured", "Setting", "load", "tasks", "grade", "throughput", "settings_of", "fronts", "findings",
           "run", "write_report"]

VEHICLE = "ev"
# {quick: {case: (scenario, options)}}: cells of validate's map, one with a flight (5 m/s, 100 mm)
# and a slow short one, and a class C road; quick: not the slow one, 1 s each. MJX compiles once
# per model, step count and precision (~50 s on 2 loaded cores): the quick grid stays within 5 min.
CASES = {False: {"pothole-5-100": ("pothole", {"speed": 5.0, "depth": 0.1, "length": 0.6, "duration": 1.5}),
                 "pothole-2-30": ("pothole", {"speed": 2.0, "depth": 0.03, "length": 0.3, "duration": 1.5}),
                 "iso-C-20": ("iso_road", {"speed": 20.0, "road_class": "C", "duration": 2.0})}}
CASES[True] = {k: (s, {**o, "duration": 1.0}) for k, (s, o) in CASES[False].items() if k != "pothole-2-30"}
INTEGRATORS = {False: ("Euler", "RK4", "implicitfast"), True: ("Euler",)}  # the three MJX runs
# s; quick: the ISO road's default only (one MJX compile fewer per case and precision)
TIMESTEPS = {False: (1e-3, 5e-4, 2.5e-4, 1.25e-4), True: (1.25e-4,)}
BATCHES = {False: (1, 64, 1024), True: (1, 64)}  # worlds per Engine.run_batch call
THROUGHPUT_STEPS, THROUGHPUT_DT = 400, 2.5e-4  # a 0.1 s pothole run, Euler
TARGET = 0.01  # the question: which timestep each engine needs for 1% NRMSE
# Seconds a task takes on one core, for the executor: (once per task, per step). MuJoCo C
# ~40 us per step graded; MJX ~50 s of JIT, 220 us per step; Warp on CPU 63 s, 54 ms per step.
COST = {"mujoco": (0.2, 4e-5), "mjx": (50.0, 3e-4), "warp": (63.0, 5.4e-2)}
METRICS = ("worst_displacement_nrmse", "flights_missed_flights_count", "flights_lift_off_time_error_s",
           "flights_landing_time_error_s")
MARKERS = {"float64": "o", "float32": "s"}
SETTING_COLUMNS = ["precision", "integrator", "timestep [ms]", "worst NRMSE", "flights missed",
                   "lift-off error [ms]", "landing error [ms]", "carriage error [mm]", "cost [s/s]", "front"]


@dataclass(frozen=True)
class Setting:
    """One engine x precision x integrator x timestep [s] over the cases: error, the worst
    displacement NRMSE (inf if a run failed); cost, engine seconds per simulated second (mean);
    flights missed (sum); lift-off and landing time errors [s] and the carriage's largest
    distance from its nominal path [m] (worst; nan where none was graded); failed runs."""

    engine: str
    precision: str
    integrator: str
    timestep: float
    error: float
    cost: float
    flights_missed: int
    lift_off_error_s: float
    landing_error_s: float
    carriage_error_m: float
    failed: int

    def label(self) -> str:
        return f"{self.precision} {self.integrator} {1000 * self.timestep:g} ms"


@dataclass(frozen=True)
class Measured:
    """rows (one dict per run, :func:`grade`), throughput (one dict per engine, precision and
    batch), skipped ({engine: why}), quick, and the load average when the study started."""

    rows: tuple
    throughput: tuple
    skipped: dict
    quick: bool
    load_average: float


def load(quick: bool = False, engines: str | None = None) -> tuple[list, dict]:
    """([(engine, precision), ...], {engine: why skipped}) for ``--engines`` (comma-separated;
    None: every engine installed), the same quick or not. A named engine must exist and be
    installed (QcError); Warp on a CPU is skipped unless named."""
    wanted = list(registry.ENGINES) if engines is None else [n.strip() for n in engines.split(",")]
    if len(set(wanted)) != len(wanted):
        raise QcError(f"--engines {engines!r}: an engine is named twice")
    chosen, skipped = [], {}
    for name in wanted:
        impl = registry.ENGINES[arguments.name("engine", name, registry.ENGINES)]
        if engines is not None:
            registry.get(name)  # not installed: the QcError with the install line
        elif not impl.available():
            skipped[name] = f"not installed: pip install -e '.[{name}]'"
            continue
        elif name == "warp" and impl.device().startswith("cpu"):
            skipped[name] = "on a CPU (~54 ms per step after ~63 s of compilation): name it in --engines"
            continue
        chosen += [(name, p) for p in impl.precisions]
    return chosen, skipped


def tasks(quick: bool, chosen: list) -> list:
    """One executor Task per setting and case (the engine's version in its key)."""
    out = []
    for (name, precision), integrator, dt, (case, (scenario, opts)) in itertools.product(
            chosen, INTEGRATORS[quick], TIMESTEPS[quick], CASES[quick].items()):
        args = (name, registry.ENGINES[name].version(), precision, integrator, dt, case, scenario,
                tuple(sorted(opts.items())))
        label = f"{name} {precision} {integrator} {dt:g} s {case}"
        out.append(executor.Task(f"{__name__}:grade", args, label,
                                 cost_s=COST[name][0] + COST[name][1] * opts["duration"] / dt))
    return out


def grade(engine: str, version: str, precision: str, integrator: str, timestep: float, case: str,
          scenario: str, options: tuple) -> dict:
    """One run graded (runner.run) as a row; a refused or diverged run: status 'failed'."""
    row = {"engine": engine, "engine_version": version, "precision": precision, "integrator": integrator,
           "timestep_s": timestep, "case": case}
    sc = scenarios.make(scenario, **dict(options))
    try:
        r = runner.run(VEHICLE, sc, integrator=integrator, timestep=timestep, engine=engine,
                       precision=precision)
    except QcError as exc:
        return {**row, "status": "failed", "error": " ".join(str(exc).split())}
    m = metrics_from_comparison(r.comparison)
    return {**row, "status": "ok", "error": "", "verdict": r.verdict,
            **{k: m.get(k, math.nan) for k in METRICS},
            "carriage_error_m": float(np.max(np.abs(r.engine.carriage_x - r.x))),
            "cost_s_per_s": r.engine.wall_time_s / sc.duration, "device": r.provenance["device"]}


def throughput(chosen: list, batches: tuple) -> list[dict]:
    """World-steps per second of each (engine, precision) at each batch size: one run_batch call
    of identical pothole runs (compilation excluded, as the engines time themselves)."""
    sc = scenarios.make("pothole", speed=5.0, duration=THROUGHPUT_STEPS * THROUGHPUT_DT)
    prepared = runner.prepare(VEHICLE, sc, integrator="Euler", timestep=THROUGHPUT_DT)
    nstep = prepared.inputs.t.size - 1
    rows = []
    for (name, precision), b in itertools.product(chosen, batches):
        impl = registry.get(name, precision)
        wall = sum(r.wall_time_s for r in impl.run_batch([prepared] * b, precision=precision))
        rows.append({"engine": name, "precision": precision, "device": impl.device(), "batch": b,
                     "nstep": nstep, "wall_s": wall, "world_steps_per_s": b * nstep / wall})
    return rows


def settings_of(rows: list[dict]) -> list[Setting]:
    """The settings of the graded rows, cheapest first."""
    groups: dict = {}
    for r in rows:
        groups.setdefault((r["engine"], r["precision"], r["integrator"], r["timestep_s"]), []).append(r)
    out = []
    for key, members in groups.items():
        ok = [r for r in members if r["status"] == "ok"]
        failed = len(members) - len(ok)
        worst = {k: max((r[k] for r in ok if not math.isnan(r[k])), default=math.nan) for k in (
            "worst_displacement_nrmse", "flights_lift_off_time_error_s", "flights_landing_time_error_s",
            "carriage_error_m")}
        out.append(Setting(*key, error=math.inf if failed else worst["worst_displacement_nrmse"],
                           cost=float(np.mean([r["cost_s_per_s"] for r in ok])) if ok else math.inf,
                           flights_missed=int(sum(r["flights_missed_flights_count"] for r in ok)),
                           lift_off_error_s=worst["flights_lift_off_time_error_s"],
                           landing_error_s=worst["flights_landing_time_error_s"],
                           carriage_error_m=worst["carriage_error_m"], failed=failed))
    return sorted(out, key=lambda s: s.cost)


def fronts(found: list[Setting]) -> dict:
    """{engine: its settings on the cost-error Pareto front, cheapest first}."""
    out = {}
    for engine in dict.fromkeys(s.engine for s in found):
        mine = [s for s in found if s.engine == engine]
        out[engine] = [mine[i] for i in pareto_front([s.cost for s in mine], [s.error for s in mine])]
    return out


def _timesteps_for_target(mine: list[Setting]) -> str:
    parts = []
    for integrator in dict.fromkeys(s.integrator for s in mine):
        best = max((s for s in mine if s.integrator == integrator and s.error <= TARGET),
                   key=lambda s: s.timestep, default=None)
        parts.append(f"{integrator} at {1000 * best.timestep:g} ms ({pct(best.error)})" if best
                     else f"{integrator} at none of the grid's timesteps")
    cheapest = min((s for s in mine if s.error <= TARGET), key=lambda s: s.cost, default=None)
    if cheapest is None:
        return ", ".join(parts) + "; no setting of the grid is within it."
    return (", ".join(parts) + f"; the cheapest such setting {cheapest.label()} costs "
            f"{cheapest.cost:.3g} s per simulated s.")


def _float32(found: list[Setting], engine: str) -> str | None:
    """float32 against float64 (the engine's own, else MuJoCo C's) at the same settings."""
    base = engine if any((s.engine, s.precision) == (engine, "float64") for s in found) else "mujoco"
    ref = {(s.integrator, s.timestep): s for s in found if (s.engine, s.precision) == (base, "float64")}
    pairs = [(a, ref[a.integrator, a.timestep]) for a in found
             if (a.engine, a.precision) == (engine, "float32") and (a.integrator, a.timestep) in ref]
    failed = sum(a.failed for a, _ in pairs)
    pairs = [(a, b) for a, b in pairs if not a.failed and not b.failed]
    if not pairs:
        return f"float32 ({engine}): {failed} runs failed, none to compare." if failed else None
    mm = [1000 * max(p[i].carriage_error_m for p in pairs) for i in (0, 1)]
    missed = [sum(p[i].flights_missed for p in pairs) for i in (0, 1)]
    return (f"float32 ({engine}, against {base} float64 at the same settings, {len(pairs)}): the carriage "
            f"strays up to {mm[0]:.3g} mm from its nominal path (float64: {mm[1]:.3g} mm); flights missed "
            f"{missed[0]} (float64: {missed[1]}); worst NRMSE float32 less float64: at most "
            f"{100 * max(a.error - b.error for a, b in pairs):+.3g} percentage points"
            + (f"; {failed} float32 runs failed." if failed else "."))


def findings(found: list[Setting], speed: list[dict], skipped: dict) -> list[str]:
    """The headline findings, each a sentence of the computed numbers."""
    out = [f"{e} {p}: the largest timestep within {pct(TARGET)}: "
           + _timesteps_for_target([s for s in found if (s.engine, s.precision) == (e, p)])
           for e, p in dict.fromkeys((s.engine, s.precision) for s in found)]
    out += [t for e in dict.fromkeys(s.engine for s in found if s.precision == "float32")
            if (t := _float32(found, e))]
    c = {r["batch"]: r["world_steps_per_s"] for r in speed if r["engine"] == "mujoco"}
    out += [f"{r['engine']} {r['precision']}, batch of {r['batch']}: {r['world_steps_per_s']:.3g} "
            f"world-steps per s, {r['world_steps_per_s'] / c[r['batch']]:.3g}x MuJoCo C's "
            f"({c[r['batch']]:.3g}) on {r['device']}."
            for r in speed if r["engine"] != "mujoco" and r["batch"] in c]
    return out + [f"{name}: skipped, {why}." for name, why in skipped.items()]


def run(out: Path, *, quick: bool = False, engines: str | None = None, progress: bool = True,
        **options) -> Path:
    """Run the study's tasks (``options``: executor.run_tasks') and throughput batches (with ``quick``
    at each engine's default precision only: MJX compiles per batch) into ``out``, new or an empty
    folder (the run cache makes a rerun cheap), and write its report; report.md's path."""
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise QcError(f"--out {str(out)!r} exists and is not an empty folder: give a new one")
    check_out_dir(out / "report")
    chosen, skipped = load(quick, engines)
    load_average = os.getloadavg()[0]
    rows = executor.run_tasks(tasks(quick, chosen), progress=progress, label="study engines", **options)
    speed = throughput([c for c in chosen if not quick or c[1] == registry.ENGINES[c[0]].precisions[0]],
                       BATCHES[quick])
    return write_report(out, Measured(tuple(rows.results), tuple(speed), skipped, quick, load_average))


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
    ax.axhline(TARGET, color="k", lw=0.6, ls=":")
    ax.set(xlabel=f"{engine}: engine time per simulated second [s/s]", ylabel="worst displacement NRMSE")
    ax.legend(fontsize=8)
    return fig


def write_report(out: Path, measured: Measured) -> Path:
    """DIR/report/ of ``measured``; the path of its report.md."""
    rows, speed = list(measured.rows), list(measured.throughput)
    found = settings_of(rows)
    with Report(out / "report", "Study: the engines under test against the exact reference") as rep:
        rep.text(f"{'Quick version (reduced grid). ' if measured.quick else ''}{len(rows)} runs of the "
                 f"{VEHICLE.upper()}: {len(found)} settings (engine x precision x integrator x timestep) on "
                 f"{', '.join(CASES[measured.quick])}, each graded by the runner against the exact contact "
                 f"reference. Error: the worst displacement NRMSE over the cases; cost: engine seconds per "
                 f"simulated second (mean over the cases, compilation excluded) on this machine, load "
                 f"average {measured.load_average:.2f} at the start; carriage error: the largest distance "
                 f"from its nominal path.")
        said = findings(found, speed, measured.skipped)
        rep.text("## Findings\n\n" + "\n".join(f"- {f}" for f in said))
        for engine, front in fronts(found).items():
            mine = [s for s in found if s.engine == engine]
            rep.text(f"## {engine}")
            rep.table(SETTING_COLUMNS, [[s.precision, s.integrator, f"{1000 * s.timestep:g}", pct(s.error),
                                         s.flights_missed, _ms(s.lift_off_error_s), _ms(s.landing_error_s),
                                         _ms(s.carriage_error_m), s.cost, "yes" if s in front else ""]
                                        for s in mine])
            rep.figure(f"front_{engine}", _front_figure(engine, mine, front),
                       caption=f"{engine}: error against cost, {len(mine)} settings",
                       data={"labels": [s.label() for s in front], "cost": [s.cost for s in front],
                             "error": [s.error for s in front]})
        rep.text(f"## Batch throughput\n\n{THROUGHPUT_STEPS} Euler steps of {1000 * THROUGHPUT_DT:g} ms on "
                 "the pothole road, one Engine.run_batch call per batch of identical worlds.")
        rep.table(["engine", "precision", "device", "batch", "wall [s]", "world-steps per s"],
                  [[r[k] for k in ("engine", "precision", "device", "batch", "wall_s", "world_steps_per_s")]
                   for r in speed])
        failed = [r for r in rows if r["status"] != "ok"]
        if failed:
            rep.table(["failed run", "error"], [[f"{r['engine']} {r['precision']} {r['integrator']} "
                                                 f"{1000 * r['timestep_s']:g} ms {r['case']}", r["error"]]
                                                for r in failed])
        for key, value in (("rows", rows), ("throughput", speed), ("skipped", measured.skipped),
                           ("settings", found), ("findings", said)):
            rep.data(key, value)
    return out / "report" / "report.md"
