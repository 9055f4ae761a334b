"""The executor's local pool for plain tasks: worker processes forked from this one, which has
imported the tasks' modules already, so that a worker starts in milliseconds and imports nothing.
A local Dask cluster of 2 workers cost 5.1-6.2 s per command on this 2-core machine at load
average 2.5-3 (connect 3.3-4.2 s, the workers' imports of the runner 1.1-1.3 s, close 0.7-0.9 s),
as much as 0.1 of ``validate``'s analysis and 0.15 of ``paper``'s. Each free worker takes the
costliest task left (the jobs come costliest first), so the longest runs start early.

A worker ignores Ctrl-C (it reaches the whole process group; this process handles it), ends on
SIGTERM and, on Linux, when this process dies (PR_SET_PDEATHSIG: a SIGKILL here runs nothing).
On any error here (a task's exception, a worker that died, Ctrl-C, SIGTERM raised as
KeyboardInterrupt by files.terminate_as_interrupt) every worker is terminated, then killed after
STOP_TIMEOUT_S, before the error goes on: no child outlives the call.
"""

from __future__ import annotations

import contextlib
import gc
import multiprocessing
import os
import pickle
import signal
import sys
import time
import traceback
from multiprocessing.connection import wait
from typing import Callable

__all__ = ["FORK_UNSAFE", "HELD", "STOP_TIMEOUT_S", "WorkerDied", "can_fork", "child_signals", "heap_frozen",
           "in_worker", "run", "signals_held", "stop"]

STOP_TIMEOUT_S = 5.0  # s an interrupted worker gets to end after SIGTERM, then killed (as cluster.py's)
PR_SET_PDEATHSIG = 1  # Linux's prctl option: a signal for this process when its parent ends


_IN_WORKER = False  # set in each worker: see in_worker


def in_worker() -> bool:
    """Whether this process is one of :func:`run`'s workers, which run one task per core together:
    a task's MuJoCo batch there takes one thread, not one per core (two workers each rolling 5
    worlds on 2 threads, 4 threads on 2 cores, spent 4-10% more CPU on the chirp ladders)."""
    return _IN_WORKER


class WorkerDied(RuntimeError):
    """A worker process ended while it ran a task (killed, out of memory, a crash in C)."""


class _RemoteTraceback(Exception):
    """A task's traceback in its worker, as text: the __cause__ of the exception raised here."""

    def __init__(self, text: str):
        super().__init__(text)
        self.text = text

    def __str__(self) -> str:
        return self.text


# Loaded runtimes whose threads a forked child would lack, their locks held for ever: JAX warns
# "os.fork() ... will likely lead to a deadlock"; Warp keeps threads of its own.
FORK_UNSAFE = ("jax", "warp")


def can_fork(unsafe: tuple = FORK_UNSAFE) -> bool:
    """Whether this process may fork: the platform offers it and no runtime named in ``unsafe`` is
    loaded (the executor then uses Dask; figures and recordings are made here)."""
    return "fork" in multiprocessing.get_all_start_methods() and not any(name in sys.modules for name in unsafe)


# Ctrl-C's SIGINT (to the whole process group) and SIGTERM, held back while a child is forked: one
# arriving before the child has set its own handlers ran this process's there, as a KeyboardInterrupt
# inside an at-fork hook, printed "Exception ignored in: <function _after_fork_in_child ...>" (seen
# once in CI). Held, it reaches this process once the fork is done, and the child once it is ready.
HELD = frozenset({signal.SIGINT, signal.SIGTERM})


@contextlib.contextmanager
def signals_held():
    """While in force, this thread does not take SIGINT or SIGTERM (a child forked then inherits that
    until :func:`child_signals`); those that came meanwhile are taken after."""
    if not hasattr(signal, "pthread_sigmask"):  # no POSIX signal masks: no fork either
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, HELD)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def child_signals(on_term=signal.SIG_DFL) -> None:
    """In a child forked under :func:`signals_held`: Ctrl-C ignored (the parent's to handle; one that
    came meanwhile is dropped), SIGTERM to ``on_term``, then both taken again."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, on_term)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, HELD)


@contextlib.contextmanager
def heap_frozen():
    """While in force, the objects that exist now are left out of garbage collection (gc.freeze),
    here and in the children forked meanwhile, who keep them so: a child's collections then pass
    over its own objects only, not the parent's (imports, results: 0.1-0.3 million), whose reference
    counts they would touch and so copy page by page (copy-on-write). Redrawing validate's 7
    figures from a warm cache on 2 workers took 12.5 and 10.0 s of their CPU frozen, 13.5 and 11.1 s
    not (alternately, load ~2); freezing and thawing ~120,000 objects here takes microseconds."""
    gc.freeze()
    try:
        yield
    finally:
        gc.unfreeze()  # here only: the children keep theirs frozen


def run(jobs: list, call: Callable, arrived: Callable, *, workers: int, batch: bool = False) -> None:
    """``arrived(indices, *call(function, args, batch))`` for each ``(indices, function, args)`` of
    ``jobs`` (costliest first) as it is done, on ``min(workers, len(jobs))`` forked workers."""
    ctx = multiprocessing.get_context("fork")
    for stream in (sys.stdout, sys.stderr):  # else a child flushes its copy of what is buffered: printed twice
        stream.flush()
    procs: dict = {}  # connection -> process
    try:
        with heap_frozen():
            for _ in range(max(1, min(workers, len(jobs)))):
                here, there = ctx.Pipe()
                proc = ctx.Process(target=_serve, args=(there, list(procs), os.getpid(), jobs, call, batch),
                                   daemon=True)  # jobs inherited, not sent
                with signals_held():
                    proc.start()
                there.close()  # EOF here once the worker ends
                procs[here] = proc
        todo = iter(range(len(jobs)))
        busy: dict = {}  # connection -> job index
        for conn in procs:
            _next(conn, todo, busy)
        while busy:
            for conn in wait(list(busy)):
                k = busy.pop(conn)
                try:
                    done, values, took, error = pickle.loads(conn.recv_bytes())
                except (EOFError, OSError):
                    proc = procs[conn]
                    proc.join(1.0)
                    raise WorkerDied(f"a worker process ended (exit code {proc.exitcode}) while it ran task "
                                     f"{jobs[k][1]} of {len(jobs[k][0])} item(s)") from None
                if error is not None:
                    exc, text = error
                    raise exc from _RemoteTraceback(text)
                arrived(jobs[done][0], values, took)
                _next(conn, todo, busy)
        for proc in procs.values():
            proc.join(STOP_TIMEOUT_S)
    finally:
        stop(list(procs.values()))
        for conn in procs:
            conn.close()


def _next(conn, todo, busy: dict) -> None:
    """The next job to the free worker at ``conn``, or None (it ends) when none is left."""
    k = next(todo, None)
    try:
        conn.send(k)
    except OSError:  # BrokenPipeError: it died after its last answer (nothing lost if no task is left)
        if k is not None:
            raise WorkerDied("a worker process ended between two tasks") from None
    if k is not None:
        busy[conn] = k


def stop(procs: list) -> None:
    """Every worker still running terminated (SIGTERM), then killed after STOP_TIMEOUT_S."""
    alive = [p for p in procs if p.is_alive()]
    for proc in alive:
        proc.terminate()
    deadline = time.monotonic() + STOP_TIMEOUT_S
    for proc in alive:
        proc.join(max(0.0, deadline - time.monotonic()))
        if proc.is_alive():
            proc.kill()
            proc.join()


def _serve(conn, others: list, parent: int, jobs: list, call: Callable, batch: bool) -> None:
    """A worker: the jobs whose index comes on ``conn``, each answered (index, values, took, error)."""
    global _IN_WORKER
    child_signals()  # Ctrl-C is the parent's to handle; SIGTERM ends it (the parent's raised KeyboardInterrupt)
    _die_with(parent)
    _IN_WORKER = True
    for other in others:  # the earlier workers' ends, inherited: each worker holds its own only
        other.close()
    while True:
        try:
            k = conn.recv()
        except EOFError:  # the parent is gone
            return
        if k is None:
            return
        _, function, args = jobs[k]
        try:
            answer = (k, *call(function, args, batch), None)
            payload = pickle.dumps(answer, protocol=pickle.HIGHEST_PROTOCOL)
        except Exception as exc:  # noqa: BLE001: raised in the parent, with this traceback as its cause
            payload = pickle.dumps((k, None, 0.0, _portable(exc)), protocol=pickle.HIGHEST_PROTOCOL)
        conn.send_bytes(payload)


def _die_with(parent: int) -> None:
    """On Linux the kernel kills this worker when ``parent`` ends, a SIGKILL included (which runs
    nothing there to stop it); if it ended before, this worker ends now."""
    if sys.platform.startswith("linux"):
        import ctypes  # here: 5-10 ms of every command's start-up otherwise

        try:
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):  # no libc by that name: the parent's _stop still ends it
            pass
    if os.getppid() != parent:
        os._exit(1)


def _portable(exc: BaseException) -> tuple:
    """(``exc``, or a RuntimeError of its text where it does not pickle; its traceback as text)."""
    text = f'\n"""\n{"".join(traceback.format_exception(exc))}"""'
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:  # noqa: BLE001: an exception that does not pickle
        exc = RuntimeError(f"{type(exc).__name__}: {exc}")
    return exc, text
