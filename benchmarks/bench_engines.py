"""Engines benchmark (issue 18): per engine x precision on the default pothole cut short,
agreement with MuJoCo C, the exact reference's NRMSE through the testbed's own grading, the
JIT time, the cost per step of one world and per world-step in a batch.

Run: python benchmarks/bench_engines.py [--duration 1.0] [--batch 64]
     (needs pip install -e '.[mjx]' for the MJX rows; they are left out without it)
Prints one row per engine x precision; measures whatever device JAX finds (CPU here; on a
GPU pass larger --batch values, e.g. --batch 64 1024 4096).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from qc_mujoco.grading.compare import DISPLACEMENTS
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim import engine, engines


def timed(fn):
    start = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - start


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0, help="simulated seconds [s] (default 1)")
    ap.add_argument("--speed", type=float, default=2.0, help="carriage speed [m/s] (default 2)")
    ap.add_argument("--integrator", default=None, help="default: the scenario's (Euler)")
    ap.add_argument("--batch", type=int, nargs="+", default=[64], help="batch sizes (default 64)")
    args = ap.parse_args()
    sc = scenarios.make("pothole", speed=args.speed, duration=args.duration)
    run = runner.prepare("ev", sc, integrator=args.integrator)
    steps = run.inputs.t.size - 1
    print(f"pothole {args.speed:g} m/s, {args.duration:g} s: {steps} steps of {run.built.integrator} at "
          f"{run.built.timestep * 1e3:g} ms (ev)")
    c = engine.run_batch([run], nthread=1)[0]
    devices = []
    header = (f"{'engine':8s} {'precision':9s} {'vs C [m]':>9s} {'body NRMSE':>10s} {'verdict':7s} {'JIT [s]':>7s} "
              f"{'us/step':>8s}" + "".join(f" {'us/wstep@' + str(b):>13s}" for b in args.batch))
    print(header)
    for name, eng in engines.ENGINES.items():
        if not eng.available():
            print(f"{name:8s} (not installed: pip install -e '.[{name}]')")
            continue
        for precision in eng.precisions:
            _, t_first = timed(lambda: eng.run_batch([run], precision=precision)[0])
            again, t_again = timed(lambda: eng.run_batch([run], precision=precision)[0])
            graded = runner.run_prepared("ev", sc, run, eng=again)
            worst = max(float(np.max(np.abs(again.channels[n] - c.channels[n]))) for n in DISPLACEMENTS)
            per_world = []
            for b in args.batch:
                batch = [engine.EngineRun(run.built, run.inputs, x0=run.x0, speed=run.speed * (1 + 1e-3 * k))
                         for k in range(b)]
                eng.run_batch(batch, precision=precision)  # compiles (MJX) or warms up
                _, wall = timed(lambda: eng.run_batch(batch, precision=precision))
                per_world.append(wall / (b * steps) * 1e6)
            jit = max(0.0, t_first - t_again)
            print(f"{name:8s} {precision:9s} {worst:9.2e} {graded.comparison.channels['body_disp'].nrmse:10.3%} "
                  f"{graded.verdict:7s} {jit:7.1f} {again.wall_time_s / steps * 1e6:8.1f}"
                  + "".join(f" {w:13.1f}" for w in per_world))
        devices.append(f"{name} {eng.version()} on {eng.device()}")
    print("; ".join(devices))


if __name__ == "__main__":
    main()
