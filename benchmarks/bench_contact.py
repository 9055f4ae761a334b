"""Speed of the exact contact reference (linear_ref.simulate_contact) against one MuJoCo run
of the same scenario and against the linear reference (linear_ref.simulate), in both import
orders.

Run from the repository root:  python benchmarks/bench_contact.py

Each import order runs in its own fresh interpreter, with OPENBLAS_NUM_THREADS and
OMP_NUM_THREADS removed from its environment (the defaults a user gets):
  numpy first      numpy is imported and used before qc_mujoco, as in a notebook;
  qc_mujoco first  qc_mujoco is imported first (as the qc-mujoco command does);
  limit off        numpy first with linear_ref's one-thread limit (linear_ref.blas) switched
                   off: what the reference cost before it limited its BLAS threads (shown
                   for comparison, not graded).
Scenarios (EV): the pothole at 5 m/s (issue 17's case), the default pothole (0.5 m/s), a
lift-off pothole at 10 m/s and the default ISO road; each at the scenario's own timestep, on
the enveloped road that the engine's terrain presents. The MuJoCo time is one
``engine.run_batch([run], nthread=1)`` of the prepared run (compiling the model not
included); the references get the same time grid and road samples. Each time is the best of
a few repeats in that interpreter, and each ratio is taken within one interpreter. Also
printed: what the limit itself costs per call. The last line is the worst ratio over both
import orders; exits 1 if it is above the target (issue 17: at most 0.05x a MuJoCo run
whatever the import order).
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
VEHICLE = "ev"
REPEATS = 5  # best of, for the references
MUJOCO_REPEATS = 3  # best of, for MuJoCo (the ISO road's run takes seconds)
TARGET = 0.05  # simulate_contact at most this fraction of one MuJoCo run, in either import order
ORDERS = ("numpy first", "qc_mujoco first", "limit off")
GRADED = ORDERS[:2]
CASES = (
    ("pothole, 5 m/s", dict(name="pothole", speed=5.0)),
    ("default pothole", dict(name="pothole")),
    ("lift-off pothole, 10 m/s", dict(name="pothole", speed=10.0)),
    ("ISO road (default)", dict(name="iso_road")),
)
LIMIT_CALLS = 1000  # enter/leave pairs timed for the per-call cost of the limit


def best_time(fn, repeats: int = REPEATS):
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def child(order: str) -> None:
    """Measure every case in this interpreter, imported in ``order``; print one JSON line."""
    sys.path.insert(0, str(ROOT))  # run without installing
    if order == "qc_mujoco first":
        import qc_mujoco  # noqa: F401
    import numpy as np

    np.ones((256, 256)) @ np.ones((256, 256))  # numpy used: OpenBLAS's threads are up
    import threadpoolctl

    import linear_ref
    from linear_ref import blas
    from qc_mujoco.sim import engine
    from qc_mujoco.pipeline import runner
    from qc_mujoco.scenario import scenarios

    if order == "limit off":
        blas._enter = blas._leave = lambda: None
    rows = []
    for label, options in CASES:
        prepared = runner.prepare(VEHICLE, scenarios.make(**options))
        params, t, road = prepared.built.params, prepared.inputs.t, prepared.inputs.road
        mujoco_s, _ = best_time(lambda: engine.run_batch([prepared], nthread=1), MUJOCO_REPEATS)
        contact_s, response = best_time(lambda: linear_ref.simulate_contact(params, t, road=road))
        linear_s, _ = best_time(lambda: linear_ref.simulate(params, t, road=road, hold="foh"))
        rows.append(dict(label=label, samples=int(t.size), dt_ms=1e3 * float(t[1] - t[0]),
                         flights=len(response.flights), mujoco_s=mujoco_s, contact_s=contact_s,
                         linear_s=linear_s))
    start = time.perf_counter()
    for _ in range(LIMIT_CALLS):
        blas._enter()
        blas._leave()
    limit_s = (time.perf_counter() - start) / LIMIT_CALLS
    start = time.perf_counter()
    threadpoolctl.ThreadpoolController()
    enumerate_s = time.perf_counter() - start
    threads = sorted({lib["num_threads"] for lib in threadpoolctl.threadpool_info() if lib["user_api"] == "blas"})
    print(json.dumps(dict(order=order, rows=rows, limit_s=limit_s, enumerate_s=enumerate_s,
                          blas_threads=threads)))


def measure(order: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    done = subprocess.run([sys.executable, __file__, "--child", order], capture_output=True, text=True,
                          env=env, cwd=ROOT)
    if done.returncode != 0:
        raise SystemExit(f"{order}: the measuring interpreter failed:\n{done.stderr}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    results = {order: measure(order) for order in ORDERS}
    print(f"vehicle {VEHICLE}; best of {REPEATS} (MuJoCo {MUJOCO_REPEATS}); each import order in a fresh interpreter without "
          f"OPENBLAS_NUM_THREADS / OMP_NUM_THREADS; BLAS threads outside the reference: "
          f"{results['numpy first']['blas_threads']}")
    worst = 0.0
    for i, (label, _) in enumerate(CASES):
        first = results[ORDERS[0]]["rows"][i]
        print(f"{label}: {first['samples']} samples at {first['dt_ms']:g} ms, {first['flights']} flights")
        for order in ORDERS:
            row = results[order]["rows"][i]
            ratio = row["contact_s"] / row["mujoco_s"]
            if order in GRADED:
                worst = max(worst, ratio)
            print(f"  {order:>15}: MuJoCo {1e3 * row['mujoco_s']:7.3g} ms, contact reference "
                  f"{1e3 * row['contact_s']:6.3g} ms, linear {1e3 * row['linear_s']:6.3g} ms; "
                  f"contact / MuJoCo {ratio:.3f}x{'' if order in GRADED else ' (not graded)'}")
    for order in GRADED:
        r = results[order]
        print(f"one-thread limit ({order}): {1e6 * r['limit_s']:.3g} us per reference call; enumerating "
              f"the BLAS libraries (once per process) {1e3 * r['enumerate_s']:.3g} ms")
    print(f"contact reference / MuJoCo: worst {worst:.3f}x over both import orders (target <= {TARGET:g}x)")
    return 0 if worst <= TARGET else 1


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--child":
        child(sys.argv[2])
    else:
        raise SystemExit(main())
