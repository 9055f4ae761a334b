"""One BLAS thread while the reference multiplies its tiny matrices, whatever the import order.

On 6x6 to 18x18 products OpenBLAS's threads cost more than they give (loaded 2 cores: the 5 m/s
EV pothole's contact reference 33-36 ms with them, 6.5-9.2 ms without; bench_contact.py), and
OPENBLAS_NUM_THREADS acts only before numpy's import, so threadpoolctl sets the limit at run
time. Nested and concurrent calls share it (first in sets, last out restores, under a lock);
threadpoolctl >= 3.8 obeys only its "controlling" thread, so each change releases control.
Cost 23-31 us per outermost call quiet, 30-70 us loaded; results do not depend on it (tests/test_blas_limit.py)."""

from __future__ import annotations

import functools
import os
import threading

import threadpoolctl

__all__ = ["one_blas_thread"]

_lock = threading.Lock()
_depth = 0  # reference calls in progress, all threads together
_limiter = None  # the limit in force while _depth > 0 (stale after)
_controller = None  # the loaded BLAS libraries, enumerated on the first call


def _release_control() -> None:
    """Let any thread set OpenBLAS's pool next (threadpoolctl < 3.8 has no such rule)."""
    clear = getattr(threadpoolctl.OpenBLASController, "clear_controlling_thread", None)
    if clear is not None:
        clear(force=True)


def _enter() -> None:
    global _depth, _limiter, _controller
    with _lock:
        if _depth == 0:
            if _controller is None:  # every BLAS the reference calls loaded first: numpy's and SciPy's
                import scipy.linalg  # noqa: F401  (linear_ref imports SciPy only where a reference runs)

                _controller = threadpoolctl.ThreadpoolController()
            _release_control()
            _limiter = _controller.limit(limits=1, user_api="blas")
            _release_control()
        _depth += 1


def _leave() -> None:
    global _depth
    with _lock:
        _depth -= 1
        if _depth == 0:
            _release_control()
            _limiter.restore_original_limits()
            _release_control()


def _after_fork_in_child() -> None:
    """A forked child has no call in progress and a free lock (the parent's threads are gone)."""
    global _lock, _depth
    _lock, _depth = threading.Lock(), 0


if hasattr(os, "register_at_fork"):  # POSIX
    os.register_at_fork(after_in_child=_after_fork_in_child)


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
