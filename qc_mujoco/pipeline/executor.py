"""One executor for every analysis' tasks, cached and resumable: :func:`run_tasks` gives the
results of :class:`Task` s (plain data) in order, a cached one read back, the rest on the Dask
``client`` or ``scheduler`` given (or DASK_SCHEDULER_ADDRESS), else here where parallel work costs
more to start than it saves (:func:`in_process`), else on worker processes forked from this one
(plain tasks: pipeline.forked, no cluster to start) or a local Dask cluster (batches, retries, or
where this process may not fork); each cached as it arrives. ``batch=True`` (sweeps): the function
takes items (``args == (item,)``) and ``nthread``, one result per item, in chunks (here one per
thread: rollout releases the GIL). Task functions return their divergences as data; an exception
from a task is a bug.
"""

from __future__ import annotations

import contextlib
import importlib
import math
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Callable

from qc_mujoco.pipeline import cache as run_cache
from qc_mujoco.pipeline import cluster, forked

__all__ = ["CLUSTER_START_S", "Outcome", "Task", "call", "chunks", "in_process", "run_tasks"]

# A local cluster's cost, measured 4 times on this 2-core machine (load average ~3.9): connect()
# of 2 workers 2.0-2.8 s, their first import of the runner 1.4-1.9 s, closing 0.7-1.1 s; 4.2-5.2 s.
CLUSTER_START_S = 4.5
# Plain tasks go to forked workers instead (pipeline.forked, started in milliseconds), yet keep
# this bar: what ran here before still runs here (the quick analyses, the tests' small matrices).
# A batch here, one chunk per thread, holds the GIL while a run is prepared and graded, not
# in its rollout: 22 + 34 ms of a 2 s pothole run's 278 ms (GIL_SHARE), so threads beyond
# 1 / GIL_SHARE gain nothing. Below that it is IN_PROCESS_LOSS slower than as many cluster
# workers once started: bench_sweep's 80 such runs on 2 cores (load average 4.3 from other
# work) took 21.4 s of CPU here, 20.3 s one after another (1.05x), 30.1 s on the local
# cluster; 1.15 leaves a margin for waits on the GIL.
GIL_SHARE = 0.2
IN_PROCESS_LOSS = 1.15
MAX_CHUNK = 16  # items per chunk at most: a lost task costs little, and progress stays smooth
TASKS_PER_WORKER = 4  # aim for this many chunks per worker, for load balance
# Estimated seconds per chunk at most (one item at least): the ~1 ms a Dask task costs stays
# negligible while long runs (an ISO road: 50,000 steps, ~2 s) go one or two per chunk.
MAX_CHUNK_COST_S = 3.0
# Guided scheduling's divisor (see chunks): the tail's chunks shrink as the work left does.
# bench_sweep (200 runs, 2 workers) measured 5-7% overhead per run with 13 tasks of 16 (the
# first worker done waited about half a task), 3% with the guided tail (24 tasks).
GUIDED = 2


@dataclass(frozen=True)
class Task:
    """``function`` ("module:qualname") of ``args``; ``ident``: hashed in place of ``args``."""

    function: str
    args: tuple
    label: str
    cost_s: float = 1.0
    ident: tuple | None = None

    @property
    def key(self) -> str:
        return run_cache.task_key(self.function, self.args if self.ident is None else self.ident)


@dataclass(frozen=True)
class Outcome:
    """``results`` in task order, ``seconds`` each took (0 for a hit, a chunk's share in a batch),
    ``where`` ('cache', 'process', 'local processes', 'local cluster' or an address), ``chunk_size``
    (most per chunk)."""

    results: tuple
    seconds: tuple
    hits: int
    computed: int
    where: str
    chunk_size: int = 1


def resolve(function: str) -> Callable:
    module, _, qualname = function.partition(":")
    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def call(function: str, args: tuple, batch: bool = False) -> tuple:
    """What a worker runs: (``(function(*args),)`` or ``function(args, nthread=1)``, wall time [s])."""
    t0 = time.perf_counter()
    values = tuple(resolve(function)(args, nthread=1)) if batch else (resolve(function)(*args),)
    return values, time.perf_counter() - t0


def chunks(costs, size: int, *, max_cost: float = MAX_CHUNK_COST_S, workers: int | None = None) -> list[list[int]]:
    """Indices of ``costs`` [s] in consecutive lists of at most ``size`` items and ``max_cost`` (a
    costlier item alone); with ``workers``, guided: at most 1/(GUIDED x workers) of the cost left."""
    remaining = float(sum(costs))

    def limit() -> float:
        return max_cost if workers is None else min(max_cost, remaining / (GUIDED * max(1, workers)))

    out, current, spent, cap = [], [], 0.0, limit()
    for i, c in enumerate(costs):
        if current and (len(current) == size or spent + c > cap):
            out.append(current)
            remaining -= spent
            current, spent, cap = [], 0.0, limit()
        current.append(i)
        spent += c
    if current:
        out.append(current)
    return out


def in_process(cost_s: float, *, workers: int, batch: bool) -> bool:
    """Whether ``cost_s`` [s on one core] is done sooner here than on a local cluster."""
    if not batch:
        return cost_s < CLUSTER_START_S
    here = max(cost_s / workers, GIL_SHARE * cost_s) * IN_PROCESS_LOSS
    return here < CLUSTER_START_S + cost_s / workers


def run_tasks(tasks, *, scheduler: str | None = None, workers: int | None = None, client=None, cache=True,
              progress: bool | Callable = True, label: str = "tasks", batch: bool = False,
              chunk_size: int | None = None, retries: int = 0, keep: Callable | None = None,
              on_done: Callable | None = None) -> Outcome:
    """Run ``tasks`` (module docstring). ``workers``: the local workers' count (None: one per CPU);
    ``progress``: a tqdm bar on a terminal, False none, or a callable told ``(task.label, cost_s)``;
    ``chunk_size`` default: <= MAX_CHUNK and MAX_CHUNK_COST_S, ~TASKS_PER_WORKER per worker, guided;
    ``keep(result)`` False: not cached; ``on_done(indices, results, cached)`` as they arrive."""
    tasks = list(tasks)
    if client is None:
        cluster.check_workers(workers, scheduler)
    store = run_cache.open_cache(cache)
    keys = [t.key if store is not None else None for t in tasks]  # no cache: args need only pickle
    results, seconds = [None] * len(tasks), [0.0] * len(tasks)
    tick, close = _progress(progress, sum(t.cost_s for t in tasks), label)
    size = 1
    try:
        hits = []
        for i, key in enumerate(keys):
            value = store.load(key) if store is not None else None
            if type(value) is tuple and len(value) == 1:  # a task's entry: (result,)
                results[i] = value[0]
                hits.append(i)
                tick(tasks[i])
        if hits and on_done is not None:
            on_done(hits, [results[i] for i in hits], True)
        todo = sorted(set(range(len(tasks))) - set(hits))

        def arrived(indices: list, values, took: float) -> None:
            for i, value in zip(indices, values):
                results[i], seconds[i] = value, took / len(indices)
                if store is not None and (keep is None or keep(value)):
                    store.store(keys[i], (value,))
                tick(tasks[i])
            if on_done is not None:
                on_done(list(indices), list(values), False)

        address = None if client is not None else cluster.scheduler_address(scheduler)
        n = workers or os.cpu_count() or 1
        cost = sum(tasks[i].cost_s for i in todo)
        local = client is None and address is None and (workers == 1 or len(todo) == 1
                                                       or in_process(cost, workers=n, batch=batch))
        if batch and todo:
            size = chunk_size or max(1, min(MAX_CHUNK, math.ceil(len(todo) / (n * TASKS_PER_WORKER))))
            guided = {"workers": n} if chunk_size is None else {"max_cost": math.inf}
            groups = [[todo[j] for j in g] for g in chunks([tasks[i].cost_s for i in todo], size, **guided)]
        else:
            groups = [[i] for i in todo]
        jobs = [(g, tasks[g[0]].function, tuple(tasks[i].args[0] for i in g) if batch else tasks[g[0]].args)
                for g in groups]
        if not todo:
            where = "cache"
        elif local:
            where = "process"
            _in_this_process(jobs, arrived, batch=batch, threads=n)
        else:
            if not batch:
                jobs.sort(key=lambda job: -tasks[job[0][0]].cost_s)  # costliest first
            if client is None and address is None and not batch and not retries and forked.can_fork():
                where = "local processes"
                for function in sorted({function for _, function, _ in jobs}):
                    resolve(function)  # imported here once, before forking: the workers inherit it
                forked.run(jobs, call, arrived, workers=n)
            else:
                where = address or ("local cluster" if client is None else client.scheduler.address)
                _on_dask(jobs, keys, arrived, batch=batch, retries=retries, client=client, scheduler=scheduler,
                         workers=workers)
    finally:
        close()
    return Outcome(tuple(results), tuple(seconds), len(hits), len(todo), where, size)


def _in_this_process(jobs: list, arrived: Callable, *, batch: bool, threads: int) -> None:
    if not batch:
        for g, function, args in jobs:
            arrived(g, *call(function, args))
        return
    pool = ThreadPoolExecutor(max_workers=max(1, min(threads, len(jobs))))
    try:
        futures = {pool.submit(call, function, args, True): g for g, function, args in jobs}
        for future in as_completed(futures):
            arrived(futures[future], *future.result())
    finally:
        pool.shutdown(wait=True, cancel_futures=True)  # an interrupted batch waits for its running chunks only


def _on_dask(jobs: list, keys: list, arrived: Callable, *, batch: bool, retries: int, client, scheduler,
             workers) -> None:
    from distributed import as_completed as dask_completed

    with (contextlib.nullcontext(client) if client is not None else cluster.connect(scheduler, workers=workers)) as cl:
        # Each worker imports the tasks' modules once, before any task: two worker threads
        # unpickling arguments while importing a task's package deadlocked on its module lock
        # (importlib's _DeadlockError, seen in 3 of 5 cold `validate --quick` runs).
        cl.run(import_modules, sorted({function.partition(":")[0] for _, function, _ in jobs}))
        futures = {}
        for g, function, args in jobs:
            key = keys[g[0]] and (f"qc-chunk-{keys[g[0]]}-{len(g)}" if batch else f"qc-task-{keys[g[0]]}")
            futures[cl.submit(call, function, args, batch, pure=False, retries=retries, key=key)] = g
        try:
            for future in dask_completed(futures):
                arrived(futures[future], *future.result())
                future.release()
        finally:
            cl.cancel([f for f in futures if not f.done()])


def import_modules(modules: list[str]) -> None:
    for module in modules:
        importlib.import_module(module)


def _progress(progress, total: float, label: str) -> tuple[Callable, Callable]:
    if callable(progress):
        return (lambda task: progress(task.label, task.cost_s)), (lambda: None)
    if not progress or not sys.stderr.isatty():
        return (lambda task: None), (lambda: None)
    from tqdm import tqdm

    bar = tqdm(total=round(total, 1), desc=label, unit="s", file=sys.stderr, leave=True, dynamic_ncols=True,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining} {postfix}")

    def tick(task: Task) -> None:
        bar.set_postfix_str(task.label[:40], refresh=False)
        bar.update(task.cost_s)

    return tick, bar.close
