"""validate + paper on the task executor (issue 16, item 1): cold (an empty cache), warm
(the same commands again, nothing changed: every task and every figure from the cache) and,
for comparison, the old code's cold time (a checkout of it given with --old, e.g. a git
worktree of main).

Run from the repository root:  python benchmarks/bench_pipeline.py [--quick | --full] [--old DIR]
(--quick, the quick matrices, is the default; --full the full ones, minutes each; --rounds N runs
each cold command N times, old and new alternately, and keeps the fastest).

Each command runs end to end from the command line in a fresh interpreter (imports, the
local cluster's start and the report's figures included), with XDG_CACHE_HOME pointed at a
new temporary folder, so the cache starts empty and nothing of the user's is touched. Per
run it prints the command's wall time and the analysis' own (validate --json's timing_s.total,
paper's wall_s.total); the last lines are the targets: warm validate + paper at most
WARM_TARGET_S together, with outputs identical to the cold run's but for timing (validate's
JSON, both report.md, data.json and every PNG byte for byte), cold no slower than the old
code's, and (--full) cold validate + paper at most COLD_TARGET_S; it names the files in which the
old and the new code's outputs differ. Exits 1 if a target is missed.
"""

from __future__ import annotations

import argparse
import json
import re
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
WARM_TARGET_S = 5.0  # issue 16: validate + paper a second time, everything from the cache
COLD_TARGET_S = 60.0  # issue 17: validate + paper (--full) from an empty cache, on 2 cores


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


# What differs between two runs of a report only by timing: validate's "timing_s", paper's
# "wall_s", the report.md lines that print them, and validate's "report" (the folder's path).
TIMING_KEYS = ("timing_s", "wall_s", "report")
TIMING_LINES = re.compile(r" MuJoCo runs in | s wall time ")


def _without_timing(value):
    if isinstance(value, dict):
        return {k: _without_timing(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [_without_timing(v) for v in value]
    return value


def differences(a: pathlib.Path, b: pathlib.Path) -> list[str]:
    """The files of report folders ``a`` and ``b`` that differ other than by timing."""
    names = sorted({p.name for p in a.iterdir()} | {p.name for p in b.iterdir()})
    out = []
    for name in names:
        x, y = a / name, b / name
        if not (x.is_file() and y.is_file()):
            out.append(name)
        elif name.endswith(".json"):
            if _without_timing(json.loads(x.read_text())) != _without_timing(json.loads(y.read_text())):
                out.append(name)
        elif name.endswith(".md"):
            keep = [[line for line in p.read_text().splitlines() if not TIMING_LINES.search(line)] for p in (x, y)]
            if keep[0] != keep[1]:
                out.append(name)
        elif x.read_bytes() != y.read_bytes():
            out.append(name)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    size = parser.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true", help="the quick matrix and analysis (the default)")
    size.add_argument("--full", action="store_true", help="the full matrix and analysis (minutes each)")
    parser.add_argument("--old", type=pathlib.Path, default=None, help="a checkout of the old code to compare with")
    parser.add_argument("--rounds", type=int, default=1,
                        help="cold runs of each command (with --old, old and new alternately); the fastest kept")
    args = parser.parse_args()
    quick = [] if args.full else ["--quick"]
    commands = [["validate", *quick], ["paper", *quick]]
    codes = [("old", args.old.resolve())] if args.old is not None else []
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        base = {k: v for k, v in os.environ.items() if k != "DASK_SCHEDULER_ADDRESS"}
        env = {**base, "XDG_CACHE_HOME": str(tmp / "xdg")}
        for r in range(args.rounds):  # alternately, so that a busy moment costs both sides alike
            for cmd in commands:
                for phase, code in codes + [("cold", ROOT)]:
                    # The new code's last round fills the cache the warm runs read; every other run starts empty.
                    own = env if (phase, r) == ("cold", args.rounds - 1) else {**base, "XDG_CACHE_HOME": str(
                        tmp / f"xdg-{phase}-{r}")}
                    took = run(cmd, code=code, env=own, out=tmp / f"{phase}-{cmd[0]}")
                    rows[(phase, cmd[0])] = min(rows.get((phase, cmd[0]), took), took)
                    print(f"round {r + 1} {phase:<5} {cmd[0]:<9} wall {took[0]:6.1f} s, analysis {took[1]:6.1f} s",
                          flush=True)
        for cmd in commands:
            rows[("warm", cmd[0])] = run(cmd, code=ROOT, env=env, out=tmp / f"warm-{cmd[0]}")
        differ = [f"{cmd[0]}/{name}" for cmd in commands
                  for name in differences(tmp / f"cold-{cmd[0]}", tmp / f"warm-{cmd[0]}")]
        changed = [f"{cmd[0]}/{name}" for cmd in commands if codes
                   for name in differences(tmp / f"old-{cmd[0]}", tmp / f"cold-{cmd[0]}")]
    print(f"{'run':<6} {'command':<10} {'wall [s]':>9} {'analysis [s]':>13}   ({'full' if args.full else 'quick'}, "
          f"fastest of {args.rounds})")
    for (phase, name), (wall, inner) in sorted(rows.items()):
        print(f"{phase:<6} {name:<10} {wall:9.1f} {inner:13.2f}")
    total = {p: sum(rows[(p, c[0])][0] for c in commands) for p in ("cold", "warm", "old") if (p, "paper") in rows}
    ok = total["warm"] <= WARM_TARGET_S and not differ
    print(f"warm validate + paper: {total['warm']:.1f} s (target <= {WARM_TARGET_S:g} s): "
          f"{'met' if total['warm'] <= WARM_TARGET_S else 'MISSED'}; outputs "
          + (f"DIFFER from the cold run's: {', '.join(differ)}" if differ else "identical to the cold run's but for timing"))
    cold_ok = total["cold"] <= COLD_TARGET_S
    print(f"cold validate + paper: {total['cold']:.1f} s (target <= {COLD_TARGET_S:g} s): "
          f"{'met' if cold_ok else 'MISSED'}" + (f"; old code {total['old']:.1f} s" if "old" in total else ""))
    if "old" in total:
        print("outputs of the old and the new code: " + (f"differ in {', '.join(changed)}" if changed else
                                                          "identical but for timing"))
        ok = ok and total["cold"] <= total["old"]
    return 0 if ok and (cold_ok or not args.full) else 1


if __name__ == "__main__":
    sys.exit(main())
