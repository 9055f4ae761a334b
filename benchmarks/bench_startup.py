"""Start-up and the default run's wall time: this tree against another (an older checkout),
measured side by side in one run.

Run from the repository root:  python benchmarks/bench_startup.py [--old DIR] [--new DIR] [--repeats N]

Each measurement is a fresh interpreter (this one's Python) with PYTHONPATH set to the tree
it measures, so that its qc_mujoco and linear_ref are the ones imported; every row runs the
old tree and the new one alternately, repeat after repeat, so that a loaded machine slows
both alike. Times are wall clock, the best of the repeats:
  version        ``python -m qc_mujoco --version``: starting the command alone
  import + run   ``import qc_mujoco as qc; qc.run`` (the API's import, resolving the name)
  run --no-cache ``python -m qc_mujoco run --no-cache`` (the default scenario, its
                 recording written to a temporary folder): what a user waits for
  run (fresh)    ``python -m qc_mujoco run``, the default command as typed, on an empty run
                 cache (a new folder each repeat): issue 17's target, at most 1.0 s
  run (cache)    the same, the run cache filled by the first repeat (a run read back)
The last column is new / old. --new defaults to this tree; without --old, only it is measured;
--rows picks rows by name (default: all). Python's bytecode caching is as in this shell
(PYTHONDONTWRITEBYTECODE=1 makes every run compile qc_mujoco's and linear_ref's sources, about
0.3 s); --cached-bytecode lets the measured interpreters cache it in a folder of their own
(PYTHONPYCACHEPREFIX), filled by one untimed run of each row first, as for an installed package.
--median adds each tree's median wall time over the repeats. The first line gives the machine's
speed at the time (a fixed loop alone and two at once), by which rows measured at other times compare. --cpu adds each tree's user + system CPU seconds (best of the repeats): `run` overlaps Rerun's
import and the settings ladder with its rollouts on threads, so its wall time falls below its CPU
time only where a core is free (on a machine kept busy by other work the two are alike).
"""

from __future__ import annotations

import argparse
import os
import pathlib
import resource
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
REPEATS = 3  # best of
ROWS = {
    "version": ["-m", "qc_mujoco", "--version"],
    "import + run": ["-c", "import qc_mujoco as qc; qc.run"],
    "run --no-cache": ["-m", "qc_mujoco", "run", "--no-cache"],
    "run (fresh)": ["-m", "qc_mujoco", "run"],
    "run (cache)": ["-m", "qc_mujoco", "run"],
}
FRESH = "run (fresh)"  # the row whose cache folder is new at every repeat


def wall(tree: pathlib.Path, args: list[str], scratch: pathlib.Path, cache: str = "cache",
         pycache: pathlib.Path | None = None) -> tuple[float, float]:
    """Wall and CPU (user + system) seconds of one fresh interpreter for ``args`` with ``tree``
    first on its path, run in ``scratch`` (recordings go to scratch/out/recordings, the cache to scratch/<cache>);
    ``pycache``: its bytecode cached there."""
    env = dict(os.environ, PYTHONPATH=str(tree), XDG_CACHE_HOME=str(scratch / cache))
    if pycache is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = str(pycache)
    before, start = resource.getrusage(resource.RUSAGE_CHILDREN), time.perf_counter()
    subprocess.run([sys.executable, *args], cwd=scratch, env=env, check=True, stdout=subprocess.DEVNULL)
    seconds, after = time.perf_counter() - start, resource.getrusage(resource.RUSAGE_CHILDREN)
    return seconds, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


LOOP = "def f():\n    x = 0\n    for i in range(3_000_000):\n        x += i * i\nf()"  # a fixed loop: the machine's speed


def machine_speed() -> tuple[float, float]:
    """Wall seconds of LOOP in a fresh interpreter alone, and the slower of two run at once: a shared
    machine's speed changes by the hour (here, without the interpreter's start, 0.15 s alone and 0.28 s
    two at once at 03:53, 0.30 s both at 04:58), and with it every row below, old and new alike."""
    args = [sys.executable, "-c", LOOP]

    def timed(n: int) -> float:
        start = time.perf_counter()
        procs = [subprocess.Popen(args) for _ in range(n)]
        for p in procs:
            p.wait()
        return time.perf_counter() - start

    return min(timed(1) for _ in range(3)), min(timed(2) for _ in range(3))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--old", type=pathlib.Path, help="the tree to compare with (a checkout's root)")
    ap.add_argument("--new", type=pathlib.Path, default=ROOT, help="the tree measured [default: this one]")
    ap.add_argument("--repeats", type=int, default=REPEATS)
    ap.add_argument("--rows", nargs="+", choices=ROWS, default=list(ROWS), metavar="ROW", help="rows to measure")
    ap.add_argument("--cached-bytecode", action="store_true", help="let the interpreters cache their bytecode")
    ap.add_argument("--cpu", action="store_true", help="also print each tree's CPU seconds (user + system)")
    ap.add_argument("--median", action="store_true", help="also print each tree's median wall time")
    args = ap.parse_args()
    trees = {"new": args.new.resolve()} if args.old is None else {"old": args.old.resolve(), "new": args.new.resolve()}
    alone, two = machine_speed()
    print(f"machine now: a fixed loop {alone:.2f} s alone, {two:.2f} s two at once (interpreter start included)")
    print(f"{'':16}" + "".join(f"{name:>10}" for name in trees) + ("  new/old" if len(trees) == 2 else "")
          + ("".join(f"{name + ' med':>10}" for name in trees) if args.median else "")
          + ("".join(f"{name + ' cpu':>10}" for name in trees) if args.cpu else ""))
    with tempfile.TemporaryDirectory() as tmp:
        scratch = {name: pathlib.Path(tmp) / name for name in trees}
        for folder in scratch.values():
            folder.mkdir()
        pycache = pathlib.Path(tmp) / "pycache" if args.cached_bytecode else None
        for row in args.rows:
            walls = {name: [] for name in trees}
            cpu = {name: float("inf") for name in trees}
            if pycache is not None:  # compiles what the row imports (every row's cache is warm after)
                for name, tree in trees.items():
                    wall(tree, ROWS[row], scratch[name], "warm-up-cache", pycache)
            for k in range(args.repeats):
                for name, tree in trees.items():
                    cache = f"fresh-cache-{k}" if row == FRESH else "cache"
                    seconds, used = wall(tree, ROWS[row], scratch[name], cache, pycache)
                    walls[name].append(seconds)
                    cpu[name] = min(cpu[name], used)
            best = {name: min(w) for name, w in walls.items()}
            line = f"{row:16}" + "".join(f"{best[name]:9.2f}s" for name in trees)
            if len(trees) == 2:
                line += f"  {best['new'] / best['old']:7.2f}"
            if args.median:
                line += "".join(f"{statistics.median(walls[name]):9.2f}s" for name in trees)
            if args.cpu:
                line += "".join(f"{cpu[name]:9.2f}s" for name in trees)
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
