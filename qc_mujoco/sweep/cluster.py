"""Where a sweep runs: an existing Dask cluster (``--scheduler ADDRESS``, or Dask's own
configuration key ``scheduler-address`` / ``DASK_SCHEDULER_ADDRESS``), else a local cluster
sized to the machine (one single-threaded worker process per CPU), started and stopped
here.
"""

from __future__ import annotations

import contextlib
import logging
import os
from typing import Iterator

from qc_mujoco.errors import QcError

__all__ = ["connect", "scheduler_address"]

CONNECT_TIMEOUT_S = 10  # s to reach an existing scheduler before giving up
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
LOCAL_CONFIG = {"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
                "distributed.worker.profile.enabled": False}


def scheduler_address(scheduler: str | None = None) -> str | None:
    """The address to use: ``scheduler``, else Dask's configured one, else None (local)."""
    if scheduler:
        return scheduler
    import dask

    return dask.config.get("scheduler-address", None) or None


@contextlib.contextmanager
def connect(scheduler: str | None = None, *, workers: int | None = None) -> Iterator:
    """A distributed.Client on the cluster to use; a local cluster is closed on exit."""
    from distributed import Client, LocalCluster

    address = scheduler_address(scheduler)
    if address:
        if workers is not None:
            raise QcError("--workers sizes a local cluster; it does not apply with --scheduler")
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
    if n < 1:
        raise QcError(f"--workers must be at least 1, got {n}")
    import dask

    # Set for the cluster's whole life: a nanny that restarts a lost worker reads it again.
    with dask.config.set(LOCAL_CONFIG):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=LOCAL_HTTP,
                               silence_logs=logging.ERROR)
        try:
            client = Client(cluster)
            try:
                yield client
            finally:
                client.close()
        finally:
            cluster.close()
