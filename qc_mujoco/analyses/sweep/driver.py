"""Running a sweep: the spec's runs less those already stored, in chunks (one Dask task
each), each chunk's rows written as one part the moment it finishes.

Loss-free by construction: a run is stored only inside a complete part, a restarted sweep
runs exactly the runs not stored, and a task whose worker dies is run again elsewhere
(Dask reschedules it; ``retries`` covers a task that raises).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

from qc_mujoco.analyses.sweep.execute import run_chunk
from qc_mujoco.analyses.sweep.points import RunConfig, expand
from qc_mujoco.analyses.sweep.rows import STATUS_FAILED
from qc_mujoco.analyses.sweep.spec import SweepSpec
from qc_mujoco.analyses.sweep.store import ResultStore

__all__ = ["SweepOutcome", "check", "run_sweep", "run_sweeps", "chunks", "default_chunk_size"]

DEFAULT_RETRIES = 3  # a task that raises (not a run: runs catch their own errors) is tried this many more times
MAX_CHUNK = 16  # runs per task at most: a lost task costs little, and progress stays smooth
TASKS_PER_WORKER = 4  # aim for this many tasks per worker, for load balance
# MuJoCo steps per task at most (one run at least): ~1-5 s of work at 10-50 us per step, so
# the ~1 ms a task costs Dask stays negligible while long runs (an ISO road: 50,000 steps)
# go one or two per task and a lost task loses little.
STEPS_PER_TASK = 100_000
# Guided scheduling's divisor (see chunks): the tail's tasks shrink as the work left does.
# With 2 workers and whole-size tasks, the one that finished first waited about half a
# task at the end: bench_sweep (200 runs, 2 workers) measured 5-7% overhead per run with
# 13 tasks of 16, 3% with the guided tail (24 tasks).
GUIDED = 2


@dataclass(frozen=True)
class SweepOutcome:
    """What a sweep did.

    Attributes:
      out: the sweep folder.
      total: runs in the spec.
      skipped: runs found stored and not run again.
      ran: runs run now.
      failed: of those, how many stored as failed.
      retried: failed runs removed to be run again (--retry-failed).
      wall_time_s: seconds from the first task submitted to the last part written (of all
        the sweeps run together, for run_sweeps).
      chunk_size: runs per task at most (the default's last tasks are smaller: see chunks).
    """

    out: Path
    total: int
    skipped: int
    ran: int
    failed: int
    retried: int
    wall_time_s: float
    chunk_size: int


def default_chunk_size(n_runs: int, n_workers: int) -> int:
    """Runs per task: about TASKS_PER_WORKER tasks per worker, at most MAX_CHUNK runs."""
    return max(1, min(MAX_CHUNK, math.ceil(n_runs / max(1, n_workers * TASKS_PER_WORKER))))


def chunks(configs, size: int, *, max_steps: float = STEPS_PER_TASK, workers: int | None = None,
           queued_after: int = 0) -> list[tuple[RunConfig, ...]]:
    """``configs`` cut into consecutive tuples of at most ``size`` runs and ``max_steps``
    MuJoCo steps (RunConfig.nstep; a longer run goes alone).

    With ``workers``, the tail is cut finer (guided scheduling): a task holds at most
    1/(GUIDED x workers) of the steps not yet handed out, ``queued_after`` steps of other
    sweeps submitted after these included, so the last tasks are short and the workers run
    out of work together instead of one idling through the other's last full task. Dask
    hands out queued tasks in the order submitted."""
    remaining = sum(c.nstep for c in configs) + queued_after

    def limit() -> float:
        return max_steps if workers is None else min(max_steps, remaining / (GUIDED * max(1, workers)))

    out, current, steps, cap = [], [], 0, limit()
    for c in configs:
        if current and (len(current) == size or steps + c.nstep > cap):
            out.append(tuple(current))
            remaining -= steps
            current, steps, cap = [], 0, limit()
        current.append(c)
        steps += c.nstep
    if current:
        out.append(tuple(current))
    return out


def check(spec: SweepSpec, out, *, create: bool = True, progress: bool = False) -> tuple[RunConfig, ...]:
    """Every run of ``spec`` expanded and checked, and ``out`` checked (and, with
    ``create``, bound to the spec: spec.toml and results/ written): what a sweep does
    before any cluster starts. QcError on a problem. ``progress``: show one while a large
    spec is checked (points.expand)."""
    configs = expand(spec, progress=progress)
    store = ResultStore(out)
    if create:
        store.bind(spec.source)
    else:
        store.check(spec.source)
    return configs


def run_sweep(spec: SweepSpec, out, *, client, chunk_size: int | None = None, retry_failed: bool = False,
              retries: int = DEFAULT_RETRIES, progress: bool = True, on_part=None, configs=None) -> SweepOutcome:
    """Run every run of ``spec`` not yet stored in ``out`` on the Dask ``client``.

    Args:
      spec: the parsed spec (checked: every run is expanded and checked before any work).
      out: the sweep folder (results in out/results/, the spec in out/spec.toml).
      client: a distributed.Client.
      chunk_size: runs per task, every task that size (default: at most default_chunk_size
        runs and STEPS_PER_TASK MuJoCo steps per task, fewer in the guided tail: see chunks).
      retry_failed: run again the runs stored as failed.
      retries: Dask retries per task.
      progress: show a progress bar (tqdm) on stderr.
      on_part: called with (part path, number of runs done so far) after each part (tests).
      configs: the spec's runs as check() gave them (not expanded again), or None.
    """
    return run_sweeps([(spec, out, configs)], client=client, chunk_size=chunk_size, retry_failed=retry_failed,
                      retries=retries, progress=progress, on_part=on_part)[0]


def run_sweeps(sweeps, *, client, chunk_size: int | None = None, retry_failed: bool = False,
               retries: int = DEFAULT_RETRIES, progress: bool = True, on_part=None) -> list[SweepOutcome]:
    """run_sweep for several (spec, out) pairs (or (spec, out, configs) triples, configs as
    check() gave them) at once: every sweep's tasks are submitted together, so the cluster
    stays busy across them. One progress bar over all runs. An unreadable part is set
    aside (ResultStore.set_aside) and its runs run again."""
    from distributed import as_completed

    plans = []
    for spec, out, *given in sweeps:
        known = given[0] if given and given[0] is not None else None
        configs = check(spec, out) if known is None else known
        store = ResultStore(out)
        if known is not None:
            store.bind(spec.source)
        store.set_aside()
        retried = store.drop_failed() if retry_failed else 0
        stored = store.stored()
        todo = [c for c in configs if c.run_id not in stored]
        plans.append(_Plan(Path(out), store, configs, todo, retried))
    n_workers = max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
    n_todo = sum(len(p.todo) for p in plans)
    size = chunk_size or default_chunk_size(n_todo, n_workers)
    total = sum(len(p.configs) for p in plans)
    bar = _bar(total, total - n_todo, progress)
    start = time.perf_counter()
    owner, futures = {}, []
    steps = [sum(c.nstep for c in plan.todo) for plan in plans]
    for k, plan in enumerate(plans):
        # Guided over all the work queued: only the last sweep's tail is cut fine.
        guided = (dict(max_steps=STEPS_PER_TASK, workers=n_workers, queued_after=sum(steps[k + 1:]))
                  if chunk_size is None else dict(max_steps=math.inf))
        for chunk in chunks(plan.todo, size, **guided):
            future = client.submit(run_chunk, chunk, retries=retries, pure=False)
            owner[future.key] = k
            futures.append(future)
    done = failed = 0
    try:
        for future in as_completed(futures):
            records = future.result()
            plan = plans[owner[future.key]]
            by_id = {c.run_id: c for c in plan.todo} if plan.by_id is None else plan.by_id
            plan.by_id = by_id
            path = plan.store.write_part([r.to_row(by_id[r.run_id]) for r in records])
            future.release()
            n_failed = sum(r.status == STATUS_FAILED for r in records)
            plan.done += len(records)
            plan.failed += n_failed
            done += len(records)
            failed += n_failed
            bar.update(len(records))
            if failed:
                bar.set_postfix(failed=failed)
            if on_part is not None:
                on_part(path, done)
    finally:
        bar.close()
        client.cancel([f for f in futures if not f.done()])
    wall = time.perf_counter() - start
    return [SweepOutcome(out=p.out, total=len(p.configs), skipped=len(p.configs) - len(p.todo), ran=p.done,
                         failed=p.failed, retried=p.retried, wall_time_s=wall, chunk_size=size) for p in plans]


@dataclass
class _Plan:
    """One sweep's share of run_sweeps (mutable: its counters grow as parts are written)."""

    out: Path
    store: ResultStore
    configs: tuple
    todo: list
    retried: int
    by_id: dict | None = None
    done: int = 0
    failed: int = 0


def _bar(total: int, initial: int, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", desc="sweep", disable=not enabled, smoothing=0.1,
                dynamic_ncols=True)
