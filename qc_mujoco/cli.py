"""The ``qc-mujoco`` command line: one subcommand per module in qc_mujoco.commands.

What every subcommand shares lives here: one-line errors (exit 2), negative numbers in any
notation (``--force -1e3``), and output that ends in one line, not a traceback, when stdout
cannot take it (a closed pipe, a full device).
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from qc_mujoco import __version__
from linear_ref import ParameterError
from qc_mujoco.errors import QcError

# Subcommands in the order --help lists them; each names a module in qc_mujoco.commands,
# with the one-line help that module registers (a test checks they are the same). Only the
# subcommand being run is imported: validate, paper and sweep pull in scipy.signal,
# matplotlib and Dask, which would add a second to every `qc-mujoco run`.
SUBCOMMANDS = {
    "run": "run one scenario in MuJoCo and in the exact reference and compare them",
    "params": "print a vehicle's parameters as a TOML parameter file",
    "linear": "modes and road-step metrics of the exact linear reference",
    "replay": "open a recording (.rrd) in the Rerun viewer",
    "validate": "run the validation matrix and write a report",
    "paper": "reproduce and check the paper's ICE-vs-EV analysis (report with figures)",
    "sweep": "run a sweep spec on Dask (Parquet results, resumable); 'sweep report DIR' to report",
    "study": "run a shipped study: settings (which MuJoCo settings to trust) or ev-retune",
}

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The full parser; with ``only``, that subcommand's real parser and a one-line stand-in
    for each of the others (enough for parsing ``only``'s arguments, nothing imported)."""
    parser = argparse.ArgumentParser(
        prog="qc-mujoco",
        description="Validate MuJoCo quarter-car simulations against exact references (linear, and with a tyre that can leave the road).",
    )
    parser.add_argument("--version", action="version", version=f"qc-mujoco {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, summary in SUBCOMMANDS.items():
        if only is None or name == only:
            importlib.import_module(f"qc_mujoco.commands.{name}").register(subparsers)
        else:
            subparsers.add_parser(name, help=summary, add_help=False)
    return parser


def _subcommand(argv: list[str]) -> str | None:
    """The subcommand named in ``argv`` (its first token that is not an option), if any."""
    for token in argv:
        if not token.startswith("-"):
            return token if token in SUBCOMMANDS else None
    return None


def _quiet_mujoco_warnings() -> None:
    """MuJoCo prints its warnings to stderr and appends them to MUJOCO_LOG.TXT in the working
    folder. The engine reads the same warnings from mjData.warning and turns a divergence
    into a one-line error, so the command line silences the printed copies."""
    import mujoco

    mujoco.set_mju_user_warning(lambda message: None)


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def join_negative_numbers(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """``['run', '--force', '-1e3']`` -> ``['run', '--force=-1e3']``.

    argparse takes a token that starts with '-' for an option unless it looks like a plain
    negative number ('-3', '-0.5'): '-1e3', '-inf' and '-.5e-2' are refused with "expected
    one argument". Joining each option that takes a value with a following number-like
    token makes every notation of a negative number work, as '--force=-1e3' always did.
    """
    sub = next((a for a in parser._actions if isinstance(a, argparse._SubParsersAction)), None)
    out, current = [], parser
    for token in argv:
        if current is parser and sub is not None and token in sub.choices:
            current = sub.choices[token]
            out.append(token)
            continue
        prev = out[-1] if out else ""
        action = current._option_string_actions.get(prev) if prev.startswith("-") and "=" not in prev else None
        if (action is not None and action.nargs is None and action.option_strings
                and token.startswith("-") and _is_number(token)):
            out[-1] = f"{prev}={token}"
        else:
            out.append(token)
    return out


class StdoutError(Exception):
    """Writing to stdout failed (a closed pipe, a full device): reported in one line."""


class _GuardedStdout:
    """sys.stdout, with its write failures marked as StdoutError so that main can tell them
    from every other OSError (which are bugs or belong to files the command writes)."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text):
        try:
            return self._stream.write(text)
        except OSError as exc:
            raise StdoutError(exc.strerror or str(exc)) from exc

    def flush(self):
        try:
            return self._stream.flush()
        except OSError as exc:
            raise StdoutError(exc.strerror or str(exc)) from exc

    def __getattr__(self, name):
        return getattr(self._stream, name)


def _silence_stdout() -> None:
    """After a failed write, point the stdout file descriptor at /dev/null so that the
    interpreter's own flush at exit fails no more (Python's documented BrokenPipeError
    recipe); the buffered text is lost, as it would be anyway."""
    try:
        fd = sys.__stdout__.fileno()
    except (AttributeError, OSError, ValueError):
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_subcommand(argv))
    argv = join_negative_numbers(parser, argv)
    args = parser.parse_args(argv)
    _quiet_mujoco_warnings()
    if getattr(args, "func", None) is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    real_stdout = sys.stdout
    sys.stdout = _GuardedStdout(real_stdout)
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # a full device or a closed pipe shows here, not at exit
        return code
    except (QcError, ParameterError) as exc:
        # QcError: bad names, files, time steps; ParameterError: a non-physical parameter.
        print(f"qc-mujoco {args.command}: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except StdoutError as exc:
        _silence_stdout()
        print(f"qc-mujoco {args.command}: error: cannot write the output: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"qc-mujoco {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        sys.stdout = real_stdout


if __name__ == "__main__":
    raise SystemExit(main())
