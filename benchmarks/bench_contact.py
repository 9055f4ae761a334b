"""Speed of the exact contact reference (linear_ref.simulate_contact) against one MuJoCo run
of the same scenario and against the linear reference (linear_ref.simulate).

Run from the repository root:  python benchmarks/bench_contact.py

Scenarios (EV): the default pothole, a fast lift-off pothole (10 m/s) and the default ISO
road (its default 0.2 ms step); each at the scenario's own timestep, on the enveloped road
that the engine's terrain presents. The MuJoCo time is one ``engine.run_batch([run],
nthread=1)`` of the prepared run (compiling the model not included); the references get
the same time grid and road samples. Each time is the best of a few repeats, in this one
process. The last line is the worst ratio; exits 1 if it is above the target (issue 9:
at most 0.1x a MuJoCo run).
"""

from __future__ import annotations

import os
import pathlib
import sys
import time

# One BLAS thread, as bench_linear.py (tiny matrices; thread wake-ups cost more than they give).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))  # run without installing

import linear_ref  # noqa: E402
from qc_mujoco import engine, runner, scenarios  # noqa: E402

VEHICLE = "ev"
REPEATS = 5  # best of
TARGET = 0.1  # simulate_contact at most this fraction of one MuJoCo run
CASES = (
    ("default pothole", dict(name="pothole")),
    ("lift-off pothole, 10 m/s", dict(name="pothole", speed=10.0)),
    ("ISO road (default)", dict(name="iso_road")),
)


def best_time(fn, repeats: int = REPEATS):
    best, result = float("inf"), None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        best = min(best, time.perf_counter() - start)
    return best, result


def main() -> int:
    print(f"vehicle {VEHICLE}; best of {REPEATS}; OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}")
    worst = 0.0
    for label, options in CASES:
        sc = scenarios.make(**options)
        prepared = runner.prepare(VEHICLE, sc)
        params, t, road = prepared.built.params, prepared.inputs.t, prepared.inputs.road
        mujoco_s, _ = best_time(lambda: engine.run_batch([prepared], nthread=1))
        contact_s, response = best_time(lambda: linear_ref.simulate_contact(params, t, road=road))
        linear_s, _ = best_time(lambda: linear_ref.simulate(params, t, road=road, hold="foh"))
        ratio = contact_s / mujoco_s
        worst = max(worst, ratio)
        print(f"{label}: {t.size} samples at {1e3 * (t[1] - t[0]):g} ms, {len(response.flights)} flights; "
              f"MuJoCo {1e3 * mujoco_s:.3g} ms, contact reference {1e3 * contact_s:.3g} ms, "
              f"linear {1e3 * linear_s:.3g} ms; contact / MuJoCo {ratio:.3f}x, "
              f"contact / linear {contact_s / linear_s:.2f}x")
    print(f"contact reference / MuJoCo: worst {worst:.3f}x (target <= {TARGET:g}x)")
    return 0 if worst <= TARGET else 1


if __name__ == "__main__":
    raise SystemExit(main())
