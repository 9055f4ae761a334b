"""``qc-mujoco study settings``: which MuJoCo settings can be trusted, at what cost. Each sweep runs
one road with both cars over the engine axes (integrator, timestep, tread contact, terrain
geometry), every run graded against the exact reference. A *setting* is one combination of those
axes (its error and cost: :class:`Setting`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.fileio.formatting import MISSING, fmt, milliseconds, quantity
from qc_mujoco.fileio.report import Report
from qc_mujoco.analyses.studies import common
from qc_mujoco.analyses.studies.common import pct
from qc_mujoco.analyses.sweep import analysis, points, settings
from qc_mujoco.sim.model import TESTBED

__all__ = ["Setting", "load", "run", "settings_of", "cheapest", "write_report"]

FILES = {False: "settings.toml", True: "settings_quick.toml"}
ISO_TARGET_RATIO = 3.0  # the target: an ISO road at most 3x the pothole per simulated second
ISO_TARGET_NRMSE = 0.005  # ... at 0.5% NRMSE


@dataclass(frozen=True)
class Setting:
    """One combination of engine axes, values ((axis, value), ...), over the cars of a sweep: error,
    the worst displacement NRMSE (inf if a run failed); cost, the MuJoCo time per simulated second
    (mean) [s/s]; runs (one per car) and how many failed."""

    values: tuple
    error: float
    cost: float
    runs: int
    failed: int

    def label(self) -> str:
        return ", ".join(f"{k}={v}" for k, v in self.values)


def load(quick: bool) -> tuple[dict, dict]:
    """(study file dict, {sweep name: SweepSpec})."""
    data = common.load_study_file(FILES[quick])
    return data, {e["name"]: common.sweep_spec({"description": f"study settings: {e['name']}",
                                                **{k: e[k] for k in ("scenario", "grid", "fixed") if k in e}},
                                               origin=f"{FILES[quick]}: {e['name']}") for e in data["sweeps"]}


def run(out: Path, *, quick: bool = False, progress: bool = True, **options) -> Path:
    """Run the study's sweeps (``options``: driver.run_sweeps') and write its report; its path."""
    data, specs = load(quick)
    common.run_sweeps(specs, out, progress=progress, **options)
    return write_report(out, data, specs, quick=quick)


def settings_of(spec, table) -> list[Setting]:
    """The settings of one sweep (engine axes: every axis but vehicle), cheapest first."""
    axes = [a for a in spec.axes if a != "vehicle"]
    groups: dict = {}
    for row in table.to_pylist():
        groups.setdefault(tuple((a, row[a]) for a in axes), []).append(row)
    out = []
    for values, rows in groups.items():
        ok = [r for r in rows if r["status"] == "ok"]
        failed = len(rows) - len(ok)
        error = max((r["worst_displacement_nrmse"] for r in ok), default=math.inf) if not failed else math.inf
        cost = float(np.mean([r["engine_wall_time_s"] / r["duration_s"] for r in ok])) if ok else math.inf
        out.append(Setting(values, float(error), cost, len(rows), failed))
    return sorted(out, key=lambda s: s.cost)


def cheapest(found: list[Setting], threshold: float) -> Setting | None:
    """The lowest-cost setting whose error is at most ``threshold``, or None."""
    return min((s for s in found if s.error <= threshold), key=lambda s: s.cost, default=None)


def scenario_setting(spec) -> tuple[str, float]:
    """The default (integrator, timestep [s]) of ``spec``'s scenario with its fixed options."""
    sc = points.resolve(points.expand(spec)[0])[1]
    return sc.integrator, sc.timestep


def _is_testbed_default(s: Setting, setting: tuple[str, float], **more) -> bool:
    """The scenario's own (integrator, timestep) ``setting``, the testbed's contact, and ``more``
    (axis=value); an axis not swept has its default."""
    wanted = {"integrator": setting[0], "timestep": setting[1], "solref": TESTBED, "solimp": TESTBED, **more}
    return all(dict(s.values).get(axis, value) == value for axis, value in wanted.items())


def _pareto(rep, plt, name: str, found: list[Setting], thresholds) -> None:
    err, cost = np.array([s.error for s in found]), np.array([s.cost for s in found])
    front, ok = analysis.pareto_front(cost, err), np.isfinite(err)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog(cost[ok], err[ok], "o", alpha=0.5, ms=4, label="settings")
    ax.loglog(cost[front], err[front], "-o", color="#d62728", ms=5, label="Pareto front")
    for t in thresholds:
        ax.axhline(t, color="k", lw=0.6, ls=":")
    ax.set(xlabel="MuJoCo time per simulated second [s/s]", ylabel="worst displacement NRMSE")
    ax.legend(fontsize=8)
    failed = f" ({int(np.sum(~ok))} with a failed run, not drawn)" if not ok.all() else ""
    rep.figure(f"pareto_{name}", fig, caption=f"{name}: error against cost, {len(found)} settings{failed}",
               data={"labels": [found[i].label() for i in front], "cost": cost[front], "error": err[front]})
    rep.table(["on the Pareto front", "cost [s/s]", "error"],
              [[found[i].label(), float(cost[i]), pct(err[i])] for i in front])


def write_report(out: Path, data: dict, specs: dict, *, quick: bool) -> Path:
    import matplotlib.pyplot as plt

    thresholds = [float(t) for t in data["thresholds"]]
    found = {name: settings_of(*common.read_sweep(out, name)) for name in specs}
    with Report(out / "report", "Study: which MuJoCo settings can be trusted, at what cost") as rep:
        rep.text(f"{data['description']}. {'Quick version (reduced grid). ' if quick else ''}"
                 f"{sum(s.runs for f in found.values() for s in f)} MuJoCo runs in {len(found)} sweeps, "
                 "every one graded against the exact reference (sweep folders under "
                 f"`{common.SWEEPS_DIR}/`). A setting's error is the worst displacement NRMSE over the cars; "
                 "its cost the MuJoCo time per simulated second (mean over the cars) measured on this "
                 "machine.")
        base_setting = scenario_setting(specs[data["baseline"]])
        base = next((s for s in found[data["baseline"]] if _is_testbed_default(s, base_setting)), None)
        if base is None:
            rep.text(f"The baseline's default setting ({base_setting[0]} at "
                     f"{milliseconds(base_setting[1], 'g')}) is not on its grid: no comparison with the "
                     "defaults below.")
        for name, settings_found in found.items():
            rep.text(f"## {name}")
            best = [(t, cheapest(settings_found, t)) for t in thresholds]
            rep.table(["NRMSE at most", "cheapest setting", "cost [s per simulated s]", "its error"],
                      [[pct(t), b.label(), b.cost, pct(b.error)] if b else
                       [pct(t), "none of the grid", math.nan, "-"] for t, b in best])
            _pareto(rep, plt, name, settings_found, thresholds)
        _iso_text(rep, found, base, specs)
        _contact_text(rep, out, data, base_setting)
    return out / "report" / "report.md"


def _iso_text(rep, found: dict, base: Setting | None, specs: dict) -> None:
    iso = [name for name in found if name.startswith("iso")]
    if not iso or base is None:
        return
    best = cheapest(found[iso[0]], ISO_TARGET_NRMSE)
    rep.text("## The ISO road's cost against the pothole's")
    if best is None:
        rep.text(f"No setting of the grid meets {pct(ISO_TARGET_NRMSE)} on the ISO road.")
        return
    ratio = best.cost / base.cost
    integrator, dt = scenario_setting(specs[iso[0]])
    default = next((s for s in found[iso[0]] if _is_testbed_default(
        s, (integrator, dt), terrain_dx=0.02, representation="heightfield")), None)
    text = (f"Pothole at the testbed's defaults ({base.label() or 'its defaults'}): "
            f"{quantity(base.cost, 's', '.3g')} per simulated second. Cheapest ISO road setting within "
            f"{pct(ISO_TARGET_NRMSE)}: {best.label()}, {quantity(best.cost, 's', '.3g')}/s, error "
            f"{pct(best.error)}: **{fmt(ratio, '.2f')}x** the pothole (target at most "
            f"{fmt(ISO_TARGET_RATIO, 'g')}x: {'met' if ratio <= ISO_TARGET_RATIO else 'not met'}).")
    if default is not None:
        text += (f" The scenario's own setting (2 cm heightfield, {milliseconds(dt, 'g')}, {integrator}) "
                 f"costs {quantity(default.cost, 's', '.3g')}/s ({fmt(default.cost / base.cost, '.2f')}x the "
                 f"pothole) at {pct(default.error)}.")
    rep.text(text)


def _contact_text(rep, out: Path, data: dict, setting: tuple[str, float]) -> None:
    """The contacts of the baseline sweep at the scenario's integrator and timestep, with their
    static sink."""
    integrator, timestep = setting
    spec, table = common.read_sweep(out, data["baseline"])
    rows = [r for r in table.to_pylist() if r["status"] == "ok"
            and r.get("integrator", integrator) == integrator and r["timestep_s"] == timestep]
    if not rows:
        return
    rep.text(f"## What the contact does (baseline road, {integrator}, {milliseconds(timestep, 'g')})\n\n"
             "Static sink: how far the tread sinks into the road under the car at rest, found here from each "
             "contact's equilibrium.")
    table_rows = []
    for r in rows:
        solref, solimp = r.get("solref", TESTBED), r.get("solimp", TESTBED)
        vehicle = r["vehicle"] if "vehicle" in r else dict(spec.fixed)["vehicle"]
        airborne = r.get("flights_airborne_time_error_s")
        table_rows.append([vehicle, solref, solimp,
                           1000 * _static_sink(vehicle, solref, solimp, timestep),
                           pct(r["worst_displacement_nrmse"]), 1000 * r["contact_airborne_time_s"],
                           MISSING if airborne is None else fmt(1000 * airborne, ".3g"),
                           fmt(r.get("flights_missed_flights_count"), ".0f")])
    rep.table(["car", "solref", "solimp", "static sink [mm]", "worst NRMSE", "engine airborne [ms]",
               "airborne error vs exact [ms]", "flights missed"], table_rows)


def _static_sink(vehicle: str, solref: str, solimp: str, timestep: float) -> float:
    """The tread's static sink [m] under ``vehicle`` at rest with this contact ("testbed" or numbers)."""
    solref, solimp = (None if v == TESTBED else tuple(float(x) for x in v.split()) for v in (solref, solimp))
    engine = settings.EngineSettings(solref=solref, solimp=solimp, timestep=timestep)
    scenario = scenarios.make("pothole", duration=0.01)
    built = settings.prepare(vehicle, scenario, runner.resolve_params(vehicle), engine).built
    return float(-built.qpos_eq[built.joint_qpos("tread_z")])
