"""Which cluster a sweep uses: --scheduler, else Dask's configured scheduler-address
(DASK_SCHEDULER_ADDRESS), else a local one; an existing cluster is used as it is and left
running."""

import json
import operator
import os
import socket
import subprocess
import sys

import pytest

from qc_mujoco.errors import QcError
from qc_mujoco.pipeline import cluster

dask = pytest.importorskip("dask")
distributed = pytest.importorskip("distributed")


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # nothing listens here once closed


def test_explicit_address_then_dask_config_then_local():
    with dask.config.set({"scheduler-address": "tcp://10.0.0.1:8786"}):
        assert cluster.scheduler_address(None) == "tcp://10.0.0.1:8786"
        assert cluster.scheduler_address("tcp://127.0.0.1:1") == "tcp://127.0.0.1:1"
    with dask.config.set({"scheduler-address": None}):
        assert cluster.scheduler_address(None) is None


def test_the_sweep_command_takes_its_scheduler_from_the_environment(tmp_path):
    # A fresh interpreter started with DASK_SCHEDULER_ADDRESS (Dask reads it at import), and
    # three `qc-mujoco sweep` commands in it: the environment's scheduler is the one tried,
    # it is a scheduler to --workers, and --scheduler overrides it.
    from_env, given = f"tcp://127.0.0.1:{_closed_port()}", f"tcp://127.0.0.1:{_closed_port()}"
    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "pothole"\n[fixed]\nduration = 0.5\n')
    out = tmp_path / "out"
    argvs = [[], ["--workers", "2"], ["--scheduler", given]]
    code = ("import contextlib, io, json, sys\nfrom qc_mujoco.cli import main\nresults = []\n"
            f"for extra in {argvs!r}:\n"
            "    err = io.StringIO()\n"
            "    with contextlib.redirect_stderr(err):\n"
            f"        status = main(['sweep', {str(spec)!r}, '--out', {str(out)!r}, '--no-progress', *extra])\n"
            "    results.append((status, err.getvalue()))\n"
            "print(json.dumps(results))")
    env = {**os.environ, "DASK_SCHEDULER_ADDRESS": from_env}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    (s1, e1), (s2, e2), (s3, e3) = json.loads(proc.stdout)
    assert (s1, s2, s3) == (2, 2, 2)
    assert e1.startswith(f"qc-mujoco sweep: error: cannot reach the Dask scheduler at {from_env}: "), e1
    assert e2 == "qc-mujoco sweep: error: --workers sizes a local cluster; it does not apply with --scheduler\n"
    assert e3.startswith(f"qc-mujoco sweep: error: cannot reach the Dask scheduler at {given}: "), e3
    assert all(e.count("\n") == 1 for e in (e1, e2, e3)) and not out.exists()


def test_an_existing_cluster_is_used_and_left_running():
    # A scheduler and one worker thread in this process, found through Dask's configuration.
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as lc:
        with dask.config.set({"scheduler-address": lc.scheduler_address}):
            with cluster.connect() as client:
                assert client.scheduler.address == lc.scheduler_address
                assert client.submit(operator.add, 1, 2).result() == 3
        assert lc.status.name == "running" and len(lc.scheduler_info["workers"]) == 1


def test_workers_apply_to_local_clusters_only():
    with pytest.raises(QcError, match="--workers sizes a local cluster"):
        with cluster.connect("tcp://127.0.0.1:1", workers=2):
            pass
