"""What a worker does with one chunk of a sweep's runs: prepared one by one, simulated
together in one batched MuJoCo rollout (engine.run_isolated, the one divergence and warning
isolation), then graded one by one.

A run that raises (a bad combination, a divergence, a road file whose bytes are no longer
those the sweep checked: RunConfig.road_sha256) becomes a failed record; the others in its
chunk are unaffected. Results do not depend on the chunking: every run is simulated
on its own model from its own initial state, and a batch is only a loop inside MuJoCo.
"""

from __future__ import annotations

import time

from qc_mujoco.sim import engine, library
from qc_mujoco.pipeline import runner
from qc_mujoco.errors import QcError
from qc_mujoco.analyses.sweep import settings
from qc_mujoco.analyses.sweep.extras import EXTRAS
from qc_mujoco.analyses.sweep.points import RunConfig, file_sha256, resolve
from qc_mujoco.analyses.sweep.rows import RunRecord, failed_record, record_from_result

__all__ = ["run_chunk"]

def run_chunk(configs: tuple[RunConfig, ...], *, nthread: int = 1) -> tuple[RunRecord, ...]:
    """Run, grade and record every run of ``configs`` (in the order given), the rollout
    on ``nthread`` threads (the executor's batch function: qc_mujoco.pipeline.executor)."""
    records: dict[int, RunRecord] = {}
    ready = []  # (position, config, scenario, prepared, seconds spent preparing)
    hashes: dict = {}  # road file -> sha256, once per chunk
    for pos, config in enumerate(configs):
        start = time.perf_counter()
        try:
            _check_road(config, hashes)
            params, scenario = resolve(config)
            prepared = settings.prepare(config.vehicle, scenario, params, config.engine)
        except Exception as exc:  # noqa: BLE001: stored as the run's error
            records[pos] = failed_record(config, exc, wall_time_s=time.perf_counter() - start)
            continue
        ready.append((pos, config, scenario, prepared, time.perf_counter() - start))

    library.quiet_warnings()  # printed copies of what the engine reads from mjData
    results = engine.run_isolated([r[3] for r in ready], nthread=nthread)
    for (pos, config, scenario, prepared, prep_s), eng in zip(ready, results):
        start = time.perf_counter()
        if isinstance(eng, Exception):
            records[pos] = failed_record(config, eng, wall_time_s=prep_s)
            continue
        try:
            result = runner.run_prepared(config.vehicle, scenario, prepared, eng=eng)
            extra = {}
            for name in config.extras:
                extra.update(EXTRAS[name](result))
        except Exception as exc:  # noqa: BLE001
            records[pos] = failed_record(config, exc, wall_time_s=prep_s + time.perf_counter() - start)
            continue
        wall = prep_s + eng.wall_time_s + time.perf_counter() - start
        records[pos] = record_from_result(config, result, wall_time_s=wall, extra=extra)
    return tuple(records[i] for i in range(len(configs)))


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
