"""The ``qc-mujoco`` command line: one subcommand per module in qc_mujoco.commands."""

from __future__ import annotations

import argparse
import importlib
import sys

from qc_mujoco import __version__
from linear_ref import ParameterError
from qc_mujoco.errors import QcError

# Subcommands in the order --help lists them; each names a module in qc_mujoco.commands.
SUBCOMMANDS = ("run", "linear", "replay", "validate", "paper")

EXIT_BAD_INPUT = 2


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="qc-mujoco",
        description="Validate MuJoCo quarter-car simulations against an exact linear reference.",
    )
    parser.add_argument("--version", action="version", version=f"qc-mujoco {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMANDS:
        importlib.import_module(f"qc_mujoco.commands.{name}").register(subparsers)
    return parser


def _quiet_mujoco_warnings() -> None:
    """MuJoCo prints its warnings to stderr and appends them to MUJOCO_LOG.TXT in the working
    folder. The engine reads the same warnings from mjData.warning and turns a divergence
    into a one-line error, so the command line silences the printed copies."""
    import mujoco

    mujoco.set_mju_user_warning(lambda message: None)


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _quiet_mujoco_warnings()
    if getattr(args, "func", None) is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    try:
        return int(args.func(args) or 0)
    except (QcError, ParameterError) as exc:
        # QcError: bad names, files, time steps; ParameterError: a non-physical parameter.
        print(f"qc-mujoco {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"qc-mujoco {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
