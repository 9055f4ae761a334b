"""The executor's Dask cluster: an existing one (``--scheduler``, or DASK_SCHEDULER_ADDRESS),
probed first, else a local cluster of one single-threaded worker process per CPU. The workers
ignore SIGINT: Ctrl-C reaches the whole process group; only this process handles it."""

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
PROBE_TIMEOUT_S = 3  # s to connect: a listening scheduler answers in ms, even across a network
LOCAL_HTTP = "127.0.0.1:0"  # the scheduler's HTTP server: a free port of loopback, not 0.0.0.0:8787
# No MALLOC_TRIM_THRESHOLD_ in the workers (the nanny's 65536 turns off glibc's adaptive mmap
# threshold: bench_sweep's 110 ms runs measured 3,500-4,100 page faults and 6-7 ms of system
# time each with it, 110-120 and 1 ms without; 214 MiB resident against 246); no statistical
# profiler (for a dashboard that needs bokeh); dask_setup in every worker, a restarted one too.
LOCAL_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                "distributed.worker.profile.enabled": False,
                "distributed.worker.preload": [__name__]}
# A close after an interrupt can wait on replies that never come (once over 60 s after Ctrl-C;
# under load 16 a SIGTERM's took over 10 s): bounded, its timeout ignored.
CLOSE_TIMEOUT_S = 10.0
STOP_TIMEOUT_S = 5.0  # how long an interrupted worker process gets to end after SIGTERM


def scheduler_address(scheduler: str | None = None) -> str | None:
    if scheduler:
        return scheduler
    import dask

    return dask.config.get("scheduler-address", None) or None


def check_workers(workers: int | None, scheduler: str | None = None) -> None:
    """QcError unless ``workers`` can size a local cluster: None or at least 1, no scheduler."""
    if workers is None:
        return
    if scheduler_address(scheduler):
        raise QcError("--workers sizes a local cluster; it does not apply with --scheduler")
    if workers < 1:
        raise QcError(f"--workers must be at least 1, got {workers}")


def probe(address: str, *, timeout: float = PROBE_TIMEOUT_S) -> None:
    """QcError unless a TCP connection to ``address`` opens within ``timeout`` [s]."""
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
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except TimeoutError:
        raise QcError(f"cannot reach the Dask scheduler at {address}: no answer within {timeout:g} s") from None
    except OSError as exc:
        raise QcError(f"cannot reach the Dask scheduler at {address}: {exc.strerror or exc}") from None


@contextlib.contextmanager
def connect(scheduler: str | None = None, *, workers: int | None = None) -> Iterator:
    from distributed import Client, LocalCluster

    check_workers(workers, scheduler)
    address = scheduler_address(scheduler)
    if address:
        probe(address)
        try:
            client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise QcError(f"cannot reach the Dask scheduler at {address}: {' '.join(str(exc).split())}") from None
        with contextlib.closing(client):
            yield client
        return
    import dask
    import multiprocessing

    # Set for the cluster's whole life: a nanny that restarts a lost worker reads it again.
    with dask.config.set(LOCAL_CONFIG):
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=LOCAL_HTTP, silence_logs=logging.ERROR)
        try:
            client = Client(cluster)
            try:
                yield client
            except KeyboardInterrupt:  # Ctrl-C, SIGTERM: the command says "interrupted", Dask nothing more
                for name in ("distributed", "tornado", "asyncio"):
                    logging.getLogger(name).setLevel(logging.CRITICAL + 1)
                children = multiprocessing.active_children()
                for proc in children:
                    proc.terminate()
                deadline = time.monotonic() + STOP_TIMEOUT_S  # then killed
                for proc in children:
                    proc.join(max(0.0, deadline - time.monotonic()))
                    if proc.is_alive():
                        proc.kill()
                raise
            finally:
                with contextlib.suppress(TimeoutError):
                    client.close(timeout=CLOSE_TIMEOUT_S)
        finally:
            with contextlib.suppress(TimeoutError):
                cluster.close(timeout=CLOSE_TIMEOUT_S)


def ignore_sigint() -> bool:
    """SIGINT ignored, from the main thread only (else False)."""
    if threading.current_thread() is not threading.main_thread():
        return False
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return True


def dask_setup(worker) -> None:
    ignore_sigint()

