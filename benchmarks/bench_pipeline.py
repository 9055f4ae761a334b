"""validate + paper on the task executor (issue 16, item 1): cold (an empty cache), warm
(the same commands again, nothing changed: every task from the cache) and, for comparison,
the old code's cold time (a checkout of it given with --old, e.g. a git worktree of main).

Run from the repository root:  python benchmarks/bench_pipeline.py [--full] [--old DIR]

Each command runs end to end from the command line in a fresh interpreter (imports, the
local cluster's start and the report's figures included), with XDG_CACHE_HOME pointed at a
new temporary folder, so the cache starts empty and nothing of the user's is touched. Per
run it prints the command's wall time and the analysis' own (validate --json's timing_s.total,
paper's wall_s.total); the last lines are the targets: warm validate + paper at most
WARM_TARGET_S together, and cold no slower than the old code's. Exits 1 if one is missed.
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
WARM_TARGET_S = 5.0  # issue 16: validate + paper a second time, everything from the cache


def run(command: list, *, code: pathlib.Path, env: dict, out: pathlib.Path) -> tuple[float, float]:
    """(the command's wall time [s], the analysis' own [s]) of ``qc-mujoco COMMAND --out out``."""
    validate = command[0] == "validate"
    args = [sys.executable, "-m", "qc_mujoco", *command, "--out", str(out), *(["--json"] if validate else [])]
    start = time.perf_counter()
    done = subprocess.run(args, cwd=code, env={**env, "PYTHONPATH": str(code)}, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode not in (0, 1):  # 1: validate ran and a check failed
        raise SystemExit(f"{' '.join(command)} in {code} failed ({done.returncode}):\n{done.stderr[-2000:]}")
    if validate:
        inner = json.loads(done.stdout)["timing_s"]["total"]
    else:
        inner = json.loads((out / "data.json").read_text())["wall_s"]["total"]
    return wall, inner


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--full", action="store_true", help="the full matrix and analysis (minutes each)")
    parser.add_argument("--old", type=pathlib.Path, default=None, help="a checkout of the old code to compare with")
    args = parser.parse_args()
    quick = [] if args.full else ["--quick"]
    commands = [["validate", *quick], ["paper", *quick]]
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        env = {**os.environ, "XDG_CACHE_HOME": str(tmp / "xdg")}
        env.pop("DASK_SCHEDULER_ADDRESS", None)
        for phase in ("cold", "warm"):
            for cmd in commands:
                rows[(phase, cmd[0])] = run(cmd, code=ROOT, env=env, out=tmp / f"{phase}-{cmd[0]}")
        if args.old is not None:
            for cmd in commands:
                rows[("old", cmd[0])] = run(cmd, code=args.old.resolve(), env=env, out=tmp / f"old-{cmd[0]}")
    print(f"{'run':<6} {'command':<10} {'wall [s]':>9} {'analysis [s]':>13}   ({'full' if args.full else 'quick'})")
    for (phase, name), (wall, inner) in rows.items():
        print(f"{phase:<6} {name:<10} {wall:9.1f} {inner:13.2f}")
    total = {p: sum(rows[(p, c[0])][0] for c in commands) for p in ("cold", "warm", "old") if (p, "paper") in rows}
    ok = total["warm"] <= WARM_TARGET_S
    print(f"warm validate + paper: {total['warm']:.1f} s (target <= {WARM_TARGET_S:g} s): {'met' if ok else 'MISSED'}")
    if "old" in total:
        fast = total["cold"] <= total["old"]
        print(f"cold validate + paper: {total['cold']:.1f} s, old code {total['old']:.1f} s: "
              f"{'no slower' if fast else 'SLOWER'}")
        ok = ok and fast
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
