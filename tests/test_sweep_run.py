"""Sweeps on a Dask LocalCluster (processes, 2 workers): rows equal single runs, results do
not depend on chunking, resume, a killed sweep and a killed worker lose nothing, failed runs
are stored and retried, and an external `dask scheduler` + `dask worker` run the example."""

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.dataset as pads
import pytest

import qc_mujoco as qc
from qc_mujoco.cli import main
from qc_mujoco.pipeline import cluster as cluster_module
from qc_mujoco.analyses.sweep import driver, points, rows
from qc_mujoco.analyses.sweep.spec import parse_spec
from qc_mujoco.analyses.sweep.store import ResultStore
from dask_services import external_scheduler

distributed = pytest.importorskip("distributed")

REPO = Path(__file__).resolve().parents[1]
EXAMPLE = """scenario = "pothole"
[grid]                 # every combination is one run
vehicle = ["ice", "ev"]
speed = [2.0, 5.0]
m_wheel = [40.0, 60.0]
[fixed]
duration = 2.0
"""
# Columns that are measurements of the machine, not results of the run.
TIMING = {"wall_time_s", "engine_wall_time_s", "worker"}


@pytest.fixture(scope="module")
def cluster():
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 dashboard_address=cluster_module.LOCAL_HTTP)
    yield c
    c.close()


@pytest.fixture(scope="module")
def client(cluster):
    with distributed.Client(cluster) as cl:
        yield cl


@pytest.fixture(scope="module")
def example_dir(client, tmp_path_factory):
    out = tmp_path_factory.mktemp("example")
    driver.run_sweep(parse_spec(EXAMPLE), out, client=client, chunk_size=3, progress=False)
    return out


def _by_index(out):
    return {r["index"]: r for r in ResultStore(out).read().to_pylist()}


def _same(a, b):
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def test_example_gives_eight_rows_equal_to_single_runs(example_dir):
    table = pads.dataset(example_dir / "results").to_table()  # readable as a plain pyarrow dataset
    assert table.num_rows == 8
    got = _by_index(example_dir)
    for config in points.expand(parse_spec(EXAMPLE)):
        row = got[config.index]
        assert row["run_id"] == config.run_id
        assert row["status"] == "ok", row["error"]
        axes = dict(config.axes)
        assert (row["vehicle"], row["speed"], row["m_wheel"], row["duration"]) == (
            axes["vehicle"], axes["speed"], axes["m_wheel"], axes["duration"])
        single = qc.run(axes["vehicle"], "pothole", params={"m_wheel": axes["m_wheel"]}, speed=axes["speed"],
                        duration=axes["duration"])
        assert row["verdict"] == single.verdict
        # Exactly equal: the same model, inputs and deterministic MuJoCo arithmetic; a batch
        # is a loop over runs inside rollout, and the grading is the same code.
        expected = rows.metrics_from_comparison(single.comparison)
        assert {k: row[k] for k in expected}.keys() == expected.keys()
        for key, value in expected.items():
            assert _same(row[key], value), (config.index, key, row[key], value)
        assert row["body_disp_nrmse"] == single.comparison.channels["body_disp"].nrmse
        assert row["prov_model_sha256"] == single.provenance["model_sha256"]
        assert row["wall_time_s"] > 0


def test_results_do_not_depend_on_chunking_or_order(client, example_dir, tmp_path):
    driver.run_sweep(parse_spec(EXAMPLE), tmp_path, client=client, chunk_size=1, progress=False)
    a, b = _by_index(example_dir), _by_index(tmp_path)
    assert a.keys() == b.keys()
    for i in a:
        for key in a[i].keys() - TIMING:
            assert _same(a[i][key], b[i][key]), (i, key)


def test_resume_runs_only_what_is_missing(client, example_dir, tmp_path):
    out = tmp_path / "sweep"
    spec = parse_spec(EXAMPLE)
    first = driver.run_sweep(spec, out, client=client, chunk_size=2, progress=False)
    assert (first.ran, first.skipped) == (8, 0)
    again = driver.run_sweep(spec, out, client=client, progress=False)
    assert (again.ran, again.skipped) == (0, 8)
    lost = ResultStore(out).parts()[0]
    n_lost = pads.dataset(lost).count_rows()
    lost.unlink()
    resumed = driver.run_sweep(spec, out, client=client, progress=False)
    assert (resumed.ran, resumed.skipped) == (n_lost, 8 - n_lost)
    ids = ResultStore(out).read().column("run_id").to_pylist()
    assert sorted(ids) == sorted(c.run_id for c in points.expand(spec))


def test_another_spec_in_the_same_folder_is_refused(example_dir):
    with pytest.raises(qc.QcError, match="holds the results of another spec"):
        driver.check(parse_spec(EXAMPLE.replace("[2.0, 5.0]", "[2.0, 6.0]")), example_dir)


def test_failed_runs_are_stored_with_their_error_and_retried(client, tmp_path):
    # m_wheel 0.5 kg passes the linear model's checks but not the MuJoCo model's (its
    # tread alone takes 0.1 kg): the run raises on the worker.
    spec = parse_spec('scenario = "pothole"\n[grid]\nm_wheel = [0.5, 60.0]\n[fixed]\nduration = 1.0\n')
    first = driver.run_sweep(spec, tmp_path, client=client, progress=False)
    assert (first.ran, first.failed) == (2, 1)
    got = _by_index(tmp_path)
    assert got[0]["status"] == "failed" and got[0]["error"].startswith("QcError: m_wheel must be at least")
    assert got[1]["status"] == "ok" and got[1]["error"] == ""
    # Every part has every column: a plain pyarrow dataset reads both rows' metrics.
    plain = pads.dataset(tmp_path / "results").to_table().sort_by("index").to_pylist()
    assert math.isnan(plain[0]["body_disp_nrmse"] or math.nan) and plain[1]["body_disp_nrmse"] > 0
    again = driver.run_sweep(spec, tmp_path, client=client, progress=False)
    assert again.ran == 0  # a failed run is stored: not rerun unless asked
    retry = driver.run_sweep(spec, tmp_path, client=client, retry_failed=True, progress=False)
    assert (retry.retried, retry.ran, retry.skipped) == (1, 1, 1)
    assert sorted(ResultStore(tmp_path).read().column("index").to_pylist()) == [0, 1]


SLOW = ('scenario = "pothole"\n[grid]\nspeed = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5]\n'
        'm_wheel = [40.0, 50.0, 60.0]\n[fixed]\nduration = 3.0\nintegrator = "RK4"\ntimestep = 2.5e-4\n')  # 24 runs of ~0.1 s each


def test_a_killed_worker_loses_nothing(client, tmp_path):
    spec = parse_spec(SLOW)
    killed = []

    def kill_a_worker(path, done):
        if not killed:
            pid = next(iter(client.run(os.getpid).values()))
            os.kill(pid, signal.SIGKILL)
            killed.append(pid)

    outcome = driver.run_sweep(spec, tmp_path, client=client, chunk_size=2, progress=False, on_part=kill_a_worker)
    assert killed and outcome.ran == 24 and outcome.failed == 0
    table = ResultStore(tmp_path).read()
    assert sorted(table.column("index").to_pylist()) == list(range(24))
    client.wait_for_workers(2, timeout=60)  # the nanny restarts it: the next tests keep two


def _start_slow_sweep(tmp_path, *options, stderr=subprocess.DEVNULL, text=SLOW):
    """The SLOW spec (or ``text``) swept by `qc-mujoco sweep` in a subprocess of its own
    session, one run per task: (process, spec path, its ResultStore)."""
    spec_path = tmp_path / "slow.toml"
    spec_path.write_text(text)
    out = tmp_path / "out"
    argv = [str(spec_path), "--out", str(out), *options, "--chunk-size", "1", "--no-progress"]
    code = f"import sys; from qc_mujoco.cli import main; sys.exit(main(['sweep', *{argv!r}]))"
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=stderr, text=True)
    return proc, spec_path, ResultStore(out)


def _wait_for_a_part(proc, store) -> None:
    """Until the sweep has stored its first part (or ended, or 120 s passed)."""
    deadline = time.monotonic() + 120
    while not store.parts() and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.005)


def test_a_sweep_killed_mid_run_and_restarted_has_every_run_once(cluster, client, tmp_path):
    proc, spec_path, store = _start_slow_sweep(tmp_path, "--scheduler", cluster.scheduler_address)
    out = store.out
    try:
        _wait_for_a_part(proc, store)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    n_before = len(store.stored())
    assert 1 <= n_before < 24, n_before  # killed mid-sweep
    outcome = driver.run_sweep(parse_spec(SLOW, origin=str(spec_path)), out, client=client, progress=False)
    assert outcome.skipped == n_before and outcome.ran == 24 - n_before
    ids = store.read().column("run_id").to_pylist()
    assert len(ids) == len(set(ids)) == 24


def test_example_on_an_external_scheduler_and_worker(tmp_path, capsys):
    with external_scheduler(REPO) as address:
        spec = tmp_path / "example.toml"
        spec.write_text(EXAMPLE)
        status = main(["sweep", str(spec), "--out", str(tmp_path / "out"), "--scheduler", address, "--no-progress"])
        assert status == 0, capsys.readouterr().err
        assert "8 runs" in capsys.readouterr().out
        table = ResultStore(tmp_path / "out").read()
        assert table.num_rows == 8 and set(table.column("status").to_pylist()) == {"ok"}


# 240 runs of 3 s, ~100 s of work: the executor starts a local cluster for them
# (executor.in_process); the test stops the sweep after its first part.
LARGE = SLOW.replace("[40.0, 50.0, 60.0]", "[" + ", ".join(f"{30.0 + 2 * k}" for k in range(30)) + "]")


def test_sigterm_stops_the_local_cluster_and_keeps_what_is_stored(tmp_path):
    psutil = pytest.importorskip("psutil")
    proc, _, store = _start_slow_sweep(tmp_path, "--workers", "2", stderr=subprocess.PIPE, text=LARGE)
    try:
        _wait_for_a_part(proc, store)
        children = psutil.Process(proc.pid).children(recursive=True)
        assert children  # the local cluster's worker processes
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130 and "interrupted" in err
    gone, alive = psutil.wait_procs(children, timeout=30)
    assert not alive, alive
    n = len(store.stored())
    assert 1 <= n < 240


CHECK_LOCAL_CLUSTER = """
from qc_mujoco.pipeline import cluster
def settings():
    import os, dask
    return os.environ.get("MALLOC_TRIM_THRESHOLD_"), dask.config.get("distributed.worker.profile.enabled")
if __name__ == "__main__":
    with cluster.connect(workers=1) as client:
        (first,) = client.run(settings).values()
        client.restart()  # the nanny starts a new worker process, as after a lost worker
        (restarted,) = client.run(settings).values()
    print(first, restarted)
"""


def test_the_local_cluster_keeps_glibcs_adaptive_malloc(tmp_path):
    # cluster.LOCAL_CONFIG: Dask's nanny would set MALLOC_TRIM_THRESHOLD_=65536 in each worker,
    # which costs every run thousands of page faults; the cluster connect() starts has no such
    # variable and no statistical profiler, also in a worker the nanny restarts. In a fresh
    # interpreter, as `qc-mujoco sweep` is:
    # a nanny started with Dask's defaults copies the variable into its own process's
    # os.environ, where every later nanny of that process would find it (this one, after the
    # module's fixture cluster).
    script = tmp_path / "check.py"
    script.write_text(CHECK_LOCAL_CLUSTER)
    env = {k: v for k, v in os.environ.items() if k != "MALLOC_TRIM_THRESHOLD_"}
    out = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1] == "(None, False) (None, False)"
