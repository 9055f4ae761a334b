"""Start-up and the default run's wall time: this tree against another (an older checkout),
measured side by side in one run.

Run from the repository root:  python benchmarks/bench_startup.py [--old DIR] [--new DIR] [--repeats N]

Each measurement is a fresh interpreter (this one's Python) with PYTHONPATH set to the tree
it measures, so that its qc_mujoco and linear_ref are the ones imported; every row runs the
old tree and the new one alternately, repeat after repeat, so that a loaded machine slows
both alike. Times are wall clock, the best of the repeats:
  --version      ``python -m qc_mujoco --version``: starting the command alone
  import + run   ``import qc_mujoco as qc; qc.run`` (the API's import, resolving the name)
  run            ``python -m qc_mujoco run --no-cache`` (the default scenario, its
                 recording written to a temporary folder): what a user waits for
  run (cache)    the same without --no-cache, the run cache in a temporary folder filled by
                 the first repeat: the default command as typed
The last column is new / old. --new defaults to this tree; without --old, only it is measured.
"""

from __future__ import annotations

import argparse
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
REPEATS = 3  # best of
ROWS = {
    "--version": ["-m", "qc_mujoco", "--version"],
    "import + run": ["-c", "import qc_mujoco as qc; qc.run"],
    "run --no-cache": ["-m", "qc_mujoco", "run", "--no-cache"],
    "run (cache)": ["-m", "qc_mujoco", "run"],
}


def wall(tree: pathlib.Path, args: list[str], scratch: pathlib.Path) -> float:
    """Seconds one fresh interpreter takes for ``args`` with ``tree`` first on its path, run
    in ``scratch`` (recordings go to scratch/out/recordings, the cache to scratch/cache)."""
    env = dict(os.environ, PYTHONPATH=str(tree), XDG_CACHE_HOME=str(scratch / "cache"))
    start = time.perf_counter()
    subprocess.run([sys.executable, *args], cwd=scratch, env=env, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--old", type=pathlib.Path, help="the tree to compare with (a checkout's root)")
    ap.add_argument("--new", type=pathlib.Path, default=ROOT, help="the tree measured [default: this one]")
    ap.add_argument("--repeats", type=int, default=REPEATS)
    args = ap.parse_args()
    trees = {"new": args.new.resolve()} if args.old is None else {"old": args.old.resolve(), "new": args.new.resolve()}
    print(f"{'':16}" + "".join(f"{name:>10}" for name in trees) + ("  new/old" if len(trees) == 2 else ""))
    with tempfile.TemporaryDirectory() as tmp:
        scratch = {name: pathlib.Path(tmp) / name for name in trees}
        for folder in scratch.values():
            folder.mkdir()
        for row, cmd in ROWS.items():
            best = {name: float("inf") for name in trees}
            for _ in range(args.repeats):
                for name, tree in trees.items():
                    best[name] = min(best[name], wall(tree, cmd, scratch[name]))
            line = f"{row:16}" + "".join(f"{best[name]:9.2f}s" for name in trees)
            if len(trees) == 2:
                line += f"  {best['new'] / best['old']:7.2f}"
            print(line, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
