"""Sweep benchmark (issue 16): `qc-mujoco sweep` of 80 two-second pothole runs, end to end
from the command line (interpreter start, imports, spec checks and, where it is used, the
cluster's start included), against the same runs one after another through qc_mujoco.run
in one process (its interpreter start and imports included too). Each is its own fresh
process, timed from outside, with no run cache (--no-cache); in turn, ``--repeat`` times,
so that a drift of the shared machine's speed falls on every variant alike.

Variants:
  sequential   python -c "for each run: qc_mujoco.run(...)"
  sweep        qc-mujoco sweep SPEC --out DIR --no-cache --no-progress (the executor picks
               this process, on every core, for this grid: executor.in_process)
  cluster      the same command with the executor's choice forced to the local cluster
               (what the sweep did before issue 16); the in-process mode's gain over it.

Run: python benchmarks/bench_sweep.py [--repeat N] [--setting default|previous]
Target (issue 16), on 2 cores: sequential / sweep >= 1.6x (best of the repeats for each).
Exits non-zero if it is missed.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SPEC = """scenario = "pothole"
description = "80 two-second pothole runs (bench_sweep)"
[grid]
vehicle = ["ice", "ev"]
speed = [1.0, 2.0, 3.0, 4.0, 5.0]
m_wheel = [35.0, 45.0, 55.0, 65.0, 75.0, 85.0, 95.0, 105.0]
[fixed]
duration = 2.0
{fixed}"""
TARGET_SPEEDUP = 1.6
SEQUENTIAL = """
import itertools, qc_mujoco as qc
for vehicle, speed, m_wheel in itertools.product(["ice", "ev"], [1.0, 2.0, 3.0, 4.0, 5.0],
                                                 [35.0, 45.0, 55.0, 65.0, 75.0, 85.0, 95.0, 105.0]):
    qc.run(vehicle, "pothole", params={{"m_wheel": m_wheel}}, speed=speed, duration=2.0{kwargs})
"""
# --setting previous: the runs the issue timed (RK4 at 0.25 ms, the default then: ~0.3 s each);
# default: each scenario's default setting now (Euler at 0.56-1 ms here: ~0.08 s each, so the
# processes' start-up, about 2 s, is most of the sequential loop's time).
SETTINGS = {"default": ("", ""), "previous": ('integrator = "RK4"\ntimestep = 2.5e-4\n',
                                            ', integrator="RK4", timestep=2.5e-4')}
CLUSTER = """
import sys
from qc_mujoco.pipeline import executor
executor.in_process = lambda cost_s, **kw: False  # the local cluster, whatever the grid
from qc_mujoco import cli
sys.exit(cli.main(sys.argv[1:]))
"""


def _timed(argv: list[str], cwd: Path) -> tuple[float, float]:
    """(wall time, CPU time) [s] of the command, its child processes (workers) included."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    proc = subprocess.run(argv, cwd=cwd, capture_output=True, text=True)
    took = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        sys.exit(f"{argv[:3]} failed ({proc.returncode}):\n{proc.stderr[-3000:]}")
    return took, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--setting", choices=tuple(SETTINGS), default="default",
                        help="the runs' engine setting: each scenario's default, or the previous default")
    args = parser.parse_args()
    fixed, kwargs = SETTINGS[args.setting]
    sequential = SEQUENTIAL.format(kwargs=kwargs)
    py = sys.executable
    times: dict = {"sequential": [], "sweep": [], "cluster": []}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "spec.toml").write_text(SPEC.format(fixed=fixed))
        for k in range(args.repeat):
            sweep = ["sweep", "spec.toml", "--no-cache", "--no-progress", "--out"]
            times["sequential"].append(_timed([py, "-c", sequential], tmp))
            times["sweep"].append(_timed([str(Path(py).with_name("qc-mujoco")), *sweep, f"sweep-{k}"], tmp))
            times["cluster"].append(_timed([py, "-c", CLUSTER, *sweep, f"cluster-{k}"], tmp))
    best = {name: min(w for w, _ in t) for name, t in times.items()}
    for name, t in times.items():
        print(f"{name:>10}: " + ", ".join(f"{w:.2f} s ({c:.1f} s CPU)" for w, c in t) + f"; best {best[name]:.2f} s, "
              f"{1e3 * best[name] / 80:.0f} ms per run")
    # Other work on the machine takes CPUs from the parallel variants, not from the loop.
    print(f"load average over the last 5 minutes: {os.getloadavg()[1]:.2f} on {os.cpu_count()} CPUs")
    speedup = best["sequential"] / best["sweep"]
    print(f"in this process against the local cluster: {best['cluster'] / best['sweep']:.2f}x "
          f"({os.cpu_count()} CPUs)")
    print(f"sweep speed-up over the sequential loop: {speedup:.2f}x (target {TARGET_SPEEDUP}x)")
    if speedup < TARGET_SPEEDUP:
        print("target missed")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
