"""Running sweeps: the client (:func:`run_sweeps`) sends the runs not stored yet as one batch to the
executor and writes each chunk's rows as one part; a worker (:func:`run_chunk`) simulates a chunk in
one batch per (engine, precision), a run that raises a failed record (never cached), no result
depending on the chunking."""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass
from pathlib import Path

from qc_mujoco.sim import engine, engines, library
from qc_mujoco.sim import twin as kinematic_twin
from qc_mujoco.pipeline import runner
from qc_mujoco.pipeline.executor import Task, run_tasks
from qc_mujoco.errors import QcError
from qc_mujoco.analyses.sweep import settings
from qc_mujoco.analyses.sweep.points import RunConfig, expand, file_sha256, resolve
from qc_mujoco.analyses.sweep.rows import (STATUS_FAILED, STATUS_OK, RunRecord, failed_record,
                                           record_from_result)
from qc_mujoco.analyses.sweep.spec import EXTRAS, SweepSpec
from qc_mujoco.analyses.sweep.store import ResultStore

__all__ = ["SweepOutcome", "check", "run_sweep", "run_sweeps", "run_chunk", "SECONDS_PER_STEP"]

DEFAULT_RETRIES = 3  # a task that raises (not a run: runs catch their own errors) is tried this many more times
RUN_CHUNK = "qc_mujoco.analyses.sweep.driver:run_chunk"
# A run's estimated cost per MuJoCo step [s], grading included: a 2 s pothole run (8,000
# steps at 0.25 ms) measured 22 ms to prepare, 222 ms of rollout and 34 ms of grading.
SECONDS_PER_STEP = 35e-6


@dataclass(frozen=True)
class SweepOutcome:
    """What a sweep did, in runs."""

    out: Path
    total: int
    skipped: int  # found stored
    ran: int  # stored now
    failed: int  # of them, as failed
    retried: int  # failed runs removed to run again
    wall_time_s: float  # of all the sweeps run together
    chunk_size: int  # runs per task at most
    cached: int = 0  # of ran, read from the run cache
    where: str = ""  # the executor's Outcome.where


def check(spec: SweepSpec, out, *, create: bool = True, progress: bool = False) -> tuple[RunConfig, ...]:
    """Every run of ``spec`` and ``out`` checked (``create``: bound to the spec): before any cluster."""
    configs = expand(spec, progress=progress)
    store = ResultStore(out)
    (store.bind if create else store.check)(spec.source)
    return configs


def run_sweep(spec: SweepSpec, out, *, configs=None, **options) -> SweepOutcome:
    """Run every run of ``spec`` not stored in ``out`` (``configs``: check()'s; ``options``: run_sweeps')."""
    return run_sweeps([(spec, out, configs)], **options)[0]


def run_sweeps(sweeps, *, client=None, scheduler: str | None = None, workers: int | None = None, cache=False,
               chunk_size: int | None = None, retry_failed: bool = False, retries: int = DEFAULT_RETRIES,
               progress: bool = True, on_part=None) -> list[SweepOutcome]:
    """Run (spec, out[, configs]) sweeps as one batch (the workers stay busy across them); a folder is
    bound to its spec at its first part, an unreadable part set aside and its runs run again.
    ``client`` ... ``retries``: run_tasks'; ``on_part(path, runs done)`` after each part."""
    plans = []
    for spec, out, *given in sweeps:
        configs = check(spec, out, create=False) if not given or given[0] is None else given[0]
        store = ResultStore(out)
        store.set_aside()
        retried = store.drop_failed() if retry_failed else 0
        stored = store.stored()
        todo = [c for c in configs if c.run_id not in stored]
        plans.append(_Plan(spec.source, store, configs, todo, retried))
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
            if plan.done == 0:  # the folder is written once there is a result for it (not if a cluster fails)
                plan.store.bind(plan.source)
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
    return [SweepOutcome(out=p.store.out, total=len(p.configs), skipped=len(p.configs) - len(p.todo),
                         ran=p.done, failed=p.failed, retried=p.retried, wall_time_s=wall,
                         chunk_size=outcome.chunk_size, cached=p.cached, where=outcome.where) for p in plans]


@dataclass
class _Plan:
    """One sweep's share of run_sweeps (mutable: counters grow as parts are written)."""

    source: str
    store: ResultStore
    configs: tuple
    todo: list
    retried: int
    done: int = 0
    failed: int = 0
    cached: int = 0


def run_chunk(configs: tuple[RunConfig, ...], *, nthread: int = 1) -> tuple[RunRecord, ...]:
    """The records of ``configs``, in order, MuJoCo C on ``nthread`` threads (the executor's batch)."""
    records: dict[int, RunRecord] = {}
    ready: dict = {}  # (engine, precision) -> [(position, config, scenario, prepared, seconds preparing)]
    sha256 = functools.cache(file_sha256)  # road file -> sha256, once per chunk
    for pos, config in enumerate(configs):
        start = time.perf_counter()
        try:
            road = dict(config.options)["road"] if config.road_sha256 else None
            if road is not None and sha256(road) != config.road_sha256:  # the bytes the sweep checked
                raise QcError(f"road file {road!r} changed since the sweep checked it (sha256 "
                              f"{sha256(road)[:16]}..., was {config.road_sha256[:16]}...); "
                              f"run the sweep again in a new folder")
            params, scenario = resolve(config)
            prepared = settings.prepare(config.vehicle, scenario, params, config.engine)
            how = engines.resolve(config.engine.engine or engines.DEFAULT, config.engine.precision)
        except Exception as exc:  # noqa: BLE001: stored as the run's error
            records[pos] = failed_record(config, exc, wall_time_s=time.perf_counter() - start)
            continue
        ready.setdefault(how, []).append((pos, config, scenario, prepared, time.perf_counter() - start))

    library.quiet_warnings()  # printed copies of what the engine reads from mjData
    for (impl, precision), group in ready.items():
        runs, twins = [r[3] for r in group], {}  # twins: run -> exact displacements, or its twin's position
        for j, (_, _, scenario, prepared, _) in enumerate(group):
            if impl.name != engines.DEFAULT and not scenario.kinematic:
                twins[j] = kinematic_twin.exact_displacements(prepared)
                if twins[j] is None:
                    twins[j] = len(runs)
                    runs.append(kinematic_twin.twin_run(prepared))
        batch = functools.partial(impl.run_batch, precision=precision, nthread=nthread)
        results = engine.run_isolated(runs, batch=batch)
        for j, (pos, config, scenario, prepared, prep_s) in enumerate(group):
            twin = results[twins[j]] if isinstance(twins.get(j), int) else twins.get(j)
            records[pos] = _record(config, scenario, prepared, prep_s, results[j], twin, impl.name, precision)
    return tuple(records[i] for i in range(len(configs)))


def _record(config, scenario, prepared, prep_s: float, eng, twin, name: str, precision: str) -> RunRecord:
    """One run graded (``twin``: exact displacements, an EngineResult, an exception or None), or failed."""
    start = time.perf_counter()
    if isinstance(eng, Exception):
        return failed_record(config, eng, wall_time_s=prep_s)
    try:
        if isinstance(twin, Exception):
            raise twin
        rolled = isinstance(twin, engine.EngineResult)
        result = runner.run_prepared(config.vehicle, scenario, prepared, eng=eng, engine=name,
                                     precision=precision, twin=twin.channels if rolled else twin,
                                     twin_source=None if rolled else "exact")
        extra = {k: v for extra_name in config.extras for k, v in EXTRAS[extra_name](result).items()}
    except Exception as exc:  # noqa: BLE001
        return failed_record(config, exc, wall_time_s=prep_s + time.perf_counter() - start)
    wall = prep_s + eng.wall_time_s + time.perf_counter() - start
    return record_from_result(config, result, wall_time_s=wall, extra=extra)
