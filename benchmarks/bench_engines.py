"""Engines benchmark (issue 18): per engine x precision on the pothole, agreement with MuJoCo C,
the exact reference's NRMSE through the testbed's own grading, the JIT / kernel-compile time,
the cost per step of one world and per world-step in batches of --worlds worlds; then the
default pothole run (what `qc-mujoco run --engine NAME` simulates) against C's time.

Run: python benchmarks/bench_engines.py [--duration 1.0] [--worlds 64] [--engines mujoco mjx warp]
     (the MJX and Warp rows need pip install -e '.[mjx]' / '.[warp]'; they are left out without)
Measures whatever device each engine finds. On CPU Warp is launch-bound (~54 ms a step whatever
the batch): give it --warp-duration 0.3 and leave it out of --full; on a GPU pass
--worlds 64 1024 4096 10000.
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


def paired(reference, candidate, repeats: int) -> tuple[float, float, list[float]]:
    """``reference`` and ``candidate`` (callables returning seconds) alternately ``repeats`` times:
    their best times and every paired ratio candidate / reference (this machine is shared: a
    ratio is only taken between neighbours)."""
    pairs = [(reference(), candidate()) for _ in range(repeats)]
    return min(r for r, _ in pairs), min(c for _, c in pairs), [c / r for r, c in pairs]


def spread(ratios: list[float]) -> str:
    return f"median {np.median(ratios):.2f}x ({min(ratios):.2f}-{max(ratios):.2f}x over {len(ratios)} pairs)"


def worlds(run: engine.EngineRun, n: int) -> list[engine.EngineRun]:
    """``n`` runs of ``run``'s model at speeds 0.1% apart: one batch of distinct worlds."""
    return [engine.EngineRun(run.built, run.inputs, x0=run.x0, speed=run.speed * (1 + 1e-3 * k))
            for k in range(n)]


def rows(name: str, eng, args) -> None:
    """One row per precision of ``eng`` on the short pothole."""
    duration = args.warp_duration if name == "warp" and args.warp_duration else args.duration
    sc = scenarios.make("pothole", speed=args.speed, duration=duration)
    run = runner.prepare("ev", sc, integrator=args.integrator)
    steps = run.inputs.t.size - 1
    c = engine.run_batch([run], nthread=1)[0]
    for precision in [p for p in eng.precisions if p in args.precisions]:
        _, t_first = timed(lambda: eng.run_batch([run], precision=precision, nthread=1)[0])
        again = eng.run_batch([run], precision=precision, nthread=1)[0]
        graded = runner.run_prepared("ev", sc, run, eng=again, engine=name, precision=precision)
        worst = max(float(np.max(np.abs(again.channels[n] - c.channels[n]))) for n in DISPLACEMENTS)
        per_world, against = [], []
        for b in args.worlds:
            batch = worlds(run, b)
            eng.run_batch(batch, precision=precision)  # compiles (MJX) or warms up
            _, wall, ratios = paired(lambda: timed(lambda: engine.run_batch(batch))[1],
                                     lambda: timed(lambda: eng.run_batch(batch, precision=precision))[1],
                                     args.repeats)
            per_world.append(wall / (b * steps) * 1e6)
            against.append(f"batch of {b}: {spread(ratios)} MuJoCo C's time")
        print(f"{name:8s} {precision:9s} {duration:5.2g} {worst:9.2e} "
              f"{graded.comparison.channels['body_disp'].nrmse:10.3%} {graded.verdict:7s} "
              f"{max(0.0, t_first - again.wall_time_s):7.1f} {again.wall_time_s / steps * 1e6:9.1f}"
              + "".join(f" {w:13.1f}" for w in per_world))
        if name != "mujoco":
            print(f"{'':18s} " + "; ".join(against))


def full_run(names: list[str], repeats: int) -> None:
    """The default pothole (scenarios.make('pothole'), its default setting) per engine's default
    precision: engine seconds after the first call, the first call's extra (JIT), the ratio to C."""
    sc = scenarios.make("pothole")
    run = runner.prepare("ev", sc)
    print(f"\ndefault pothole: {run.inputs.t.size - 1} steps of {run.built.integrator} at "
          f"{run.built.timestep * 1e3:g} ms (ev)")
    for name in names:
        eng, precision = engines.resolve(name)
        _, first = timed(lambda: eng.run_batch([run], precision=precision))
        c, again, ratios = paired(lambda: engine.run_batch([run], nthread=1)[0].wall_time_s,
                                  lambda: eng.run_batch([run], precision=precision)[0].wall_time_s, repeats)
        print(f"{name:8s} engine {again:8.3f} s (best; MuJoCo C {c:.3f} s), {spread(ratios)} C, first call "
              f"{first:.1f} s (JIT {max(0.0, first - again):.1f} s), {precision}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=1.0, help="simulated seconds [s] (default 1)")
    ap.add_argument("--warp-duration", type=float, default=None,
                    help="Warp's simulated seconds (default --duration)")
    ap.add_argument("--speed", type=float, default=2.0, help="carriage speed [m/s] (default 2)")
    ap.add_argument("--integrator", default=None, help="default: the scenario's (Euler)")
    ap.add_argument("--worlds", "--batch", type=int, nargs="+", default=[64], help="batch sizes (default 64)")
    ap.add_argument("--engines", nargs="+", default=list(engines.ENGINES), help="engines (default all)")
    ap.add_argument("--precisions", nargs="+", default=list(engines.PRECISIONS),
                    help="precisions (default all)")
    ap.add_argument("--full", nargs="*", default=None, metavar="ENGINE",
                    help="also time the default pothole run for these engines (default: mjx)")
    ap.add_argument("--repeats", type=int, default=5,
                    help="C and each engine timed alternately this many times per batch (default 5)")
    args = ap.parse_args()
    print(f"pothole {args.speed:g} m/s, ev, {args.integrator or 'the scenario default'}")
    print(f"{'engine':8s} {'precision':9s} {'T [s]':>5s} {'vs C [m]':>9s} {'body NRMSE':>10s} {'verdict':7s} "
          f"{'JIT [s]':>7s} {'us/step':>9s}" + "".join(f" {'us/wstep@' + str(b):>13s}" for b in args.worlds))
    devices = []
    for name in args.engines:
        eng = engines.ENGINES[name]
        if not eng.available():
            print(f"{name:8s} (not installed: pip install -e '.[{name}]')")
            continue
        rows(name, eng, args)
        devices.append(f"{name} {eng.version()} on {eng.device()}")
    print("; ".join(devices))
    if args.full is not None:
        full_run([n for n in (args.full or ["mjx"]) if engines.ENGINES[n].available()], args.repeats)


if __name__ == "__main__":
    main()
