"""``qc-mujoco validate``: run the validation matrix, write the report, print the summary."""

from __future__ import annotations

import argparse
import json
import textwrap
from pathlib import Path

from qc_mujoco.fileio import files, resources
from qc_mujoco.analyses import validation
from qc_mujoco.cli import Formatter, add_pipeline_options, pipeline_options
from qc_mujoco.fileio.report import Report, check_out_dir
from qc_mujoco.pipeline import cluster
from qc_mujoco.pipeline.cache import open_cache

DEFAULT_OUT = "out/validate"
# Free space checked before the matrix runs: --quick's report measured 1.9 MB (7 PNGs, a 0.56 MB
# data.json), the full one has more points; generous, as a full disk at the end costs the run.
REPORT_BYTES = 20e6
EXIT_PASS, EXIT_FAIL = 0, 1  # 2 (bad input) is the command line's, for any QcError

EPILOG = """\
exit status:
  0  every check passed
  1  a check failed (the summary, and --json's "failed", name it)
  2  bad input (for example an --out that is a file, or a disk without room for the
     report), one line on stderr
"""


def register(add_parser) -> None:
    p = add_parser(
        description=textwrap.fill(
            "Run the validation matrix (integrator convergence, MuJoCo's linearised modes, the engine's frequency "
            "response, an agreement map over the pothole at its default settings graded against the exact contact "
            "reference, with bump and rebound stops, contact convergence, sanity checks) and write a report "
            "(report.md, PNG figures, data.json) to --out.", width=79),
        epilog=EPILOG, formatter_class=Formatter,
    )
    p.add_argument("--quick", action="store_true",
                   help=f"the smaller matrix ('{validation.QUICK.name}': fewer timesteps, pothole cells and "
                        f"multisine periods) for a first look; without it the '{validation.FULL.name}' matrix")
    p.add_argument("--out", default=DEFAULT_OUT, metavar="DIR", help="report folder (replaced whole)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the summary table")
    add_pipeline_options(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    return execute(validation.QUICK if args.quick else validation.FULL, Path(args.out), as_json=args.json,
                   progress=not args.no_progress, **pipeline_options(args))


def execute(config: validation.Config, out: Path, *, as_json: bool = False, progress: bool = True,
            scheduler: str | None = None, workers: int | None = None, cache=False) -> int:
    """Run ``config``, write its report to ``out``, print the summary (or JSON): 0 (all passed) or 1."""
    out = Path(out)
    cluster.check_workers(workers, scheduler)
    folder = check_out_dir(out)  # a bad --out fails now, not after the matrix
    resources.check_free_space(folder.parent, REPORT_BYTES, what="the report",
                               hint="free some space or give another --out")
    title = f"qc-mujoco validation ({config.name})"
    with files.terminate_as_interrupt(), Report(out, title, cache=open_cache(cache), workers=workers) as report:
        result = validation.run_matrix(config, progress=progress, scheduler=scheduler, workers=workers, cache=cache)
        data = validation.to_dict(result)
        data["report"] = str(out / "report.md")
        validation.write_report(report, result, data)
    if as_json:
        print(json.dumps(data, indent=1, allow_nan=False))
    else:
        print(validation.format_summary(result, out))
    return EXIT_PASS if result.passed else EXIT_FAIL
