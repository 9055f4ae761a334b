"""A recording file written by a forked process beside the run. Rerun's import (0.35-0.6 s of CPU)
and the writing then take the other core while this process simulates, grades and weighs the
cheaper settings: on a thread they shared the GIL with this process's own imports and grading
(the default ``qc-mujoco run`` took 1.5 s wall against 0.9 s with ``--no-recording``;
benchmarks/bench_startup.py). The file is the same: the recording never shows the settings advice.

``qc-mujoco run`` forks the writer first of all (:func:`start_early`, NumPy imported for both),
so that Rerun's import runs beside the command's own imports, not after them: the writer reads
plain data (pipeline.result, sim.records, the car's layout computed here) and never imports
MuJoCo or SciPy. Otherwise the process is forked when the Recorder is made, sharing the imports
made by then; either way none of the threads started after (MuJoCo's, JAX's). It ignores Ctrl-C
(the command's to handle) and ends on SIGTERM, its temporary removed (files.atomic_file);
:meth:`Recorder.close` (or :func:`stop_early`, where no Recorder took it) sends it that. Where
this process may not fork (no fork on the platform, or a runtime with threads of its own already
loaded: FORK_UNSAFE), Rerun is imported on a thread and the file is written here, as before.
"""

from __future__ import annotations

import dataclasses
import gc
import multiprocessing
import os
import pickle
import threading
import traceback
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from qc_mujoco.errors import QcError
from qc_mujoco.fileio import files
from qc_mujoco.pipeline import forked

__all__ = ["RecordingFailed", "Recorder", "can_fork", "start_early", "stop_early"]

# The executor's (pipeline.forked), and Rerun, which keeps threads of its own: where it is loaded
# already there is no import left to overlap either.
FORK_UNSAFE = (*forked.FORK_UNSAFE, "rerun_bindings")


class RecordingFailed(RuntimeError):
    """A bug (or a Rerun that does not import) in the writing process: its traceback as the message."""


def can_fork() -> bool:
    """Whether this process may fork a writer: the platform offers it and no runtime that forbids it is loaded."""
    return forked.can_fork(FORK_UNSAFE)


_early = None  # (process, connection): the writer start_early() forked, until a Recorder takes it


def start_early() -> None:
    """Fork the writer now, before the command's imports, for the next :class:`Recorder`."""
    global _early
    if _early is None and can_fork():
        import numpy  # noqa: F401  (both processes need it: imported once, before the fork)

        _early = _fork()


def stop_early() -> None:
    """End the writer :func:`start_early` forked if no Recorder took it (the command failed first)."""
    global _early
    started, _early = _early, None
    if started is not None:
        started[1].close()
        forked.stop([started[0]])


def _fork():
    """(process, this side's connection) of a new writer; None where no process can be had."""
    context = multiprocessing.get_context("fork")
    conn, child = context.Pipe()
    process = context.Process(target=_serve, args=(child,), name="qc-recording", daemon=True)
    try:
        with forked.signals_held():  # until the writer has set its own (_serve)
            process.start()
    except OSError:  # no process to be had (EAGAIN, ENOMEM): written here
        conn.close()
        return None
    finally:
        child.close()
    return process, conn


class Recorder:
    """Writes one run to ``path`` (None: a new default name in recording.DEFAULT_OUT_DIR). Start it
    before the run, :meth:`send` the graded result, :meth:`wait` for the file's path; :meth:`close` always."""

    def __init__(self, path: str | os.PathLike | None):
        global _early
        self._path = path
        self._result = self._sender = self._process = self._conn = self._pool = self._import = None
        started, _early = _early, None
        if started is None and can_fork():
            started = _fork()
        if started is not None:
            self._process, self._conn = started
        else:
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="qc-run")  # Rerun's import beside the run
            self._import = self._pool.submit(__import__, "qc_mujoco.recording.stream")

    def send(self, result) -> None:
        """Hand over the run (as a plain pipeline.result.RunResult, with the car's layout, which takes
        MuJoCo to compute): pickled here, its bytes written on a thread (the writing process may still
        be importing Rerun; a thread that pickled too held the GIL against the run's ladder)."""
        self._result = result
        if self._process is not None:
            from qc_mujoco.sim import model

            message = (self._path, _plain(result), model.layout(result.vehicle, result.params))
            data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
            self._sender = threading.Thread(target=self._send, args=(data,), name="qc-run-send", daemon=True)
            self._sender.start()

    def _send(self, data: bytes) -> None:
        try:
            self._conn.send_bytes(data)  # read by the writer's conn.recv(), which unpickles it
        except OSError:  # the process has ended: wait() says why
            pass

    def wait(self) -> Path:
        """The recording's path once written; QcError (the writer's own message) if it could not be,
        RecordingFailed with the writer's traceback for a bug."""
        if self._process is None:
            self._import.result()  # the import's error, if any, raised here
            return _save(self._result, self._path)
        self._sender.join()
        try:
            outcome, value = self._conn.recv()
        except EOFError:
            self._process.join(forked.STOP_TIMEOUT_S)
            raise RecordingFailed(f"the recording's process ended without writing it (exit code "
                                  f"{self._process.exitcode})") from None
        self._process.join(forked.STOP_TIMEOUT_S)
        if outcome == "refused":
            raise QcError(value)
        if outcome != "written":
            raise RecordingFailed(value)
        return Path(value)

    def close(self) -> None:
        """End the writing process (its temporary removed) if it still runs, and this side's thread."""
        if self._process is None:
            self._pool.shutdown()
            return
        self._conn.close()  # a process still waiting for the run reads the end and leaves
        forked.stop([self._process])  # SIGTERM: Terminated raised where it is, the temporary removed; then SIGKILL
        if self._sender is not None:
            self._sender.join()


def _plain(result):
    """What the writer reads of ``result``: a pipeline.result.RunResult (api's subclass is defined
    beside all of MuJoCo) without the linear model's response (5 of the default run's 15 MB), which
    no recording shows."""
    from qc_mujoco.pipeline.result import RunResult  # here: start_early() forks before any such import

    fields = {f.name: getattr(result, f.name) for f in dataclasses.fields(RunResult)}
    return RunResult(**{**fields, "linear": None})


def _save(result, path, layout=None) -> Path:
    from qc_mujoco import recording  # recording.save: the package's, as a caller (or a test) sees it

    with recording.pandas_hidden():  # Rerun's arrays need no pandas; its import is a third of a run
        return recording.save(result, path, layout=layout)


def _serve(conn) -> None:
    """The writing process: import Rerun, receive (path, run, layout), write it, answer ("written",
    path), ("refused", why) or ("crashed", traceback)."""
    gc.disable()  # for its short life (it ends by os._exit): Rerun's import in a new interpreter, as the
    # early writer nearly is, took 0.535 s against 0.617 s with collections
    try:
        # Ctrl-C ignored; SIGTERM raises Terminated, the temporary removed (files.terminate_as_interrupt).
        forked.child_signals(files.raise_terminated)
        conn.send(_write(conn))
    except (files.Terminated, OSError, EOFError):
        pass  # told to end, or the command has gone (its end of the pipe closed): nothing to say
    finally:
        conn.close()


def _write(conn) -> tuple[str, str]:
    from qc_mujoco import recording

    try:
        with recording.pandas_hidden():
            import qc_mujoco.recording.stream  # noqa: F401  Rerun, while the run is simulated
        path, result, layout = conn.recv()  # EOFError: the command failed before the run was graded
        return "written", str(_save(result, path, layout))
    except QcError as exc:
        return "refused", str(exc)
    except (files.Terminated, EOFError):
        raise
    except Exception:  # a bug, or a Rerun that does not import
        return "crashed", f"the recording's process failed:\n{traceback.format_exc()}"
