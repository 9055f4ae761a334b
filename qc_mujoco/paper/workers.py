"""Worker processes that end with their parent: a map over picklable items in ``jobs``
processes, for the ISO-road runs.

Workers are fresh interpreters (the "spawn" start method: no state forked from a parent
that has run MuJoCo). They never outlive the parent: each asks the kernel to send it
SIGTERM when its parent dies (Linux's PR_SET_PDEATHSIG, which also covers a parent killed
by SIGKILL), ignores SIGINT (the parent handles Ctrl-C), and if the map is left by any
exception, KeyboardInterrupt and SystemExit included, the parent terminates its workers
before passing the exception on.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import time
import signal
import sys
import threading
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor, as_completed

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
JOIN_TIMEOUT_S = 5.0  # how long to wait for a terminated worker before moving on


def die_with_parent() -> bool:
    """Ask the kernel to send this process SIGTERM when its parent exits (Linux only);
    True if it was set."""
    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    return libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) == 0


def _init_worker(parent_pid: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent()
    if os.getppid() != parent_pid:  # the parent died before the request was made
        os._exit(1)


def _stop_workers(before: set) -> None:
    """Terminate every child process not in ``before`` and wait for it, until none is left
    or JOIN_TIMEOUT_S has passed: the pool's management thread may still start a
    replacement worker while it shuts down, so one pass is not enough."""
    deadline = time.monotonic() + JOIN_TIMEOUT_S
    while True:
        workers = set(multiprocessing.active_children()) - before
        if not workers or time.monotonic() > deadline:
            return
        for p in workers:
            p.terminate()
        for p in workers:
            p.join(max(0.0, deadline - time.monotonic()))


def map_in_processes(fn: Callable, items: Iterable, *, jobs: int, on_done: Callable | None = None) -> list:
    """[fn(item) for item in items], in up to ``jobs`` worker processes (in this one when
    jobs <= 1 or there is at most one item), in the items' order. ``fn`` and the items must
    pickle (fn defined at module level). on_done(item) is called as each finishes, in the
    order they finish."""
    items = list(items)
    if jobs <= 1 or len(items) <= 1:
        out = []
        for item in items:
            out.append(fn(item))
            if on_done is not None:
                on_done(item)
        return out
    out = [None] * len(items)
    before = set(multiprocessing.active_children())
    pool = ProcessPoolExecutor(max_workers=min(jobs, len(items)), mp_context=multiprocessing.get_context("spawn"),
                               initializer=_init_worker, initargs=(os.getpid(),))
    try:
        futures = {pool.submit(fn, item): i for i, item in enumerate(items)}
        for future in as_completed(futures):
            i = futures[future]
            out[i] = future.result()
            if on_done is not None:
                on_done(items[i])
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        _stop_workers(before)
        # Let the pool's management thread see its workers gone and end (it may start a
        # replacement on the way), within the same bound, then stop what is left.
        closer = threading.Thread(target=pool.shutdown, kwargs={"wait": True}, daemon=True)
        closer.start()
        closer.join(JOIN_TIMEOUT_S)
        _stop_workers(before)
        raise
    pool.shutdown(wait=True)
    return out
