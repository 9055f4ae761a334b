"""``qc-mujoco study NAME --out DIR [--quick]``: a shipped study (its sweeps on Dask, then its
analysis and report in DIR/report/)."""

from __future__ import annotations

import argparse
import importlib

from qc_mujoco.errors import UnknownNameError
from qc_mujoco.analyses.studies import STUDIES


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "study", help="run a shipped study: settings (which MuJoCo settings to trust) or ev-retune",
        description="Run a shipped study's sweeps on Dask (resumable: the same command on the same DIR runs "
                    "only what is missing) and write its report to DIR/report/. Studies: "
                    + ", ".join(STUDIES) + ".",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    add_arguments(p)
    p.set_defaults(func=run)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", metavar="NAME", help=f"one of: {', '.join(STUDIES)}")
    p.add_argument("--out", required=True, metavar="DIR", help="study folder (sweeps/ and report/ go here)")
    p.add_argument("--quick", action="store_true", help="the reduced grid (under 2 minutes on 2 cores)")
    p.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler [default: a local cluster]")
    p.add_argument("--workers", type=int, metavar="N", help="local cluster size [default: one per CPU]")
    p.add_argument("--no-progress", action="store_true", help="no progress bars")


def run(args) -> int:
    if args.name not in STUDIES:
        raise UnknownNameError("study", args.name, STUDIES)
    from qc_mujoco.fileio import files
    from qc_mujoco.pipeline import cluster
    from qc_mujoco.analyses.sweep import folder

    out = folder.check_name(args.out, what="--out")
    cluster.check_workers(args.workers, args.scheduler)
    study = importlib.import_module(STUDIES[args.name])
    study.load(args.quick)  # every spec checked before any cluster starts
    with files.terminate_as_interrupt(), cluster.connect(args.scheduler, workers=args.workers) as client:
        path = study.run(out, client=client, quick=args.quick, progress=not args.no_progress)
    print(f"study {args.name}{' (quick)' if args.quick else ''}: report {path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run ``qc-mujoco study ...`` with ``argv`` (for tests and scripts): the exit status."""
    from qc_mujoco import cli

    return cli.main(["study", *(argv or [])])
