"""One executor for the analyses' tasks: cached, resumable, in this process or on Dask.

A :class:`Task` is plain data: a module-level function by import path ("module:qualname"),
its arguments (plain data and frozen dataclasses of qc_mujoco / linear_ref, which the
codec stores and hashes), a label for the progress bar and an estimate of its cost [s].
:func:`run_tasks` gives their results in task order:

- a task whose key (:func:`qc_mujoco.pipeline.cache.task_key`: the function, its
  arguments, the package version and the source hash) has an entry in the cache is read
  back, not run;
- the rest run in this process when their estimated cost is below :data:`CLUSTER_START_S`
  (a local cluster costs more to start than it saves) or one worker is asked for, else on
  the local Dask cluster (:mod:`qc_mujoco.pipeline.cluster`: one single-threaded worker per
  CPU, ignoring SIGINT) or the scheduler given (``scheduler`` / DASK_SCHEDULER_ADDRESS);
- each result is stored in the cache as it arrives (atomically), so an analysis stopped by
  Ctrl-C, SIGTERM or a kill resumes when run again: its finished tasks are cache hits.

Task functions isolate their own divergences and warnings (engine.run_isolated,
validation.runs.RunLog) and return them as data; an exception from a task is a bug and
is raised here.
"""

from __future__ import annotations

import importlib
import sys
import time
from dataclasses import dataclass
from typing import Callable

from qc_mujoco.pipeline import cache as run_cache

__all__ = ["CLUSTER_START_S", "Outcome", "Task", "call", "run_tasks"]

# Measured on 2 cores: connect() of a 2-worker local cluster, its first task included,
# took 2.4-3.1 s; work estimated below this runs in this process.
CLUSTER_START_S = 3.0


@dataclass(frozen=True)
class Task:
    """One unit of work: ``function`` ("package.module:qualname", module level) applied to
    ``args``; ``label`` names it in the progress bar; ``cost_s`` is its estimated cost on
    one core [s] (progress weight, and whether a cluster pays)."""

    function: str
    args: tuple
    label: str
    cost_s: float = 1.0

    @property
    def key(self) -> str:
        """The task's cache key (64 hex digits)."""
        return run_cache.task_key(self.function, self.args)


@dataclass(frozen=True)
class Outcome:
    """What :func:`run_tasks` did: ``results`` in task order, ``seconds`` each took to
    compute [s] (0 for a cache hit), ``hits`` read from the cache, ``computed`` run, and
    ``where`` they ran ('cache' when none ran, 'process', 'local cluster', or an address)."""

    results: tuple
    seconds: tuple
    hits: int
    computed: int
    where: str


def resolve(function: str) -> Callable:
    """The function named "module:qualname" (its module imported)."""
    module, _, qualname = function.partition(":")
    obj = importlib.import_module(module)
    for part in qualname.split("."):
        obj = getattr(obj, part)
    return obj


def call(function: str, args: tuple) -> tuple:
    """(``function(*args)``, its wall time [s]): what a worker runs for one task."""
    t0 = time.perf_counter()
    value = resolve(function)(*args)
    return value, time.perf_counter() - t0


def run_tasks(tasks, *, scheduler: str | None = None, workers: int | None = None, cache=True,
              progress: bool | Callable = True, label: str = "tasks") -> Outcome:
    """Run ``tasks`` (see the module docstring). ``cache``: as qc.run's (True the user's
    cache folder, a path that folder, False/None none). ``progress``: True a tqdm bar on
    stderr when it is a terminal, False none, or a callable told ``(task.label, cost_s)``
    as each task is done (hits included)."""
    from qc_mujoco.pipeline import cluster

    tasks = list(tasks)
    cluster.check_workers(workers, scheduler)
    store = run_cache.open_cache(cache)
    keys = [t.key if store is not None else None for t in tasks]  # no cache: args need only pickle
    results, seconds = [None] * len(tasks), [0.0] * len(tasks)
    done = [False] * len(tasks)
    tick, close = _progress(progress, sum(t.cost_s for t in tasks), label)
    try:
        for i, key in enumerate(keys):
            if store is not None:
                value = store.load(key)
                if type(value) is tuple and len(value) == 1:  # a task's entry: (result,)
                    results[i], done[i] = value[0], True
                    tick(tasks[i])
        todo = [i for i in range(len(tasks)) if not done[i]]

        def arrived(i: int, value, took: float) -> None:
            results[i], seconds[i] = value, took
            if store is not None:
                store.store(keys[i], (value,))
            tick(tasks[i])

        address = cluster.scheduler_address(scheduler)
        if not todo:
            where = "cache"
        elif address is None and (workers == 1 or sum(tasks[i].cost_s for i in todo) < CLUSTER_START_S
                                  or len(todo) == 1):
            where = "process"
            for i in todo:
                arrived(i, *call(tasks[i].function, tasks[i].args))
        else:
            where = address or "local cluster"
            _on_dask(tasks, todo, keys, arrived, scheduler=scheduler, workers=workers)
    finally:
        close()
    return Outcome(tuple(results), tuple(seconds), len(tasks) - len(todo), len(todo), where)


def _on_dask(tasks: list, todo: list, keys: list, arrived: Callable, *, scheduler, workers) -> None:
    """Submit tasks ``todo`` (indices) to the cluster, the costliest first, and hand each
    result to ``arrived(i, value, seconds)`` as it comes."""
    from distributed import as_completed

    from qc_mujoco.pipeline import cluster

    with cluster.connect(scheduler, workers=workers) as client:
        order = sorted(todo, key=lambda i: -tasks[i].cost_s)
        futures = {client.submit(call, tasks[i].function, tasks[i].args, pure=False, retries=0,
                                 key=f"qc-task-{keys[i]}" if keys[i] else None): i for i in order}
        for future in as_completed(futures):
            arrived(futures[future], *future.result())


def _progress(progress, total: float, label: str) -> tuple[Callable, Callable]:
    """(tick(task), close()) of the progress asked for."""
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
