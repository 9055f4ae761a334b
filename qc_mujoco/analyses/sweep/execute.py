"""What a worker does with one chunk of a sweep's runs: prepared one by one, simulated in one
batch per (engine, precision) (engine.run_isolated), graded one by one. A run that raises (a
divergence, a road file changed since the sweep checked it) becomes a failed record, the
others unaffected; results do not depend on the chunking. A kinematic twin is exact where its
map holds, else rolled out by the run's engine in the same batch (C's: by the grading).
"""

from __future__ import annotations

import time
from functools import partial

from qc_mujoco.sim import engine, engines, library
from qc_mujoco.sim import twin as kinematic_twin
from qc_mujoco.pipeline import runner
from qc_mujoco.errors import QcError
from qc_mujoco.analyses.sweep import settings
from qc_mujoco.analyses.sweep.extras import EXTRAS
from qc_mujoco.analyses.sweep.points import RunConfig, file_sha256, resolve
from qc_mujoco.analyses.sweep.rows import RunRecord, failed_record, record_from_result

__all__ = ["run_chunk"]


def run_chunk(configs: tuple[RunConfig, ...], *, nthread: int = 1) -> tuple[RunRecord, ...]:
    """Run, grade and record every run of ``configs`` (in the order given), MuJoCo C on
    ``nthread`` threads (the executor's batch function: qc_mujoco.pipeline.executor)."""
    records: dict[int, RunRecord] = {}
    ready: dict = {}  # (engine, precision) -> [(position, config, scenario, prepared, seconds preparing)]
    hashes: dict = {}  # road file -> sha256, once per chunk
    for pos, config in enumerate(configs):
        start = time.perf_counter()
        try:
            _check_road(config, hashes)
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
        batch = partial(impl.run_batch, precision=precision, nthread=nthread)
        results = engine.run_isolated(runs, batch=batch)
        for j, (pos, config, scenario, prepared, prep_s) in enumerate(group):
            twin = results[twins[j]] if isinstance(twins.get(j), int) else twins.get(j)
            records[pos] = _record(config, scenario, prepared, prep_s, results[j], twin, impl.name, precision)
    return tuple(records[i] for i in range(len(configs)))


def _record(config, scenario, prepared, prep_s: float, eng, twin, name: str, precision: str) -> RunRecord:
    """The row of one simulated run, graded (``twin``: its exact displacements, its twin's
    EngineResult or exception, None: found by the grading), or failed where anything raised."""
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
        extra = {}
        for extra_name in config.extras:
            extra.update(EXTRAS[extra_name](result))
    except Exception as exc:  # noqa: BLE001
        return failed_record(config, exc, wall_time_s=prep_s + time.perf_counter() - start)
    wall = prep_s + eng.wall_time_s + time.perf_counter() - start
    return record_from_result(config, result, wall_time_s=wall, extra=extra)


def _check_road(config: RunConfig, hashes: dict) -> None:
    """QcError unless the run's road file (if any) still has the bytes the sweep checked."""
    if not config.road_sha256:
        return
    path = dict(config.options)["road"]
    if path not in hashes:
        hashes[path] = file_sha256(path)
    if hashes[path] != config.road_sha256:
        raise QcError(f"road file {path!r} changed since the sweep checked it (sha256 {hashes[path][:16]}..., "
                      f"was {config.road_sha256[:16]}...); run the sweep again in a new folder")
