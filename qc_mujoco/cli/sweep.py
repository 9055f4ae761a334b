"""``qc-mujoco sweep SPEC.toml --out DIR`` (Parquet results, resumable) and ``sweep report DIR``."""

from __future__ import annotations

import argparse

from qc_mujoco.cli import add_pipeline_options, pipeline_options
from qc_mujoco.errors import QcError

EPILOG = """examples:
  qc-mujoco sweep spec.toml --out out/sweep                 # a local cluster, or this process if small
  qc-mujoco sweep spec.toml --out out/sweep --scheduler tcp://host:8786
  qc-mujoco sweep report out/sweep                          # out/sweep/report/report.md, results.csv
"""


def register(add_parser) -> None:
    p = add_parser(
        description="Run every run of a sweep spec (TOML: scenario, [grid], [fixed], [random]) on a Dask "
                    "cluster (or in this process, on every core, for a grid too small to pay for one), each "
                    "graded against the exact reference, one Parquet row per run in DIR/results/. "
                    "The same command on the same DIR runs only what is not stored yet; a run already in the "
                    "run cache (another sweep's, a study's) is read back. "
                    "`qc-mujoco sweep report DIR` writes DIR/report/ (Markdown, PNG, CSV).",
        epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("spec", metavar="SPEC.toml | report", help="the sweep spec, or 'report' followed by DIR")
    p.add_argument("dir", nargs="?", metavar="DIR", help="(report only) the sweep folder")
    p.add_argument("--out", metavar="DIR", help="sweep folder: results/ and spec.toml go here")
    add_pipeline_options(p)
    p.add_argument("--chunk-size", type=int, metavar="N",
                   help="runs per Dask task, every task [default: ~4 tasks per worker, <= 16, smaller at the end]")
    p.add_argument("--retry-failed", action="store_true", help="run again the runs stored as failed")
    p.add_argument("--metric", default=None, metavar="COLUMN",
                   help="(report) the metric plotted against each axis [default: worst_displacement_nrmse]")
    p.add_argument("--pareto", default=None, metavar="X,Y",
                   help="(report) two metrics to minimise for the Pareto front "
                        "[default: engine_wall_time_s,worst_displacement_nrmse]")
    p.set_defaults(func=run)


def run(args) -> int:
    if args.spec == "report":
        return _report(args)
    if args.dir is not None:
        raise QcError(f"unexpected argument {args.dir!r} (did you mean --out {args.dir}?)")
    if not args.out:
        raise QcError("--out DIR is required: the folder the results go to")
    if args.chunk_size is not None and args.chunk_size < 1:
        raise QcError(f"--chunk-size must be at least 1, got {args.chunk_size}")
    from qc_mujoco.fileio import files
    from qc_mujoco.pipeline import cache, cluster
    from qc_mujoco.analyses.sweep import driver, spec, store

    store.check_name(args.out, what="--out")
    cluster.check_workers(args.workers, args.scheduler)
    sweep_spec = spec.load_spec(args.spec)
    # Every run checked and the folder checked, nothing created: before any cluster starts.
    configs = driver.check(sweep_spec, args.out, create=False, progress=not args.no_progress)
    options = pipeline_options(args)
    cache.open_cache(options["cache"])  # a bad --cache is refused before the sweep folder is written
    from qc_mujoco.recording import pandas_hidden  # the parts' arrays need no pandas (0.3-0.5 s)

    with files.terminate_as_interrupt(), pandas_hidden():
        o = driver.run_sweep(sweep_spec, args.out, chunk_size=args.chunk_size, retry_failed=args.retry_failed,
                             progress=not args.no_progress, configs=configs, **options)
    lines = [f"sweep: {o.total} runs in {o.out}/results: {o.skipped} already stored, {o.ran} run now "
             f"({o.failed} failed) in {o.wall_time_s:.1f} s, up to {o.chunk_size} per task"
             + (f" ({o.where})" if o.where and o.where != "cache" else ""),
             o.cached and f"  {o.cached} of them read from the run cache",
             o.retried and f"  {o.retried} failed runs were run again (--retry-failed)",
             o.failed and "  failed runs keep their error in the 'error' column; rerun them with "
                          "--retry-failed",
             f"  report: qc-mujoco sweep report {o.out}"]
    print("\n".join(line for line in lines if line))
    return 0


def _report(args) -> int:
    if not args.dir:
        raise QcError("sweep report needs DIR: qc-mujoco sweep report DIR")
    from qc_mujoco.analyses.sweep import report

    pareto = tuple(s.strip() for s in args.pareto.split(",")) if args.pareto else None
    if pareto is not None and len(pareto) != 2:
        raise QcError(f"--pareto expects X,Y (two metric columns), got {args.pareto!r}")
    path = report.write_report(args.dir, metric=args.metric, pareto=pareto, what="sweep report")
    print(f"report: {path}\n  table: {path.parent.parent / report.CSV_NAME}")
    return 0
