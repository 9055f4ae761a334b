"""Running a sweep: the spec's runs not stored yet, as one batch on the one executor, each
chunk's rows written as one part as it arrives (so a restarted sweep runs exactly the runs not
stored). A run's cache entry is keyed by its run_id, for any sweep or study; failures are not.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from qc_mujoco.pipeline.executor import Task, run_tasks
from qc_mujoco.analyses.sweep.points import RunConfig, expand
from qc_mujoco.analyses.sweep.rows import STATUS_FAILED, STATUS_OK
from qc_mujoco.analyses.sweep.spec import SweepSpec
from qc_mujoco.analyses.sweep.store import ResultStore

__all__ = ["SweepOutcome", "check", "run_sweep", "run_sweeps", "SECONDS_PER_STEP"]

DEFAULT_RETRIES = 3  # a task that raises (not a run: runs catch their own errors) is tried this many more times
RUN_CHUNK = "qc_mujoco.analyses.sweep.execute:run_chunk"
# A run's estimated cost per MuJoCo step [s], grading included: a 2 s pothole run (8,000
# steps at 0.25 ms) measured 22 ms to prepare, 222 ms of rollout and 34 ms of grading.
SECONDS_PER_STEP = 35e-6


@dataclass(frozen=True)
class SweepOutcome:
    """What a sweep did: of ``total`` runs, ``skipped`` found stored, ``ran`` stored now
    (``failed`` of them as failed, ``cached`` read from the run cache), ``retried`` failed
    runs removed to run again; ``wall_time_s`` from the first task to the last part (of all
    sweeps run together), ``chunk_size`` runs per task at most, ``where`` Outcome.where."""

    out: Path
    total: int
    skipped: int
    ran: int
    failed: int
    retried: int
    wall_time_s: float
    chunk_size: int
    cached: int = 0
    where: str = ""


def check(spec: SweepSpec, out, *, create: bool = True, progress: bool = False) -> tuple[RunConfig, ...]:
    """Every run of ``spec`` expanded and checked, and ``out`` checked (with ``create``, bound
    to the spec): what a sweep does before any cluster starts. QcError on a problem."""
    configs = expand(spec, progress=progress)
    store = ResultStore(out)
    if create:
        store.bind(spec.source)
    else:
        store.check(spec.source)
    return configs


def run_sweep(spec: SweepSpec, out, *, configs=None, **options) -> SweepOutcome:
    """Run every run of ``spec`` not yet stored in ``out``; ``configs``: as check() gave them;
    ``options``: run_sweeps'."""
    return run_sweeps([(spec, out, configs)], **options)[0]


def run_sweeps(sweeps, *, client=None, scheduler: str | None = None, workers: int | None = None, cache=False,
               chunk_size: int | None = None, retry_failed: bool = False, retries: int = DEFAULT_RETRIES,
               progress: bool = True, on_part=None) -> list[SweepOutcome]:
    """Run several (spec, out) pairs, or (spec, out, configs) triples, as one batch, so that
    the workers stay busy across them. A folder is bound to its spec when its first part is
    written; an unreadable part is set aside and its runs run again. ``client``,
    ``scheduler``, ``workers``, ``cache``, ``chunk_size``, ``retries``: run_tasks';
    ``retry_failed``: run the failed runs again; ``on_part(path, runs done)`` after each part."""
    plans = []
    for spec, out, *given in sweeps:
        configs = check(spec, out, create=False) if not given or given[0] is None else given[0]
        store = ResultStore(out)
        store.set_aside()
        retried = store.drop_failed() if retry_failed else 0
        stored = store.stored()
        plans.append(_Plan(Path(out), spec.source, store, configs, [c for c in configs if c.run_id not in stored],
                           retried))
    todo = [(plan, c) for plan in plans for c in plan.todo]
    tasks = [Task(RUN_CHUNK, (c,), f"run {c.index}", c.nstep * SECONDS_PER_STEP, ident=(c.run_id,))
             for _, c in todo]
    done = [0]

    def write_parts(indices: list, records: list, cached: bool) -> None:
        rows: dict = {}
        for i, record in zip(indices, records):
            plan, config = todo[i]
            rows.setdefault(id(plan), (plan, []))[1].append(record.to_row(config))
        for plan, part in rows.values():
            if not plan.bound:  # the folder is written once there is a result for it (not if a cluster fails)
                plan.store.bind(plan.source)
                plan.bound = True
            path = plan.store.write_part(part)
            plan.done += len(part)
            plan.cached += len(part) if cached else 0
            plan.failed += sum(r["status"] == STATUS_FAILED for r in part)
            done[0] += len(part)
            if on_part is not None:
                on_part(path, done[0])

    start = time.perf_counter()
    outcome = run_tasks(tasks, client=client, scheduler=scheduler, workers=workers, cache=cache, progress=progress,
                        label="sweep", batch=True, chunk_size=chunk_size, retries=retries,
                        keep=lambda r: r.status == STATUS_OK, on_done=write_parts)
    wall = time.perf_counter() - start
    return [SweepOutcome(out=p.out, total=len(p.configs), skipped=len(p.configs) - len(p.todo), ran=p.done,
                         failed=p.failed, retried=p.retried, wall_time_s=wall, chunk_size=outcome.chunk_size,
                         cached=p.cached, where=outcome.where) for p in plans]


@dataclass
class _Plan:
    """One sweep's share of run_sweeps (mutable: counters grow as parts are written)."""

    out: Path
    source: str
    store: ResultStore
    configs: tuple
    todo: list
    retried: int
    done: int = 0
    failed: int = 0
    cached: int = 0
    bound: bool = False
