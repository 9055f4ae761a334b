"""``qc-mujoco study NAME --out DIR [--quick]``: a shipped study's sweeps on the one executor, then
its report in DIR/report/ (``study engines [--engines A,B]``: the engines under test)."""

from __future__ import annotations

import argparse
import importlib

from qc_mujoco.cli import add_pipeline_options, pipeline_options
from qc_mujoco.errors import QcError, UnknownNameError
from qc_mujoco.analyses.studies import STUDIES


def register(add_parser) -> None:
    p = add_parser(
        description="Run a shipped study's sweeps on Dask or in this process (resumable: the same command on "
                    "the same DIR runs only what is missing; runs in the run cache are read back) and write "
                    "its report to DIR/report/. Studies: " + ", ".join(STUDIES) + ".",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("name", metavar="NAME", help=f"one of: {', '.join(STUDIES)}")
    p.add_argument("--out", required=True, metavar="DIR", help="study folder (sweeps/ and report/ go here)")
    p.add_argument("--quick", action="store_true", help="the reduced grid (under 2 minutes on 2 cores; "
                                                        "engines with MJX: under 5)")
    p.add_argument("--engines", metavar="A,B", help="(engines) the engines to run [default: each one "
                                                   "installed; Warp on a CPU only if named]")
    add_pipeline_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    if args.name not in STUDIES:
        raise UnknownNameError("study", args.name, STUDIES)
    if args.engines is not None and args.name != "engines":
        raise QcError(f"--engines applies to study engines, not {args.name}")
    from qc_mujoco.fileio import files
    from qc_mujoco.pipeline import cache, cluster
    from qc_mujoco.analyses.sweep import store

    out = store.check_name(args.out, what="--out")
    cluster.check_workers(args.workers, args.scheduler)
    study = importlib.import_module(STUDIES[args.name])
    extra = {"engines": args.engines} if args.name == "engines" else {}
    study.load(args.quick, **extra)  # every spec checked before any cluster starts
    options = pipeline_options(args)
    cache.open_cache(options["cache"])  # a bad --cache is refused before the study folder is written
    with files.terminate_as_interrupt():
        path = study.run(out, quick=args.quick, progress=not args.no_progress, **extra, **options)
    print(f"study {args.name}{' (quick)' if args.quick else ''}: report {path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run ``qc-mujoco study ...`` with ``argv`` (for tests and scripts): the exit status."""
    from qc_mujoco import cli

    return cli.main(["study", *(argv or [])])
