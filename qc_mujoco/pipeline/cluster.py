"""Which Dask cluster the executor uses: an existing one (``--scheduler ADDRESS``, or Dask's
configuration key ``scheduler-address`` / ``DASK_SCHEDULER_ADDRESS``), else a local cluster
sized to the machine (one single-threaded worker process per CPU), started and stopped here.

Ctrl-C reaches every process of the terminal's process group: the local cluster's worker
processes ignore SIGINT (this module is their Dask preload: :func:`dask_setup`), so that only
this process handles it and closes them, quietly (a worker that also handled it would print
a KeyboardInterrupt traceback each). An existing scheduler is probed first (:func:`probe`):
an address where nothing listens fails within PROBE_TIMEOUT_S.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import socket
import threading
import time
from typing import Iterator

from qc_mujoco.errors import QcError

__all__ = ["connect", "scheduler_address", "check_workers", "probe", "dask_setup", "ignore_sigint"]

CONNECT_TIMEOUT_S = 10  # s for Dask's handshake with a scheduler that accepted the connection
# s to open a TCP connection to an existing scheduler: one that listens answers in
# milliseconds even across a network; nothing listening (refused) fails at once, a host
# that drops packets fails here, not after Dask's retries.
PROBE_TIMEOUT_S = 3
# The scheduler's HTTP server (health and metrics routes; the dashboard when bokeh is
# installed) always starts: on a free port of the loopback interface, not 0.0.0.0:8787.
LOCAL_HTTP = "127.0.0.1:0"
# Dask settings of the local cluster this module starts (never of an existing one):
# - No MALLOC_TRIM_THRESHOLD_ in the workers' environment. Dask's nanny sets it to 65536 to
#   hand freed memory back to the OS; setting it also turns off glibc's adaptive mmap
#   threshold, so every array over 128 KiB of every run is mapped, zeroed and unmapped
#   again. Measured in the workers of bench_sweep's sweep (1 s pothole runs of ~110 ms):
#   3,500-4,100 page faults and 6-7 ms of system time per run with it, 110-120 and 1 ms
#   without; its worker resident memory after the sweep was 214 MiB with it, 246 without.
#   A worker holds one chunk of runs at a time, so its memory stays at one chunk's peak.
#   A value already in this process's environment is still inherited by the workers.
# - No statistical profiler: it samples every thread 100 times a second for the dashboard's
#   profile page, which needs bokeh, not a dependency here.
# - Workers ignore SIGINT (dask_setup below, run in every worker process, one a nanny
#   restarts included, before it takes tasks): Ctrl-C to the process group is this process's.
LOCAL_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                "distributed.worker.profile.enabled": False,
                "distributed.worker.preload": [__name__]}


def scheduler_address(scheduler: str | None = None) -> str | None:
    """The address to use: ``scheduler``, else Dask's configured one, else None (local)."""
    if scheduler:
        return scheduler
    import dask

    return dask.config.get("scheduler-address", None) or None


def check_workers(workers: int | None, scheduler: str | None = None) -> None:
    """QcError unless ``workers`` can size a local cluster: None (one per CPU) or at least 1,
    and only without a scheduler (``scheduler`` as given, or Dask's configured one)."""
    if workers is None:
        return
    if scheduler_address(scheduler):
        raise QcError("--workers sizes a local cluster; it does not apply with --scheduler")
    if workers < 1:
        raise QcError(f"--workers must be at least 1, got {workers}")


def probe(address: str, *, timeout: float | None = None) -> None:
    """QcError "cannot reach the Dask scheduler at ADDRESS: why" unless a TCP connection to
    ``address`` (tcp:// or tls://, host:port) opens within ``timeout`` [s] (PROBE_TIMEOUT_S).
    Other protocols are left to Dask."""
    timeout = PROBE_TIMEOUT_S if timeout is None else timeout
    scheme, sep, rest = address.partition("://")
    if not sep:
        scheme, rest = "tcp", address
    if scheme not in ("tcp", "tls"):
        return
    host, colon, port = rest.rstrip("/").rpartition(":")
    host = host.strip("[]")
    if not colon or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise QcError(f"cannot reach the Dask scheduler at {address}: expected tcp://HOST:PORT")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except TimeoutError:
        raise QcError(f"cannot reach the Dask scheduler at {address}: no answer within {timeout:g} s") from None
    except OSError as exc:
        raise QcError(f"cannot reach the Dask scheduler at {address}: {exc.strerror or exc}") from None


@contextlib.contextmanager
def connect(scheduler: str | None = None, *, workers: int | None = None) -> Iterator:
    """A distributed.Client on the cluster to use; a local cluster is closed on exit."""
    from distributed import Client, LocalCluster

    check_workers(workers, scheduler)
    address = scheduler_address(scheduler)
    if address:
        probe(address)
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise QcError(f"cannot reach the Dask scheduler at {address}: {' '.join(str(exc).split())}") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = workers if workers is not None else (os.cpu_count() or 1)
    import dask

    # Set for the cluster's whole life: a nanny that restarts a lost worker reads it again.
    with dask.config.set(LOCAL_CONFIG):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=LOCAL_HTTP,
                               silence_logs=logging.ERROR)
        try:
            client = Client(cluster)
            try:
                yield client
            except KeyboardInterrupt:  # Ctrl-C, SIGTERM: the command says "interrupted", Dask nothing more
                _quiet_shutdown()
                _stop_local_workers()
                raise
            finally:
                client.close(timeout=CLOSE_TIMEOUT_S)
        finally:
            cluster.close(timeout=CLOSE_TIMEOUT_S)


# How long closing the client and the local cluster may take: an interrupt that arrives while
# Dask's event loop is mid-call can leave a close waiting on replies that never come (seen once
# in a full test run: the sweep hung over 60 s after Ctrl-C); bounded, the command still ends.
CLOSE_TIMEOUT_S = 10.0
STOP_TIMEOUT_S = 5.0  # how long an interrupted worker process gets to end after SIGTERM


def _stop_local_workers() -> None:
    """Terminate the local cluster's worker processes (this process's children, which ignore
    SIGINT) and wait for them up to STOP_TIMEOUT_S, so that an interrupted sweep does not wait
    for their tasks to finish nor on a close that a broken event loop never completes."""
    import multiprocessing

    workers = multiprocessing.active_children()
    for proc in workers:
        proc.terminate()
    deadline = time.monotonic() + STOP_TIMEOUT_S
    for proc in workers:
        proc.join(max(0.0, deadline - time.monotonic()))
        if proc.is_alive():
            proc.kill()


def _quiet_shutdown() -> None:
    """No Dask log lines from this process while an interrupted cluster closes (tasks
    cancelled, workers stopped mid-task: expected, and not the user's to read)."""
    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL + 1)


def ignore_sigint() -> bool:
    """SIGINT ignored in this process (from its main thread only, where Python can set
    handlers); True when set."""
    if threading.current_thread() is not threading.main_thread():
        return False
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return True


def dask_setup(worker) -> None:
    """Dask's preload hook (LOCAL_CONFIG): called with each local worker as it starts."""
    ignore_sigint()
