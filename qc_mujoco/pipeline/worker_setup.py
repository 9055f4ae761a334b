"""Dask preload of the local cluster's worker processes (``distributed.worker.preload``,
set in cluster.LOCAL_CONFIG): the worker ignores SIGINT.

Ctrl-C in a terminal reaches every process of its process group: the sweep's own process
and every worker it started. The sweep's process handles it (it closes the cluster and
says "interrupted"); a worker that also handled it would print a KeyboardInterrupt
traceback each (asyncio's runner raises it in the worker's main thread). The preload runs
in every worker process, a worker a nanny restarts included, before it takes tasks.
"""

from __future__ import annotations

import signal
import threading

__all__ = ["dask_setup", "ignore_sigint"]


def ignore_sigint() -> bool:
    """SIGINT ignored in this process (from its main thread only, where Python can set
    handlers); True when set."""
    if threading.current_thread() is not threading.main_thread():
        return False
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return True


def dask_setup(worker) -> None:
    """Dask's preload hook: called with the worker as it starts."""
    ignore_sigint()
