"""The ``qc-mujoco`` command line: one subcommand per module in qc_mujoco.cli.

What every subcommand shares lives here: one-line errors (exit 2), negative numbers in any
notation (``--force -1e3``), output that ends in one line, not a traceback, when stdout
cannot take it (a closed pipe, a full device; --help and --version included), a full disk
or a file name too long in one line, and Ctrl-C in one line ("interrupted", exit 130) from
the moment :func:`main` is called, while the heavy libraries are still being imported too.

Nothing heavy is imported at module level: the subcommand's module (and with it MuJoCo,
NumPy, linear_ref) is imported inside :func:`main`, where Ctrl-C is caught.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import signal
import sys
import threading

from qc_mujoco.version import __version__

# Subcommands in the order --help lists them; each names a module in qc_mujoco.cli,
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
    "cache": "show or empty the run cache: 'cache info' or 'cache clear' [--cache DIR]",
}

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


def build_parser(only: str | None = None, *, stand_ins: bool = False) -> argparse.ArgumentParser:
    """The full parser; with ``only``, that subcommand's real parser and a one-line stand-in
    for each of the others (enough for parsing ``only``'s arguments, nothing imported); with
    ``stand_ins``, stand-ins only (``qc-mujoco --help`` and ``--version``: no command module,
    MuJoCo or SciPy imported)."""
    parser = argparse.ArgumentParser(
        prog="qc-mujoco",
        description="Validate MuJoCo quarter-car simulations against exact references (linear, and with a tyre that can leave the road).",
    )
    parser.add_argument("--version", action="version", version=f"qc-mujoco {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, summary in SUBCOMMANDS.items():
        if not stand_ins and (only is None or name == only):
            importlib.import_module(f"qc_mujoco.cli.{name}").register(subparsers)
        else:
            subparsers.add_parser(name, help=summary, add_help=False)
    return parser


def _subcommand(argv: list[str]) -> str | None:
    """The subcommand named in ``argv`` (its first token that is not an option), if any."""
    for token in argv:
        if not token.startswith("-"):
            return token if token in SUBCOMMANDS else None
    return None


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


# OSErrors that are never a bug but the user's disk or names: reported in one line, exit 2.
USER_OS_ERRORS = {errno.ENOSPC: "no space left on the device", errno.EDQUOT: "disk quota exceeded",
                  errno.ENAMETOOLONG: "a file name is too long"}


def _user_errors() -> tuple[type[BaseException], ...]:
    """QcError: bad names, files, time steps; ParameterError: a non-physical parameter.
    Imported when an exception is being matched, not at module level (linear_ref pulls in
    NumPy and SciPy)."""
    from linear_ref import ParameterError
    from qc_mujoco.errors import QcError

    return QcError, ParameterError


def _os_error_line(exc: OSError) -> str:
    """"no space left on the device: 'PATH'" (the path cut to 200 characters)."""
    reason = USER_OS_ERRORS[exc.errno]
    if not exc.filename:
        return reason
    name = os.fsdecode(exc.filename) if isinstance(exc.filename, bytes) else str(exc.filename)
    return f"{reason}: {name[:200]!r}{'...' if len(name) > 200 else ''}"


class _SigintWatch:
    """While active, SIGINT does what Python's own handler does (raise KeyboardInterrupt)
    and is remembered: Ctrl-C during the import of a C extension can surface as another
    error (pybind11's "ImportError: initialization failed" around MuJoCo), which is then
    known to be the interrupt. Where SIGINT is ignored (a background job) or handled by the
    caller, or outside the main thread, nothing is changed."""

    def __init__(self):
        self.seen = False
        self._previous = None
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self._previous = signal.signal(signal.SIGINT, self._handler)

    def _handler(self, signum, frame):
        self.seen = True
        raise KeyboardInterrupt

    def restore(self) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
            self._previous = None


def main(argv: list[str] | None = None) -> int:
    """Run the command line with ``argv`` (default: ``sys.argv[1:]``); returns the exit
    status: the subcommand's, 2 for bad input or output that cannot be written, 130 when
    interrupted (Ctrl-C, or SIGTERM where a command turns it into an interrupt)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    command = _subcommand(argv)
    prog = f"qc-mujoco {command}" if command else "qc-mujoco"
    watch = _SigintWatch()
    real_stdout = sys.stdout
    sys.stdout = _GuardedStdout(real_stdout)
    try:
        code = _dispatch(argv)
        sys.stdout.flush()  # a full device or a closed pipe shows here, not at exit
        return code
    except (KeyboardInterrupt, Exception) as exc:  # SystemExit (--help, usage errors) passes
        outcome = _outcome(exc, interrupted=watch.seen)
        if outcome is None:
            raise  # a bug: its traceback is kept
        message, code = outcome
        if isinstance(exc, StdoutError):
            _silence_stdout()
        if code == EXIT_INTERRUPTED:
            _forget_unhandled_interrupt()
        print(f"{prog}: {message}", file=sys.stderr)
        return code
    finally:
        sys.stdout = real_stdout
        watch.restore()


def _forget_unhandled_interrupt() -> None:
    """Make the interpreter exit with the status returned (130), not by SIGINT.

    CPython remembers a KeyboardInterrupt that ended any code it ran through its PyRun API
    (``unhandled_keyboard_interrupt``) and, at exit, kills itself with SIGINT instead of
    exiting with the status given. MuJoCo's bindings run such code while they are imported,
    so Ctrl-C there would end the process by the signal (-2 to a parent, whatever main
    returned). The flag is cleared by the next code run through that API: an empty
    statement. Elsewhere than CPython nothing is done."""
    try:
        import ctypes

        ctypes.pythonapi.PyRun_SimpleStringFlags(b"pass", None)
    except (ImportError, AttributeError, OSError):
        pass


def _outcome(exc: BaseException, *, interrupted: bool) -> tuple[str, int] | None:
    """The one line (after "qc-mujoco COMMAND: ") and exit status that end the command on
    ``exc``, or None where ``exc`` is a bug. ``interrupted``: Ctrl-C was pressed, so any
    error is its consequence."""
    if isinstance(exc, KeyboardInterrupt) or interrupted:  # first: matching it imports nothing
        return "interrupted", EXIT_INTERRUPTED
    if isinstance(exc, StdoutError):
        return f"error: cannot write the output: {exc}", EXIT_BAD_INPUT
    if isinstance(exc, OSError) and exc.errno in USER_OS_ERRORS:
        return f"error: {_os_error_line(exc)}", EXIT_BAD_INPUT
    if isinstance(exc, _user_errors()):
        return f"error: {exc}", EXIT_BAD_INPUT
    return None


def _dispatch(argv: list[str]) -> int:
    """Parse ``argv`` and run its subcommand. --help, --version and a usage error raise
    SystemExit as argparse does, once their text is flushed: a failure to write it is then a
    StdoutError (exit 2), not a silent exit 0."""
    command = _subcommand(argv)
    parser = build_parser(command, stand_ins=command is None)
    argv = join_negative_numbers(parser, argv)
    try:
        args = parser.parse_args(argv)
    except SystemExit:
        sys.stdout.flush()  # raises StdoutError when the help text could not be written
        raise
    if getattr(args, "func", None) is None:
        parser.print_help()
        return EXIT_BAD_INPUT
    from qc_mujoco.sim import library  # after the subcommand's parser: imports MuJoCo

    library.quiet_warnings()
    return int(args.func(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
