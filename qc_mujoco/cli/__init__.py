"""The ``qc-mujoco`` command line, one subcommand per module in qc_mujoco.cli (only the one run is
imported: others pull in matplotlib and Dask, a second more), and what they share: one-line errors
(exit 2; a closed pipe, a full disk, a too long file name included), negative numbers in any notation
(``--force -1e3``), Ctrl-C in one line (exit 130) from :func:`main` on, the pipeline options."""

from __future__ import annotations

import argparse
import contextlib
import errno
import functools
import gc
import importlib
import os
import signal
import sys
import threading

# Subcommands in the order --help lists them, with their help; each module's register(add_parser)
# adds its options to the parser that add_parser(**kwargs) makes with its name and this help.
SUBCOMMANDS = {
    "run": "run one scenario in MuJoCo and in the exact reference and compare them",
    "params": "print a vehicle's parameters as a TOML parameter file",
    "linear": "modes and road-step metrics of the exact linear reference",
    "replay": "open a recording (.rrd) in the Rerun viewer",
    "validate": "run the validation matrix and write a report",
    "paper": "reproduce and check the paper's ICE-vs-EV analysis (report with figures)",
    "sweep": "run a sweep spec on Dask (Parquet results, resumable); 'sweep report DIR' to report",
    "study": "run a shipped study: settings (which MuJoCo settings to trust), ev-retune or engines",
    "cache": "show or empty the run cache: 'cache info' or 'cache clear' [--cache DIR]",
}

EXIT_BAD_INPUT = 2
# ``run`` options after which no recording file is written: the writer is then not started early
# (recording.background.start_early; an abbreviation such as --no-rec only wastes that start).
RECORDING_OFF = frozenset({"--no-recording", "--spawn", "-h", "--help"})
EXIT_INTERRUPTED = 130
# OSErrors that are never a bug but the user's disk or names: reported in one line, exit 2.
USER_OS_ERRORS = {errno.ENOSPC: "no space left on the device", errno.EDQUOT: "disk quota exceeded",
                  errno.ENAMETOOLONG: "a file name is too long"}


def build_parser(only: str | None = None, *, stand_ins: bool = False) -> argparse.ArgumentParser:
    """The parser; ``only``: that subcommand's, a stand-in for each other; ``stand_ins``: stand-ins only."""
    from qc_mujoco.version import __version__  # importlib.metadata: here, where Ctrl-C is caught

    parser = argparse.ArgumentParser(
        prog="qc-mujoco",
        description="Validate MuJoCo quarter-car simulations against exact references (linear, and with a "
                    "tyre that can leave the road).",
    )
    parser.add_argument("--version", action="version", version=f"qc-mujoco {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, summary in SUBCOMMANDS.items():
        if not stand_ins and (only is None or name == only):
            module = importlib.import_module(f"qc_mujoco.cli.{name}")
            module.register(functools.partial(subparsers.add_parser, name, help=summary))
        else:
            subparsers.add_parser(name, help=summary, add_help=False)
    return parser


def _is_number(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def join_negative_numbers(parser: argparse.ArgumentParser, argv: list[str]) -> list[str]:
    """``['run', '--force', '-1e3']`` -> ``['run', '--force=-1e3']``: argparse takes '-1e3',
    '-inf' or '-.5e-2' (unlike '-3') for an option and refuses it ("expected one argument")."""
    sub = next((a for a in parser._actions if isinstance(a, argparse._SubParsersAction)), None)
    out, current = [], parser
    for token in argv:
        if current is parser and sub is not None and token in sub.choices:
            current = sub.choices[token]
            out.append(token)
            continue
        prev = out[-1] if out else ""
        action = current._option_string_actions.get(prev) if "=" not in prev else None
        if (action is not None and action.nargs is None and action.option_strings
                and token.startswith("-") and _is_number(token)):
            out[-1] = f"{prev}={token}"
        else:
            out.append(token)
    return out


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
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler (tcp://host:8786) [default: Dask's configured "
                        "scheduler-address / DASK_SCHEDULER_ADDRESS, else a local cluster, or this process "
                        "for work too small to pay for one]")
    p.add_argument("--workers", type=int, metavar="N", help="local cluster size [default: one per CPU]")
    add_cache_options(p, cache_help="cache folder: every finished task is kept, so a rerun (after a change "
                                    "elsewhere, or an interruption) reads it back",
                      no_cache_help="compute everything; read and store nothing")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def pipeline_options(args: argparse.Namespace) -> dict:
    return {"scheduler": args.scheduler, "workers": args.workers, "cache": cache_option(args)}


class StdoutError(Exception):
    """Writing to stdout failed (a closed pipe, a full device)."""


class _GuardedStdout:
    """sys.stdout, its write failures raised as StdoutError (told from every other OSError)."""

    def __init__(self, stream):
        self._stream = stream

    def _guarded(self, method, *args):
        try:
            return method(*args)
        except OSError as exc:
            raise StdoutError(exc.strerror or str(exc)) from exc

    def __getattr__(self, name):  # write and flush guarded, the rest the stream's own
        attr = getattr(self._stream, name)
        return functools.partial(self._guarded, attr) if name in ("write", "flush") else attr


def _silence_stdout() -> None:
    """stdout's descriptor onto /dev/null: the flush at exit fails no more (BrokenPipeError recipe)."""
    try:
        fd = sys.__stdout__.fileno()
    except (AttributeError, OSError, ValueError):
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


class _SigintWatch:
    """While active, SIGINT raises KeyboardInterrupt, as Python's handler does, and is
    remembered: Ctrl-C while a C extension is imported can surface as another error
    (pybind11's "ImportError: initialization failed" around MuJoCo). Nothing is changed where
    SIGINT is ignored or handled by the caller, or outside the main thread."""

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
    """The exit status of ``argv`` (default ``sys.argv[1:]``): the subcommand's, 2 for bad input or
    unwritable output, 130 when interrupted (Ctrl-C, or SIGTERM where a command makes it one)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    token = next((t for t in argv if not t.startswith("-")), None)
    command = token if token in SUBCOMMANDS else None
    watch = _SigintWatch()
    real_stdout, sys.stdout = sys.stdout, _GuardedStdout(sys.stdout)
    try:
        code = _dispatch(argv, command, watch)
        if watch.seen:  # a Ctrl-C that a library swallowed (an optional import's ImportError)
            raise KeyboardInterrupt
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
        print(f"qc-mujoco{' ' + command if command else ''}: {message}", file=sys.stderr)
        return code
    finally:
        sys.stdout = real_stdout
        watch.restore()


def entry() -> int:
    """The console script's :func:`main`, in a process of its own. OpenBLAS gets one thread unless
    OPENBLAS_NUM_THREADS says otherwise (set before NumPy loads, for this process and its children):
    the package multiplies only tiny matrices (linear_ref.blas), and NumPy's and SciPy's pools, one
    thread each beside this one on 2 cores, spun 0.2 s of CPU while they loaded, taken from the
    recording's writer on the other core. And it ends sooner: with the objects left frozen
    (gc.freeze), the interpreter's last collections pass over none of them. At the end of ``qc-mujoco
    run`` those passes took 40 of the 55 ms that exiting took (benchmarks/bench_startup.py's run)."""
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    code = main()
    gc.freeze()
    return code


@contextlib.contextmanager
def collections_paused():
    """The cyclic garbage collector off inside ``with``, as it was after: imports make tens of
    thousands of objects and no garbage, and the collections they set off cost 5-15% of their time
    (MuJoCo's, SciPy's and the command's own: 28 of 510 ms; Rerun's: 80 of 620 ms)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _forget_unhandled_interrupt() -> None:
    """Exit with 130, not by SIGINT: CPython remembers a KeyboardInterrupt that ended code run
    through its PyRun API (as MuJoCo's bindings run while imported) and kills itself with SIGINT
    at exit; the next such run, an empty statement, clears the flag (CPython only)."""
    try:
        import ctypes

        ctypes.pythonapi.PyRun_SimpleStringFlags(b"pass", None)
    except (ImportError, AttributeError, OSError):
        pass


def _outcome(exc: BaseException, *, interrupted: bool) -> tuple[str, int] | None:
    """The line after "qc-mujoco COMMAND: " and the exit status for ``exc``, None for a bug.
    ``interrupted``: Ctrl-C was pressed, so any error is its consequence."""
    if isinstance(exc, KeyboardInterrupt) or interrupted:  # first: matching it imports nothing
        return "interrupted", EXIT_INTERRUPTED
    if isinstance(exc, StdoutError):
        return f"error: cannot write the output: {exc}", EXIT_BAD_INPUT
    if isinstance(exc, OSError) and exc.errno in USER_OS_ERRORS:
        reason, name = USER_OS_ERRORS[exc.errno], exc.filename
        if not name:
            return f"error: {reason}", EXIT_BAD_INPUT
        name = os.fsdecode(name) if isinstance(name, bytes) else str(name)
        return f"error: {reason}: {name[:200]!r}{'...' if len(name) > 200 else ''}", EXIT_BAD_INPUT
    from linear_ref import ParameterError  # here, not at module level: linear_ref imports NumPy, SciPy
    from qc_mujoco.errors import QcError

    if isinstance(exc, (QcError, ParameterError)):
        return f"error: {exc}", EXIT_BAD_INPUT
    return None


def _dispatch(argv: list[str], command: str | None, watch: _SigintWatch) -> int:
    """Parse ``argv`` and run its subcommand (--help and usage errors: SystemExit, once flushed);
    for ``run``, the recording's writer forked first (recording.background.start_early)."""
    if command != "run":
        return _parse_and_run(argv, command, watch)
    from qc_mujoco.recording import background

    if not RECORDING_OFF.intersection(argv):
        background.start_early()  # its Rerun import beside this process's imports; ended below if not taken
    try:
        return _parse_and_run(argv, command, watch)
    finally:
        background.stop_early()


def _parse_and_run(argv: list[str], command: str | None, watch: _SigintWatch) -> int:
    """:func:`_dispatch`'s work: the parser, then the subcommand."""
    with collections_paused():  # the subcommand's module and what it imports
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
    with collections_paused():
        from qc_mujoco.sim import library  # after the subcommand's parser: imports MuJoCo

    library.quiet_warnings()
    if watch.seen:  # Ctrl-C during the imports, turned into a caught ImportError: stop before the work
        raise KeyboardInterrupt
    return int(args.func(args) or 0)
