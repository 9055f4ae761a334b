"""The ISO road's default, measured: its heightfield grid and its step rule (issue 17).

    python benchmarks/iso_road_grid.py            # 26 map cells + 25 fresh ones, 10 s each, ~10 minutes
    python benchmarks/iso_road_grid.py --quick    # 6 cells, about a minute
    python benchmarks/iso_road_grid.py --defaults # every cell at its default only, ~2 minutes

An iso_road is its seed's road on a 2 cm grid; its heightfield samples that polyline every
``spacing`` (10 cm by default). For each cell (the ISO cells of defaults_map.py's map, seed 17,
and fresh ones on seeds 2 and 3, classes A-E, 10-30 m/s, ICE and EV, stops on a quarter), it
prints:

- the front on the 10 cm grid: Euler at fixed steps, worst displacement NRMSE against the exact
  reference, flights missed, median MuJoCo cost per simulated second;
- the shipped default (qc.run with no setting: 10 cm and the iso_road step rule of
  qc_mujoco/scenario/defaults.py) beside the previous default (the 2 cm grid, Euler 125 us),
  both run now on every cell: worst NRMSE, flights missed, verdicts (flight times included),
  MuJoCo seconds over the cells;
- how far the 10 cm road is from the 2 cm road for the car (the exact references on the two);
- the default ISO road's MuJoCo cost per simulated second against the 5 m/s pothole's (target
  at most 3x), best of 3 each, alternately.
Only the public API is used; rows go to out/iso_road_grid/rows.jsonl.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

import qc_mujoco as qc

sys.path.insert(0, str(Path(__file__).parent))
import bench_engine  # noqa: E402 - the ISO road's cost against the pothole's
import defaults_map as dm  # noqa: E402 - the map's cells and its one-run measurement

FRONT = (2.5e-4, 1.77e-4, 1.25e-4, 1e-4)  # s: Euler on the 10 cm grid
PREVIOUS = dict(spacing=0.02, integrator="Euler", timestep=1.25e-4)  # the default before the 10 cm grid
DURATION_S = 10.0  # s: an iso_road's default; flight-time errors show on long rough roads (paper's class D)


def cells(quick: bool) -> list[dict]:
    road_file = "unused.csv"  # the map's road-file cells are not drawn here
    out = [c for c in dm.draw_cells(17, n_pothole=44, n_bump=12, n_iso=16, n_road=0, n_spacing=0,
                                    road_file=road_file, n_bump2=12, n_iso2=10) if c["family"] == "iso_road"]
    rng = np.random.default_rng(17)
    for i in range(25):
        out.append(dict(family="iso_road", vehicle=("ice", "ev")[i % 2], road_class="ABCDE"[i % 5],
                        speed=float(np.exp(rng.uniform(np.log(10), np.log(30)))), seed=2 + (i // 5) % 2,
                        stops=i % 4 == 3, split="fresh"))
    return out[::10] if quick else out


def scenario(cell: dict, **kw):
    return qc.make_scenario("iso_road", speed=cell["speed"], road_class=cell["road_class"], seed=cell["seed"],
                            duration=DURATION_S, **kw)


def reference_gap(cell: dict) -> float:
    """Worst displacement NRMSE between the exact references on the 10 cm and the 2 cm grid."""
    runs = [qc.run(cell["vehicle"], scenario(cell, spacing=sp), params=dm.STOPS if cell["stops"] else None,
                   integrator="Euler", timestep=1e-3, cache=False, advice=False) for sp in (0.1, 0.02)]
    worst = 0.0
    for name in dm.DISPLACEMENTS:
        a, b = (np.asarray(r.reference[name]) for r in runs)
        worst = max(worst, float(np.sqrt(np.mean((a - b) ** 2)) / np.ptp(b)))
    return worst


def defaults_only(cells_: list[dict]) -> int:
    """Each cell at its default (the rule's step, the verdict's flight rule): right where its worst
    displacement NRMSE is within dm.TARGET and no flight is missed, spurious or late."""
    worst, wrong, engine_s = 0.0, [], 0.0
    for cell in cells_:
        row = dm.measure(cell["vehicle"], scenario(cell), dict(dm.STOPS) if cell["stops"] else None)
        right = dm.passes(row)
        if row["status"] == "ok":
            worst, engine_s = max(worst, row["nrmse"]), engine_s + row["engine_s"]
        wrong += [] if right else [dm.label(cell)]
        print(f"[{cell['split']}] {dm.label(cell):48s} " + (
            f"default {row['timestep'] * 1e6:.0f} us {100 * row['nrmse']:.3f}% {row['flights']} flight(s), "
            f"{row['missed']} wrong, {row['verdict']}" if row["status"] == "ok" else row["why"])
            + f" {'right' if right else 'WRONG'}", flush=True)
    print(f"the defaults on {len(cells_)} cells: worst {100 * worst:.3f}% (<= 1%: {'yes' if worst <= dm.TARGET else 'NO'}), "
          f"{len(wrong)} not right{': ' + '; '.join(wrong) if wrong else ''}; MuJoCo {engine_s:.2f} s over the cells")
    bench_engine.iso_road_cost(repeats=3)
    return 0 if not wrong and worst <= dm.TARGET else 1


def main(argv=None) -> int:
    global DURATION_S
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="6 cells")
    ap.add_argument("--duration", type=float, default=DURATION_S, help="each run's [s] (default 10)")
    ap.add_argument("--defaults", action="store_true",
                    help="only the default setting on every cell, and the ISO road's cost against the pothole's")
    args = ap.parse_args(argv)
    DURATION_S = args.duration
    if args.defaults:
        return defaults_only(cells(args.quick))
    folder = Path("out/iso_road_grid")
    folder.mkdir(parents=True, exist_ok=True)
    rows = []
    for cell in cells(args.quick):
        params = dict(dm.STOPS) if cell["stops"] else None
        coarse = scenario(cell)
        front = [dm.measure(cell["vehicle"], coarse, params, "Euler", dt) for dt in FRONT]
        new = dm.measure(cell["vehicle"], coarse, params)
        old = dm.measure(cell["vehicle"], scenario(cell, spacing=PREVIOUS["spacing"]), params,
                         PREVIOUS["integrator"], PREVIOUS["timestep"])
        row = dict(cell=cell, front=front, new=new, old=old, reference_gap=reference_gap(cell))
        rows.append(row)
        print(f"[{cell['split']}] {dm.label(cell):48s} default {new['timestep'] * 1e6:.0f} us {100 * new['nrmse']:.3f}% "
              f"missed {new['missed']}/{new['flights']} {new['verdict']} | previous {old['verdict']} {100 * old['nrmse']:.3f}% | 10 vs 2 cm "
              f"{100 * row['reference_gap']:.3f}%", flush=True)
    with (folder / ("rows_quick.jsonl" if args.quick else "rows.jsonl")).open("w") as fh:
        fh.writelines(json.dumps(r) + "\n" for r in rows)

    ok = [r for r in rows if all(x.get("status") == "ok" for x in r["front"] + [r["new"], r["old"]])]
    print(f"\nthe front on the 10 cm grid, {len(ok)} cells (Euler; worst NRMSE, flights missed, verdicts, median cost):")
    for i, dt in enumerate(FRONT):
        worst = max(r["front"][i]["nrmse"] for r in ok)
        missed = sum(r["front"][i]["missed"] for r in ok)
        cost = float(np.median([r["front"][i]["cost"] for r in ok]))
        failed = sum(r["front"][i]["verdict"] != "pass" for r in ok)
        print(f"  {dt * 1e6:5.0f} us  {100 * worst:7.3f}%  {missed:2d} missed  {failed:2d} verdicts failed  {cost:.4f} s/s"
              f"{'   all pass' if worst <= dm.TARGET and missed == 0 and failed == 0 else ''}")
    for key, what in (("new", "the default (10 cm, the rule)"), ("old", "the previous default (2 cm, Euler 125 us)")):
        worst = max(r[key]["nrmse"] for r in ok)
        missed = sum(r[key]["missed"] for r in ok)
        engine_s = sum(r[key]["engine_s"] for r in ok)
        failed = sum(r[key]["verdict"] != "pass" for r in ok)
        print(f"{what}: worst {100 * worst:.3f}% (<= 1%: {'yes' if worst <= dm.TARGET else 'NO'}), "
              f"flights missed {missed}, verdicts failed {failed}, MuJoCo {engine_s:.2f} s over the cells")
    ratio = sum(r["new"]["engine_s"] for r in ok) / sum(r["old"]["engine_s"] for r in ok)
    print(f"MuJoCo cost, the default against the previous one on the same cells: {ratio:.3f}x")
    print(f"the 10 cm road against the 2 cm road, exact references: worst "
          f"{100 * max(r['reference_gap'] for r in ok):.3f}% NRMSE")
    bench_engine.iso_road_cost(repeats=3)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
