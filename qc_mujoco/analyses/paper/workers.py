"""A map over picklable items on the one executor (qc_mujoco.pipeline.executor), for
callers of the paper's former process pool (roads.run_road_cases). No private pool: with
jobs > 1 the items run on a local Dask cluster of ``jobs`` workers (qc_mujoco.pipeline.cluster:
workers ignore SIGINT, end with this process, and are stopped when the map is left by any
exception, KeyboardInterrupt included), else in this process. Nothing is cached.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from qc_mujoco.pipeline.executor import CLUSTER_START_S, Task, run_tasks


def map_in_processes(fn: Callable, items: Iterable, *, jobs: int, on_done: Callable | None = None) -> list:
    """[fn(item) for item in items] in the items' order, on ``jobs`` worker processes (in
    this one when jobs <= 1 or there is at most one item). ``fn`` is a module-level
    function and the items are plain data (qc_mujoco.pipeline.codec's). on_done(item) is
    called as each finishes, in the order they finish."""
    items = list(items)
    # Each item costs a cluster's start: jobs > 1 asks for worker processes.
    tasks = [Task(f"{fn.__module__}:{fn.__qualname__}", (item,), str(k), CLUSTER_START_S)
             for k, item in enumerate(items)]
    done = (lambda label, _: on_done(items[int(label)])) if on_done is not None else False
    return list(run_tasks(tasks, workers=max(1, jobs), cache=False, progress=done).results)
