"""``qc-mujoco study NAME --out DIR [--quick]``: a shipped study (its sweeps on the one
executor, then its analysis and report in DIR/report/)."""

from __future__ import annotations

import argparse
import importlib

from qc_mujoco.cli._options import add_pipeline_options, pipeline_options
from qc_mujoco.errors import UnknownNameError
from qc_mujoco.analyses.studies import STUDIES


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "study", help="run a shipped study: settings (which MuJoCo settings to trust) or ev-retune",
        description="Run a shipped study's sweeps on Dask or in this process (resumable: the same command on "
                    "the same DIR runs only what is missing; runs in the run cache are read back) and write its report to DIR/report/. Studies: "
                    + ", ".join(STUDIES) + ".",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    add_arguments(p)
    p.set_defaults(func=run)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("name", metavar="NAME", help=f"one of: {', '.join(STUDIES)}")
    p.add_argument("--out", required=True, metavar="DIR", help="study folder (sweeps/ and report/ go here)")
    p.add_argument("--quick", action="store_true", help="the reduced grid (under 2 minutes on 2 cores)")
    add_pipeline_options(p)


def run(args) -> int:
    if args.name not in STUDIES:
        raise UnknownNameError("study", args.name, STUDIES)
    from qc_mujoco.fileio import files
    from qc_mujoco.pipeline import cache, cluster
    from qc_mujoco.analyses.sweep import folder

    out = folder.check_name(args.out, what="--out")
    cluster.check_workers(args.workers, args.scheduler)
    study = importlib.import_module(STUDIES[args.name])
    study.load(args.quick)  # every spec checked before any cluster starts
    options = pipeline_options(args)
    cache.open_cache(options["cache"])  # a bad --cache is refused before the study folder is written
    with files.terminate_as_interrupt():
        path = study.run(out, quick=args.quick, progress=not args.no_progress, **options)
    print(f"study {args.name}{' (quick)' if args.quick else ''}: report {path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run ``qc-mujoco study ...`` with ``argv`` (for tests and scripts): the exit status."""
    from qc_mujoco import cli

    return cli.main(["study", *(argv or [])])
