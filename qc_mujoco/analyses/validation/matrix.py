"""The matrix as tasks on the one executor (qc_mujoco.pipeline.executor: cached, resumable):
one per convergence batch, per row of pothole cells and per other part, each returning a
runs.Logged so that the no-warnings check sees every run, cached or not; :func:`reduce`
grades them into one :class:`Validation`."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from qc_mujoco.pipeline import runner
from qc_mujoco.pipeline.executor import Task, run_tasks
from qc_mujoco.analyses.validation import grading
from qc_mujoco.analyses.validation.agreement import (AgreementMap, assemble_map, cell_work, map_jobs, measure,
                                                     run_graded, stop_cells, stops_work)
from qc_mujoco.analyses.validation.config import QUICK, Config
from qc_mujoco.analyses.validation.convergence import (ContactConvergence, Convergence, contact_convergence,
                                                       contact_work, convergence_errors, convergence_points,
                                                       fit_convergence, point_work)
from qc_mujoco.analyses.validation.linear import (FrequencyCheck, ModeTable, frequency_response,
                                                  frequency_work, mode_table, modes_work)
from qc_mujoco.analyses.validation.runs import Logged, RunLog
from qc_mujoco.analyses.validation.sanity import Sanity, sanity, sanity_work

# Seconds of one core per progress unit (runs.py), for the executor's cost estimates:
# measured, the quick matrix's 9.2e6 units took 52 s of one core.
UNIT_S = 5.6e-6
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
    return Task(f"{__name__}:part_task", (part, *args), label, units * UNIT_S)


def tasks(config: Config) -> list[Task]:
    """The matrix's tasks, in report order; each one's args begin with its part's name."""
    out = [_task("convergence", (v, s, dt), f"convergence {v} {s} {dt * 1e3:g} ms",
                 point_work(s, dt)) for v, s, dt in convergence_points(config)]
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
    return Logged.of(_PARTS[part](*args, log=log), log)


def reduce(config: Config, task_list: list, values: list, seconds: list, wall_time_s: float) -> Validation:
    """The graded Validation of the tasks' Logged ``values`` and ``seconds`` [s], in :func:`tasks`' order."""
    log = RunLog()
    by_part: dict = {p: [] for p in PARTS}
    timings = {p: 0.0 for p in PARTS}
    for task, value, took in zip(task_list, values, seconds):
        by_part[task.args[0]].append(value.into(log))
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
