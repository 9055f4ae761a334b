"""Bumps that throw the tyre off the road: which Euler step gets their flights right (issue 17).

The flight cap of the bump's default step (qc_mujoco/scenario/defaults.py, FLIGHT_RULE) comes
from this script. Cells: the defaults map's five bumps whose landings were late at the NRMSE
rule's step, and bumps drawn with a seed (ICE or EV, 10-100 mm high, 0.3-4 m long, 2-30 m/s,
log-uniform, kept where the crest's downward acceleration 2 pi^2 h v^2 / L^2 is 15 m/s^2 or more).

    python benchmarks/bump_flights.py --seed 7 --cells 16          # the ladder, 250 us .. 31.25 us
    python benchmarks/bump_flights.py --seed 8 --cells 24 --check  # the default and 31.25 us only

A setting is right when every displacement NRMSE is within 1% (half the tolerance) and the
verdict's flight rule finds nothing missed, spurious or late. Per cell: the default step and
whether it is right, the largest ladder step from which every finer one is right (the ladder), or
whether 31.25 us is (--check); then how many defaults are right, wrong where a finer step is
right (a wrong default), and wrong where 31.25 us is wrong too (the default's verdict confirmed).
"""

from __future__ import annotations

import argparse
import json
import math

import sys
from pathlib import Path

import numpy as np

import qc_mujoco as qc

sys.path.insert(0, str(Path(__file__).parent))
import defaults_map as dm  # noqa: E402 - the map's one-run measurement and its rule of a right setting

LADDER = (2.5e-4, 1.25e-4, 8.84e-5, 6.25e-5, 4.42e-5, 3.125e-5)  # s: half octaves below 125 us
MAP_CELLS = [  # defaults_map.py's cells 52, 55, 91, 93, 94: (vehicle, speed, height, length)
    ("ice", 12.0773976795503, 0.06951150766736179, 0.413955772478971),
    ("ev", 6.97720296920615, 0.06718917313462706, 0.31924413072327185),
    ("ev", 19.58390622088706, 0.077375228609259, 3.2494933131131254),
    ("ev", 5.339450143574635, 0.04341343880307177, 0.4119959608734244),
    ("ice", 5.363564118600106, 0.061247985745574204, 0.30563028342948784),
]


def crest_accel(speed: float, height: float, length: float) -> float:
    return 2 * math.pi ** 2 * height * speed ** 2 / length ** 2


def draw(seed: int, n: int) -> list[tuple]:
    rng, cells = np.random.default_rng(seed), []
    while len(cells) < n:
        vehicle = str(rng.choice(["ice", "ev"]))
        h = rng.uniform(0.01, 0.1)
        length = math.exp(rng.uniform(math.log(0.3), math.log(4)))
        v = math.exp(rng.uniform(math.log(2), math.log(30)))
        if crest_accel(v, h, length) >= 15:
            cells.append((vehicle, v, h, length))
    return cells


def grade(vehicle, scenario, timestep=None) -> dict:
    """defaults_map's row of one run (the default, or Euler at ``timestep``), with right: its rule."""
    row = dm.measure(vehicle, scenario, None, None if timestep is None else "Euler", timestep)
    if row["status"] != "ok":
        raise SystemExit(f"{vehicle} {scenario.options}: {row['why']}")
    return dict(row, right=dm.passes(row))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--cells", type=int, default=16, help="drawn cells (default 16)")
    ap.add_argument("--check", action="store_true", help="the default and 31.25 us only")
    ap.add_argument("--no-map-cells", action="store_true", help="leave out the map's five")
    ap.add_argument("--jsonl", help="also write every graded run here")
    args = ap.parse_args()
    cells = ([] if args.no_map_cells else MAP_CELLS) + draw(args.seed, args.cells)
    out = open(args.jsonl, "a") if args.jsonl else None
    tally = {"right": 0, "wrong": 0, "confirmed": 0}
    for vehicle, v, h, length in cells:
        sc = qc.make_scenario("bump", speed=v, height=h, length=length)
        default = grade(vehicle, sc)
        steps = (LADDER[-1],) if args.check else LADDER
        ladder = [grade(vehicle, sc, dt) for dt in steps]
        ok_from = next((g["timestep"] for i, g in enumerate(ladder) if all(x["right"] for x in ladder[i:])), None)
        fine_right = ladder[-1]["right"]
        kind = "right" if default["right"] else "wrong" if fine_right else "confirmed"
        tally[kind] += 1
        late = "; ".join(f"{w} {e * 1e3:.2f} ms late (allowed {b * 1e3:.2f})" for w, e, b in default["late"])
        print(f"{vehicle} h={h * 1e3:.0f} mm L={length:.2f} m v={v:.1f} m/s a={crest_accel(v, h, length):.0f} m/s^2: "
              f"default {default['timestep'] * 1e6:.1f} us, NRMSE {default['nrmse']:.2%}, {default['flights']} "
              f"flight(s){', ' + late if late else ''} -> {kind}; "
              + (f"31.25 us {'right' if fine_right else 'wrong'}" if args.check else
                 f"right from {ok_from * 1e6:.1f} us down" if ok_from else "no ladder step right"), flush=True)
        if out:
            out.write(json.dumps(dict(vehicle=vehicle, speed=v, height=h, length=length, default=default,
                                      ladder=ladder)) + "\n")
            out.flush()
    print(f"defaults right on {tally['right']} of {len(cells)} cells; wrong where a finer step is right: "
          f"{tally['wrong']}; wrong where 31.25 us is wrong too (the verdict confirmed): {tally['confirmed']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
