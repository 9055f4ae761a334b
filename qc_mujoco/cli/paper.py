"""``qc-mujoco paper``: the paper's ICE-vs-EV analysis (qc_mujoco.analyses.paper) as a report."""

from __future__ import annotations

import dataclasses
import os
import time

from qc_mujoco.fileio import files, resources
from qc_mujoco.analyses import paper
from qc_mujoco.cli import add_pipeline_options, pipeline_options
from qc_mujoco.errors import QcError
from qc_mujoco.analyses.paper.config import all_cores
from qc_mujoco.fileio.report import check_out_dir
from qc_mujoco.pipeline import cluster

DEFAULT_OUT = os.path.join("out", "paper")
# Free space checked before the analysis: --quick's report measured 6.1 MB (10 PNGs, a 4.6 MB
# data.json), the full one adds Bode points, roads and masses; generous, as in cli.validate.
REPORT_BYTES = 40e6


def register(add_parser) -> None:
    p = add_parser(
        description="Reproduce Kulkarni et al. (2017) for the ICE and the EV with the exact linear reference "
                    "and MuJoCo: Table 2 and derived constants, the step responses of Figures 5-10, the Bode "
                    "plot of Figure 11, every claim checked with numbers, and beyond the paper ISO 2631-1 "
                    "comfort, road holding and working space on seeded ISO 8608 roads and over an "
                    "unsprung-mass sweep, each MuJoCo run graded (pass / fail) against the exact contact "
                    "reference, whose tyre can leave the road, with the linear model beside it. Writes "
                    "DIR/report.md, PNG figures and DIR/data.json.",
    )
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR", help=f"report folder [default: {DEFAULT_OUT}]")
    p.add_argument("--jobs", type=int, default=None, metavar="N",
                   help=f"worker processes (the local cluster's size; --workers' former name) [default: every "
                        f"core ({all_cores()} here); {paper.QUICK.jobs}, this process, with --quick]")
    p.add_argument("--quick", action="store_true",
                   help=f"a quick look at every part: {len(paper.QUICK.sine_freqs_hz)} Bode points, "
                        f"{len(paper.QUICK.road_classes) * len(paper.QUICK.speeds)} road of "
                        f"{paper.QUICK.road_duration:g} s, {len(paper.QUICK.sweep_masses)} swept masses on the "
                        f"{'/'.join(v.upper() for v in paper.QUICK.sweep_vehicles)} body (seconds, not minutes)")
    add_pipeline_options(p)
    p.set_defaults(func=run)


def run(args) -> int:
    out = check_out_dir(args.out)  # a bad --out fails now, not after minutes of work
    resources.check_free_space(out.parent, REPORT_BYTES, what="the report",
                               hint="free some space or give another --out")
    if args.jobs is not None and args.jobs < 1:
        raise QcError(f"--jobs must be at least 1, got {args.jobs}")
    if args.jobs is not None and args.workers is not None and args.jobs != args.workers:
        raise QcError(f"--jobs is --workers' former name: give one of them, got {args.jobs} and {args.workers}")
    options = pipeline_options(args)
    workers = options.pop("workers")
    workers = args.jobs if workers is None else workers
    config = paper.QUICK if args.quick else paper.FULL
    if workers is not None:
        config = dataclasses.replace(config, jobs=workers)
    elif cluster.scheduler_address(args.scheduler) is None and config.jobs < all_cores():
        workers = config.jobs  # --quick: this process
    cluster.check_workers(workers, args.scheduler)
    start = time.perf_counter()
    # SIGTERM unwinds as Ctrl-C does (workers stopped, no partial report, exit 130; rerun resumes).
    with files.terminate_as_interrupt():
        analysis = paper.analyse(config, progress=not args.no_progress, workers=workers, **options)
        path = paper.write_report(analysis, args.out, cache=options["cache"])
    print(paper.format_summary(analysis))
    print(f"\nreport: {path}  ({time.perf_counter() - start:.0f} s)")
    return 0
