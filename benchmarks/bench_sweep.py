"""Sweep benchmark: 200 short pothole runs as a sweep on a local Dask cluster, against the
same runs one after another through qc_mujoco.run, in this one process run.

The baseline is qc_mujoco.run with its defaults: one core per run, as on a sweep worker.
Until qc_mujoco.run took ``threads`` (default 1), each of its terrain runs rolled out its
kinematic twin on the second core, and this baseline measured that: 1.37-1.38x, the target
out of reach, because such a loop already uses part of the second core. The loop with
threads=2 (what `qc-mujoco run` does for its one run) is still timed for comparison; the
sweep's speed-up over it cannot exceed about 2 x (threads=2 loop) / (one-thread loop).

Run: python benchmarks/bench_sweep.py [--workers N]
Target (issue 11), on 2 cores: speed-up >= 1.8x, and the sweep machinery's overhead at most
10% of a run. The overhead per run is the cluster's worker time not spent inside runs
(workers x sweep wall time - the runs' own wall times on their workers), over the runs,
as a share of a run's time in the sequential loop. The cluster's start-up is timed apart
(it is paid once per sweep, whatever its size). Exits non-zero if a target is missed.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

import qc_mujoco as qc
from qc_mujoco.pipeline import cluster
from qc_mujoco.analyses.sweep import driver, points
from qc_mujoco.analyses.sweep.spec import parse_spec
from qc_mujoco.analyses.sweep.store import ResultStore

SPEC = """
scenario = "pothole"
description = "200 short pothole runs (bench_sweep)"
[grid]
vehicle = ["ice", "ev"]
speed = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5]
m_wheel = [35.0, 40.0, 45.0, 50.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0]
[fixed]
duration = 1.0
"""
TARGET_SPEEDUP = 1.8
TARGET_OVERHEAD = 0.10


def sequential(configs, threads: int = 1) -> float:
    start = time.perf_counter()
    for c in configs:
        a = dict(c.axes)
        qc.run(a["vehicle"], "pothole", params={"m_wheel": a["m_wheel"]}, speed=a["speed"], duration=a["duration"],
               threads=threads)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    args = parser.parse_args()
    import mujoco

    mujoco.set_mju_user_warning(lambda message: None)
    spec = parse_spec(SPEC, origin="bench_sweep")
    configs = points.expand(spec)
    n = len(configs)

    qc.run("ev", "pothole", duration=1.0)  # warm: imports and first compile
    start = time.perf_counter()
    with cluster.connect(workers=args.workers) as client:
        client.run(lambda: qc.run("ev", "pothole", duration=1.0) and None)  # warm each worker alike
        t_up = time.perf_counter() - start
        # Each loop runs half of the points before the sweep and half after it (the cluster
        # idle), so that a slow drift of the shared machine's speed falls on both sides alike.
        t_seq = sequential(configs[:n // 2])
        t_two = sequential(configs[:n // 2], threads=2)
        cpu0, main0 = client.run(time.process_time), time.process_time()
        with tempfile.TemporaryDirectory() as tmp:
            outcome = driver.run_sweep(spec, tmp, client=client, progress=False)
            table = ResultStore(tmp).read()
        cpu1, main_cpu = client.run(time.process_time), time.process_time() - main0
        t_seq += sequential(configs[n // 2:])
        t_two += sequential(configs[n // 2:], threads=2)
    print(f"sequential: {n} runs through qc_mujoco.run in {t_seq:.2f} s ({1e3 * t_seq / n:.1f} ms per run)")
    print(f"sequential, threads=2 (each twin on the second core): {t_two:.2f} s ({1e3 * t_two / n:.1f} ms per run)")
    cpu = sum(cpu1[w] - cpu0[w] for w in cpu1 if w in cpu0)
    t_sweep = outcome.wall_time_s
    busy = float(np.nansum(np.array(table.column("wall_time_s").to_pylist(), dtype=float)))
    ok = sum(s == "ok" for s in table.column("status").to_pylist())
    overhead = (args.workers * t_sweep - busy) / n / (t_seq / n)
    speedup = t_seq / t_sweep
    print(f"local cluster: {args.workers} workers started and warmed in {t_up:.2f} s (once per sweep, not counted)")
    print(f"sweep: {outcome.ran} runs ({ok} ok) in {t_sweep:.2f} s, {outcome.chunk_size} runs per task; "
          f"worker time in runs {busy:.2f} s of {args.workers * t_sweep:.2f} s")
    # A share well below 1 means the workers did not have a CPU each (other load on the
    # machine): the speed-up then measures the machine, not the sweep.
    print(f"workers' CPU time {cpu:.2f} s: {cpu / (args.workers * t_sweep):.0%} of {args.workers} CPUs over the sweep; "
          f"runs on the workers took {busy / t_seq:.2f}x their time one after another")
    print(f"this process (scheduler, driver, Parquet parts): {main_cpu:.2f} s CPU over the sweep")
    print(f"the sweep against the threads=2 loop: {t_two / t_sweep:.2f}x (at most about {2 * t_two / t_seq:.2f}x)")
    missed = []
    if speedup < TARGET_SPEEDUP:
        missed.append(f"speed-up below {TARGET_SPEEDUP}x")
    if overhead > TARGET_OVERHEAD:
        missed.append(f"overhead above {TARGET_OVERHEAD:.0%}")
    if missed:
        print(f"target missed ({args.workers} workers on {os.cpu_count()} CPUs): {'; '.join(missed)}")
    print(f"sweep speed-up: {speedup:.2f}x (overhead {100 * overhead:.0f}% of a run)")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
