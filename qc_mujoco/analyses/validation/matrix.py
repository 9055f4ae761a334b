"""The matrix as tasks on the one executor (qc_mujoco.pipeline.executor: cached, resumable):
one per convergence ladder, per row of pothole cells and per other part, each returning a
config.Logged so that the no-warnings check sees every run, cached or not; :func:`reduce`
grades them into one :class:`Validation`; :func:`to_dict` gives it as JSON-ready data
(``validate --json`` and data.json) under its published keys, through the one serialiser."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from qc_mujoco.fileio.jsonable import fields_json, to_json
from qc_mujoco.grading.flights import MIN_FLIGHT_S
from qc_mujoco.pipeline import runner
from qc_mujoco.pipeline.executor import Task, run_tasks
from qc_mujoco.sim.linearise import FD_EPS, METHOD_FD, METHOD_STEPS
from qc_mujoco.analyses.validation import grading
from qc_mujoco.analyses.validation.agreement import (CELL_ARRAYS, AgreementMap, AgreementSummary, StopCell,
                                                     agreement_summary, assemble_map, cell_work, map_jobs,
                                                     measure, run_graded, stop_cells, stops_work)
from qc_mujoco.analyses.validation.config import INTEGRATORS, QUICK, Config, Logged, RunLog
from qc_mujoco.analyses.validation.convergence import (ROUNDOFF_FLOOR, ContactConvergence, Convergence,
                                                       contact_convergence, contact_work, convergence_errors,
                                                       convergence_points, fit_convergence, point_work)
from qc_mujoco.analyses.validation.linear import (FrequencyCheck, ModeTable, frequency_response,
                                                  frequency_work, mode_table, modes_work)
from qc_mujoco.analyses.validation.sanity import Sanity, sanity, sanity_work

# Seconds of one core per progress unit (config.py), for the executor's cost estimates:
# measured, the quick matrix's 9.2e6 units took 52 s of one core.
UNIT_S = 5.6e-6
# Each part's seconds taken per second estimated, relative to the convergence ladders' (the full
# matrix on 2 workers at load ~3, from Dask's task stream: the chirp ladders 14-18 s, contact
# convergence 14 s estimated at 46, the frequency response 3.6 s at 1.1, a pothole row 1.2-4.6 s
# at 3.9). The executor starts the costliest task first: estimated unscaled, the frequency response
# and the road-step ladders started last and one worker waited alone for them (3.9 s).
PART_COST = {"convergence": 1.0, "modes": 0.4, "frequency_response": 1.7, "agreement_map": 0.36, "stops": 0.66,
             "contact_convergence": 0.16, "sanity": 0.34}
PARTS = ("convergence", "modes", "frequency_response", "agreement_map", "stops", "contact_convergence", "sanity")


@dataclass(frozen=True)
class Validation:
    """Everything ``qc-mujoco validate`` measured: the parts' results, runs made,
    warned_runs (label -> {warning: count}), the checks in report order, wall_time_s [s],
    timings_s (part -> s) and provenance (runner.provenance)."""

    config: Config
    convergence: Convergence
    modes: ModeTable
    frequency: FrequencyCheck
    agreement: AgreementMap
    contact: ContactConvergence
    sanity: Sanity
    runs: int
    warned_runs: dict
    checks: tuple
    wall_time_s: float
    timings_s: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def failed(self) -> list[str]:
        return [c.name for c in self.checks if not c.passed]


def _task(part: str, args: tuple, label: str, units: int) -> Task:
    return Task(f"{__name__}:part_task", (part, *args), label, units * UNIT_S * PART_COST[part])


def tasks(config: Config) -> list[Task]:
    """The matrix's tasks, in report order; each one's args begin with its part's name."""
    out = [_task("convergence", (v, s, dts, d), f"convergence {v} {s}", point_work(s, dts, d))
           for v, s, dts, d in convergence_points(config)]
    out.append(_task("modes", (config,), "modes", modes_work(config)))
    out.append(_task("frequency_response", (config,), "frequency response", frequency_work(config)))
    jobs, row = map_jobs(config), len(config.map_speeds)  # one task per row of speeds
    rows = [(v, length, d) for v in config.vehicles for length in config.map_lengths for d in config.map_depths]
    for k, (v, length, d) in enumerate(rows):
        chunk = tuple(jobs[k * row:(k + 1) * row])
        out.append(_task("agreement_map", (chunk,), f"pothole {v} depth={d:g} m length={length:g} m",
                         sum(cell_work(j.scenario) for j in chunk)))
    out.append(_task("stops", (config,), "stop cells", stops_work(config)))
    out.append(_task("contact_convergence", (config,), "contact convergence", contact_work(config)))
    out.append(_task("sanity", (config,), "sanity", sanity_work(config)))
    return out


_PARTS = {"convergence": convergence_errors, "modes": lambda config, log: mode_table(config),
          "frequency_response": frequency_response, "stops": stop_cells, "sanity": sanity,
          "agreement_map": lambda jobs, log: tuple(run_graded(list(jobs), measure, log)),
          "contact_convergence": contact_convergence}


def part_task(part: str, *args) -> Logged:
    """Every task: ``part`` of ``args``, with its share of the RunLog."""
    log = RunLog()
    value = _PARTS[part](*args, log=log)
    return Logged(value, log.count, dict(log.warned))


def reduce(config: Config, task_list: list, values: list, seconds: list, wall_time_s: float) -> Validation:
    """The graded Validation of the tasks' Logged ``values`` and ``seconds`` [s], in :func:`tasks`' order."""
    log = RunLog()
    by_part: dict = {p: [] for p in PARTS}
    timings = {p: 0.0 for p in PARTS}
    for task, value, took in zip(task_list, values, seconds):  # each task's runs and warnings, in order
        log.count += value.runs
        log.warned.update(value.warned)
        by_part[task.args[0]].append(value.value)
        timings[task.args[0]] += took
    conv = fit_convergence(config, by_part["convergence"])
    modes, freq = by_part["modes"][0], by_part["frequency_response"][0]
    cells = [cell for chunk in by_part["agreement_map"] for cell in chunk]
    amap = assemble_map(config, cells, by_part["stops"][0])
    timings["agreement_map"] += timings.pop("stops")
    contact, sane = by_part["contact_convergence"][0], by_part["sanity"][0]
    checks = (grading.grade_convergence(config, conv) + grading.grade_modes(config, modes)
              + [grading.grade_bode(config, freq)] + grading.grade_agreement(config, amap)
              + grading.grade_contact(config, contact) + grading.grade_sanity(config, sane)
              + [grading.grade_warnings(log)])
    return Validation(config, conv, modes, freq, amap, contact, sane, log.count, dict(log.warned), tuple(checks),
                      wall_time_s, timings, runner.provenance(config.vehicles[0]))


def run_matrix(config: Config = QUICK, *, progress=False, scheduler: str | None = None,
               workers: int | None = None, cache=False) -> Validation:
    """Run the matrix's tasks on the executor (by default no cache) and grade them.
    ``progress``: True a bar, False none, or a callable told ``(label, cost_s)`` per task."""
    start = time.perf_counter()
    task_list = tasks(config)
    outcome = run_tasks(task_list, scheduler=scheduler, workers=workers, cache=cache, progress=progress,
                        label=f"validate ({config.name})")
    return reduce(config, task_list, list(outcome.results), list(outcome.seconds), time.perf_counter() - start)


@dataclass(frozen=True)
class Methods:
    """How each part measures, in words (the report and the JSON's 'method')."""

    convergence_error: str
    order_fit: str
    modes: str
    frequency_response: str


def methods(result: Validation) -> Methods:
    smallest = float(np.fmin.reduce(np.concatenate([c.errors for c in result.convergence.cases]), initial=np.nan))
    return Methods(
        convergence_error="largest |engine - reference| over seat, body and wheel displacement, each over its "
                          "reference peak; kinematic road, zero-order hold on both sides",
        order_fit=f"least-squares slope of log10(error) on log10(timestep) over the points with error > "
                  f"{ROUNDOFF_FLOOR:g} (the round-off threshold; the smallest error measured here is "
                  f"{smallest:.2g}); 'order' is the lowest over the cases, 'order_max' the highest",
        modes=f"{METHOD_FD} (centred, eps {np.format_float_scientific(FD_EPS, trim='-', exp_digits=1)}) at the static "
              f"equilibrium of the kinematic model, carriage x rows/columns dropped, eigenvalues log(eig(A)) / "
              f"timestep, matched to linear_ref.modes by label; integrators it refuses are linearised by centred "
              f"{METHOD_STEPS} and not graded",
        frequency_response="H = Pxy / Pxx (scipy.signal.csd / welch), coherence by scipy.signal.coherence, "
                           "one multisine period per segment, first period discarded")


def convergence_dict(conv: Convergence) -> dict:
    """Per integrator: lowest and highest order, timesteps, worst error, and each case."""
    return {o.integrator: {"order": o.lowest, "order_max": o.highest, "timesteps_s": conv.timesteps,
                           "error": o.worst_error, "cases": {
                               f"{c.vehicle}/{c.scenario}": {"order": c.fit.order, "error": c.errors,
                                                             "fitted": c.fit.used}
                               for c in conv.cases if c.integrator == o.integrator}}
            for o in conv.orders}


def modes_dict(modes: ModeTable) -> dict:
    """Per integrator: method, whether graded, and every linearisation by timestep and car."""
    out = {}
    for integ in INTEGRATORS:
        rows = [r for r in modes.rows if r.integrator == integ]
        entry = {"method": rows[0].method if rows else "", "graded": integ not in modes.excluded,
                 "by_timestep": {}}
        if integ in modes.excluded:
            entry["excluded_from_mjd_transitionFD"] = modes.excluded[integ]
        for r in rows:
            entry["by_timestep"].setdefault(f"{r.timestep:g}", {})[r.vehicle] = {
                "labels": r.labels, "mujoco_freqs_hz": r.freqs_hz, "reference_freqs_hz": r.reference_freqs_hz,
                "freq_rel_error": r.freq_rel_error, "mujoco_damping_ratios": r.damping,
                "reference_damping_ratios": r.reference_damping, "damping_rel_error": r.damping_rel_error}
        out[integ] = entry
    return out


def frequency_dict(freq: FrequencyCheck) -> dict:
    per = {v: {tr.output: tr.max_error_db for tr in freq.transfers if tr.vehicle == v} for v in freq.vehicles}
    return {"max_error_db": freq.max_error_db,
            "at": {"vehicle": freq.max_error_vehicle, "output": freq.max_error_output,
                   "freq_hz": freq.max_error_freq_hz},
            "zero_order_hold_db_at_band_edge": freq.hold_db[-1],
            "band_hz": freq.band_hz, "coherence_threshold": freq.coherence_min,
            "min_coherence": min(float(np.min(tr.coherence)) for tr in freq.transfers),
            "max_error_db_by_output": per, "integrator": freq.integrator, "timestep_s": freq.timestep,
            "excitation": {"kind": "random-phase multisine on the kinematic road", "lines": freq.lines,
                           "period_s": freq.period_s, "periods_analysed": freq.periods,
                           "window": "rectangular, one period per segment"}}


def bode_dict(freq: FrequencyCheck) -> dict:
    """The frequency-response figure's curves per car and output ([dB], unwrapped [deg])."""
    out = {"freqs_hz": freq.freqs_hz}
    for tr in freq.transfers:
        out.setdefault(tr.vehicle, {})[tr.output] = {
            "engine_magnitude_db": 20 * np.log10(np.abs(tr.estimate)),
            "engine_phase_deg": np.degrees(np.unwrap(np.angle(tr.estimate))),
            "analytic_magnitude_db": 20 * np.log10(np.abs(tr.reference)),
            "analytic_phase_deg": np.degrees(np.unwrap(np.angle(tr.reference))),
            "coherence": tr.coherence, "error_db": tr.error_db}
    return out


# CellRun fields published under another key (None: not published).
RUN_KEYS = {"reference_lift_off": "reference_predicts_lift_off",
            "linear_min_tyre_force_n": "reference_min_tyre_force_n", "flight_time_tolerance_s": None}
SUMMARY_KEYS = ("cells", "engine_lift_off", "reference_predicts_lift_off", "lift_off_agree", "engine_only",
                "reference_only", "linear_regime", "linear_regime_above_tolerance", "diverged", "worst_linear_cell",
                "max_integration_nrmse", "passed", "failed", "all_pass", "missed_flights", "cells_missing_a_flight",
                "spurious_flights", "worst_cell")


def summary_dict(s: AgreementSummary) -> dict:
    worst, linear = s.worst_cell, s.worst_linear_model_cell
    return {**{key: getattr(s, key) for key in SUMMARY_KEYS}, "max_nrmse": None if worst is None else worst.nrmse,
            "max_lift_off_time_error_s": s.max_lift_off_time_error_s,
            "max_landing_time_error_s": s.max_landing_time_error_s,
            "linear_model_nrmse": {"max": None if linear is None else linear.nrmse, "worst_cell": linear,
                                   "invalid_cells": s.linear_model_invalid}}


def stops_dict(cell: StopCell) -> dict:
    out = {"vehicle": cell.vehicle, **fields_json(cell.case), "engaged": cell.engaged,
           "reference_engagements": dict(cell.reference_engagements),
           "reference_max_travel_past_clearance_m": dict(cell.reference_max_travel_m),
           "engine_max_travel_past_clearance_m": dict(cell.engine_max_travel_m)}
    return {**out, **(fields_json(cell.run, RUN_KEYS) if cell.run is not None else {"verdict": "diverged"})}


def agreement_dict(amap: AgreementMap) -> dict:
    """The map's axes, settings, counts, every cell and the stops cells."""
    cells = [{"vehicle": amap.vehicles[i[0]], "length_m": amap.lengths_m[i[1]],
              "depth_m": amap.depths_m[i[2]], "speed_m_s": amap.speeds_m_s[i[3]],
              **{RUN_KEYS.get(n, n): getattr(amap, n)[i] for n in CELL_ARRAYS}}
             for i in np.ndindex(amap.nrmse.shape)]
    return {"speeds_m_s": amap.speeds_m_s, "depths_m": amap.depths_m, "lengths_m": amap.lengths_m,
            "vehicles": amap.vehicles, "tolerance_nrmse": amap.tolerance, "integrator": amap.integrator,
            "timestep_s": list(amap.timestep_range), "reference_model": "contact",
            "flight_time_tolerance_s": amap.flight_time_tolerance_s, "min_flight_s": MIN_FLIGHT_S,
            "summary": summary_dict(agreement_summary(amap)), "cells": cells,
            "stops": [stops_dict(s) for s in amap.stops]}


def contact_dict(contact: ContactConvergence) -> dict:
    return {f"{s.vehicle}/{s.case.name}": {
        "vehicle": s.vehicle, "case": s.case.name, "scenario": s.case.scenario,
        "options": dict(s.case.options), "integrator": s.integrator, "timesteps": s.timesteps,
        "nrmse": s.nrmse, "worst_channel": s.worst_channel, "order": s.fit.order, "fitted": s.fit.used,
        "largest_timestep_for": {f"{level:g}": dt for level, dt in s.largest_timestep_for},
        "reference_flights": s.reference_flights, "missed_flights": s.missed_flights,
        "min_flight_s": MIN_FLIGHT_S}
        for s in contact.series}


def sanity_dict(sane: Sanity) -> dict:
    return {"static_drift_m": {f"{d.vehicle} {d.road} {d.integrator}": d.drift_m for d in sane.static_drift},
            "tyre_deflection_m": {d.vehicle: {"measured": d.measured_m, "expected": d.expected_m,
                                              "rel_error": d.rel_error} for d in sane.tyre_deflection},
            "deterministic": sane.deterministic}


def to_dict(result: Validation) -> dict:
    """The whole validation as JSON-ready data."""
    r = result
    return to_json({
        "config": r.config.name, "passed": r.passed, "failed": r.failed, "checks": r.checks,
        "convergence": convergence_dict(r.convergence), "modes": modes_dict(r.modes),
        "frequency_response": frequency_dict(r.frequency), "agreement_map": agreement_dict(r.agreement),
        "contact_convergence": contact_dict(r.contact), "sanity": sanity_dict(r.sanity), "runs": r.runs,
        "warned_runs": r.warned_runs, "method": methods(r),
        "timing_s": {"total": r.wall_time_s, **r.timings_s}, "provenance": r.provenance})
