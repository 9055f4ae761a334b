"""One BLAS thread while the reference multiplies its tiny matrices, whatever the import order.

The reference's hot loops multiply 6x6 to 18x18 matrices, and (N x 6) sample blocks by
6 x 18 rows; OpenBLAS's worker threads cost more than they give on such products (on a loaded
2-core machine the exact contact reference of the EV pothole at 5 m/s took 44 ms with them
against 10 ms without, the linear one 48 ms against 3 ms: benchmarks/bench_contact.py, "limit
off" against "numpy first"). The environment variable OPENBLAS_NUM_THREADS only acts before
numpy is first imported, which a notebook has usually done already; so the reference sets the
limit itself, at run time, through threadpoolctl.

``one_blas_thread`` wraps a public entry point: while it runs, every BLAS library loaded in
the process (numpy's and scipy's OpenBLAS) uses one thread; afterwards the caller's setting is
back. Nested and concurrent calls share one limit: the first call in sets it, the last one out
restores it (under a lock), so no thread leaves the limit behind. OpenBLAS's pool (pthreads
build, as in the numpy and scipy wheels) is per process: other threads of the caller that use
BLAS while a reference call runs see one thread too. threadpoolctl (>= 3.8) lets only one
"controlling" Python thread change that pool and silently ignores the others; the last call out
may run in another thread than the first call in, so both release that control around their
change (OpenBLASController.clear_controlling_thread(force=True)), under the same lock.

Cost (measured here): the libraries are enumerated once, on the first call (0.8 ms on a quiet
machine); each outermost call then costs about 20 us (50 us under load) for reading and
setting the thread counts, against the reference's milliseconds; a nested call takes a lock.
Results do not depend on the limit: the same products in the same order (tests/test_blas_limit.py).
"""

from __future__ import annotations

import functools
import os
import threading

import threadpoolctl

__all__ = ["one_blas_thread", "in_force"]

_LIMIT = 1  # BLAS threads while the reference runs
_lock = threading.Lock()
_depth = 0  # reference calls in progress, all threads together
_limiter = None  # the limit in force while _depth > 0
_controller = None  # the loaded BLAS libraries, enumerated on the first call


def _blas_libraries() -> threadpoolctl.ThreadpoolController:
    global _controller
    if _controller is None:  # numpy and scipy.linalg are loaded by then (linear_ref imports them)
        _controller = threadpoolctl.ThreadpoolController()
    return _controller


def _release_control() -> None:
    """Let any thread set OpenBLAS's process-wide pool next (threadpoolctl >= 3.8 only lets
    the thread that set it last do so; older versions have no such rule)."""
    clear = getattr(threadpoolctl.OpenBLASController, "clear_controlling_thread", None)
    if clear is not None:
        clear(force=True)


def _enter() -> None:
    global _depth, _limiter
    with _lock:
        if _depth == 0:
            _release_control()
            _limiter = _blas_libraries().limit(limits=_LIMIT, user_api="blas")
            _release_control()
        _depth += 1


def _leave() -> None:
    global _depth, _limiter
    with _lock:
        _depth -= 1
        if _depth == 0:
            _release_control()
            _limiter.restore_original_limits()
            _release_control()
            _limiter = None


def _after_fork_in_child() -> None:
    """A forked child starts with no reference call in progress and a free lock (the parent's
    other threads, which may have held either, do not exist in the child)."""
    global _lock, _depth, _limiter
    _lock, _depth, _limiter = threading.Lock(), 0, None


if hasattr(os, "register_at_fork"):  # POSIX
    os.register_at_fork(after_in_child=_after_fork_in_child)


def in_force() -> bool:
    """True while some reference call holds the one-thread limit (in any thread)."""
    return _depth > 0


def one_blas_thread(function):
    """Decorator: ``function`` runs with one BLAS thread; the caller's setting is restored."""

    @functools.wraps(function)
    def limited(*args, **kwargs):
        _enter()
        try:
            return function(*args, **kwargs)
        finally:
            _leave()

    return limited
