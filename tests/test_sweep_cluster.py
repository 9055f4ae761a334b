"""Which cluster a sweep uses: --scheduler, else Dask's configured scheduler-address
(DASK_SCHEDULER_ADDRESS), else a local one; an unreachable scheduler is one line."""

import socket

import pytest

from qc_mujoco.errors import QcError
from qc_mujoco.sweep import cluster

dask = pytest.importorskip("dask")


def test_explicit_address_then_dask_config_then_local():
    with dask.config.set({"scheduler-address": "tcp://10.0.0.1:8786"}):
        assert cluster.scheduler_address(None) == "tcp://10.0.0.1:8786"
        assert cluster.scheduler_address("tcp://127.0.0.1:1") == "tcp://127.0.0.1:1"
    with dask.config.set({"scheduler-address": None}):
        assert cluster.scheduler_address(None) is None


def test_environment_variable_is_dask_config(monkeypatch):
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", "tcp://10.0.0.2:8786")
    config = dask.config.collect(env=dict(DASK_SCHEDULER_ADDRESS="tcp://10.0.0.2:8786"))
    # What Dask reads at import from the environment lands on the key scheduler_address()
    # consults.
    with dask.config.set(config):
        assert cluster.scheduler_address(None) == "tcp://10.0.0.2:8786"


def test_unreachable_scheduler_is_one_line(monkeypatch):
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT_S", 1)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]  # nothing listens here once closed
    with pytest.raises(QcError, match=rf"^cannot reach the Dask scheduler at tcp://127.0.0.1:{port}: "):
        with cluster.connect(f"tcp://127.0.0.1:{port}"):
            pass


def test_workers_apply_to_local_clusters_only():
    with pytest.raises(QcError, match="--workers sizes a local cluster"):
        with cluster.connect("tcp://127.0.0.1:1", workers=2):
            pass
