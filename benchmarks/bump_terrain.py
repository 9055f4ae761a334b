"""The bump's terrain geometry: boxes against a heightfield, the same polyline, at the same setting.

Both are the piecewise-linear profile of terrain.bump (1 cm segments over the hump), and the exact
reference follows that polyline in both, so the grading is exact either way; what differs is what
MuJoCo pays per step. A sphere on a heightfield is collided with every prism under its bounding
box (~60 at a 1 cm grid under the 0.3 m wheel), on boxes with one or two boxes the broadphase keeps.

    python benchmarks/bump_terrain.py            # the defaults map's 24 bumps, at their default step
    python benchmarks/bump_terrain.py --cells 6  # the first few

Per cell, side by side in this process: MuJoCo microseconds per step, the worst displacement NRMSE
against the exact reference, and flights the verdict's rule gets wrong (defaults_map's measure),
for boxes and for the heightfield at the scenario's default integrator and step; then the totals
and the cost ratio boxes / heightfield.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
import tempfile

import qc_mujoco as qc

sys.path.insert(0, str(Path(__file__).parent))
import defaults_map as dm  # noqa: E402 - the map's cells and its one-run measurement


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=17, help="the defaults map's seed (default 17)")
    ap.add_argument("--cells", type=int, default=None, help="only the first N bumps")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cells = dm.draw_cells(args.seed, road_file=str(Path(tmp) / "unused.csv"), **dm.MAP_SIZES)
    bumps = [c for c in cells if c["family"] == "bump"][:args.cells]
    totals = {"boxes": [0.0, 0, 0.0, 0], "heightfield": [0.0, 0, 0.0, 0]}  # engine s, steps, worst, wrong
    print(f"{'cell':46s} {'step':>7s} | {'boxes us/step':>13s} {'NRMSE':>7s} wrong | {'hfield us/step':>14s} "
          f"{'NRMSE':>7s} wrong")
    for c in bumps:
        params = dict(dm.STOPS) if c.get("stops") else None
        line = []
        for rep in ("boxes", "heightfield"):
            sc = qc.make_scenario("bump", speed=c["speed"], height=c["height"], length=c["length"], representation=rep)
            row = dm.measure(c["vehicle"], sc, params)
            if row["status"] != "ok":
                raise SystemExit(f"{dm.label(c)} on {rep}: {row['status']} {row['why']}")
            steps = round(row["duration"] / row["timestep"])
            t = totals[rep]
            t[0] += row["engine_s"]
            t[1] += steps
            t[2] = max(t[2], row["nrmse"])
            t[3] += row["missed"]
            line.append(f"{1e6 * row['engine_s'] / steps:13.2f} {100 * row['nrmse']:6.3f}% {row['missed']:5d}")
        print(f"{dm.label(c):46s} {row['timestep'] * 1e6:5.1f}us | {line[0]} | {line[1]:>30s}", flush=True)
    b, h = totals["boxes"], totals["heightfield"]
    print(f"\n{len(bumps)} bumps at their default setting: boxes {b[0]:.2f} s of MuJoCo ({1e6 * b[0] / b[1]:.2f} us a "
          f"step), worst NRMSE {100 * b[2]:.3g}%, {b[3]} flight(s) wrong; heightfield {h[0]:.2f} s "
          f"({1e6 * h[0] / h[1]:.2f} us a step), worst {100 * h[2]:.3g}%, {h[3]} wrong; "
          f"cost boxes / heightfield {b[0] / h[0]:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
