"""How the terrain scenarios' default timestep was chosen: MuJoCo against the exact contact
reference over the map of potholes (ICE and EV, 0.5-10 m/s, depths 0.01-0.1 m, lengths
0.3-1.0 m, sharp edges) and bumps (0.04 and 0.08 m, 0.5-10 m/s), at each timestep given.

    python benchmarks/default_timesteps.py                 # 1 ms, 0.5 ms and the default
    python benchmarks/default_timesteps.py 2.5e-4 1.25e-4  # any steps [s]

For each step: the worst displacement NRMSE, how many runs fail (and why), how many
reference flights the engine missed, and the engine's cost per simulated second. The last
line says whether every run at the default step passes (exit status 1 if not).
"""

from __future__ import annotations

import itertools
import sys
import time

from qc_mujoco.grading import compare
from qc_mujoco.sim import engine
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios

VEHICLES = ("ice", "ev")
POTHOLES = list(itertools.product(VEHICLES, (0.5, 1.0, 2.0, 5.0, 10.0), (0.01, 0.03, 0.1), (0.3, 0.6, 1.0)))
BUMPS = list(itertools.product(VEHICLES, (0.5, 2.0, 5.0, 10.0), (0.04, 0.08)))


def cases():
    for v, speed, depth, length in POTHOLES:
        yield f"{v} pothole {speed:g} m/s {depth:g} x {length:g} m", v, scenarios.make(
            "pothole", speed=speed, depth=depth, length=length)
    for v, speed, height in BUMPS:
        yield f"{v} bump {speed:g} m/s {height:g} m", v, scenarios.make("bump", speed=speed, height=height)


def measure(timestep: float | None) -> bool:
    labels, runs, prepared = [], [], []
    for label, vehicle, sc in cases():
        labels.append(label)
        runs.append((vehicle, sc))
        prepared.append(runner.prepare(vehicle, sc, timestep=timestep))
    start = time.perf_counter()
    results = engine.run_batch(prepared)
    wall = time.perf_counter() - start
    simulated = sum(p.inputs.t[-1] for p in prepared)
    worst, worst_label, fails, missed = 0.0, "", [], 0
    for label, (vehicle, sc), p, eng in zip(labels, runs, prepared, results):
        c = runner.run_prepared(vehicle, sc, p, eng=eng).comparison
        err = max(c.channels[n].nrmse for n in compare.DISPLACEMENTS)
        if err > worst:
            worst, worst_label = err, label
        missed += len(c.flights.missed_flights)
        if c.verdict != "pass":
            fails.append(f"{label}: {c.verdict_reason}")
    step = "default" if timestep is None else f"{timestep:g} s"
    print(f"timestep {step}: worst displacement NRMSE {100 * worst:.3g}% ({worst_label}); "
          f"{len(fails)} of {len(labels)} fail; {missed} reference flight(s) missed; "
          f"engine {wall / simulated * 1e3:.0f} ms per simulated s (batched, all cores)", flush=True)
    for line in fails[:10]:
        print(f"    {line}")
    return not fails


def main(argv: list[str]) -> int:
    steps = [float(x) for x in argv] or [1e-3, 5e-4]
    for dt in steps:
        measure(dt)
    ok = measure(None)
    print(f"default timesteps (pothole, bump {scenarios.EDGE_TIMESTEP:g} s): "
          f"{'every run passes' if ok else 'SOME RUNS FAIL'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
