"""What several subcommands share: the run cache and executor options, and a help formatter.
Imports nothing heavy."""

from __future__ import annotations

import argparse


class Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults shown after each option; the epilog's layout kept as written."""


def add_cache_options(p, *, cache_help: str, no_cache_help: str) -> None:
    """--cache DIR | --no-cache, with each command's own help (the default is appended)."""
    cached = p.add_mutually_exclusive_group()
    cached.add_argument("--cache", metavar="DIR", help=f"{cache_help} [default: the user's cache folder, "
                                                       "which `qc-mujoco cache info` names]")
    cached.add_argument("--no-cache", action="store_true", help=no_cache_help)


def cache_option(args: argparse.Namespace):
    """``cache=`` of qc.run and the executor: False (--no-cache), True (the default folder) or DIR."""
    return False if args.no_cache else True if args.cache is None else args.cache


def add_pipeline_options(p) -> None:
    """--scheduler, --workers, --cache DIR, --no-cache and --no-progress."""
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler (tcp://host:8786) [default: Dask's configured "
                        "scheduler-address / DASK_SCHEDULER_ADDRESS, else a local cluster, or this process for "
                        "work too small to pay for one]")
    p.add_argument("--workers", type=int, metavar="N", help="local cluster size [default: one per CPU]")
    add_cache_options(p, cache_help="cache folder: every finished task is kept, so a rerun (after a change "
                                    "elsewhere, or an interruption) reads it back",
                      no_cache_help="compute everything; read and store nothing")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def pipeline_options(args: argparse.Namespace) -> dict:
    """The executor's keyword arguments from add_pipeline_options' options."""
    return {"scheduler": args.scheduler, "workers": args.workers, "cache": cache_option(args)}
