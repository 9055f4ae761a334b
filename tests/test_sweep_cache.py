"""Sweeps on the one executor (issue 16): the run cache shared by sweeps and studies, the
in-process mode of a small grid giving the rows the cluster gives, and --cache / --no-cache
on the command line."""

import math

import pytest

from qc_mujoco.analyses.studies import common
from qc_mujoco.analyses.sweep import driver
from qc_mujoco.analyses.sweep.spec import parse_spec
from qc_mujoco.analyses.sweep.store import ResultStore
from qc_mujoco.cli import main
from qc_mujoco.pipeline import cache as run_cache

SPEC = 'scenario = "pothole"\n[grid]\nvehicle = ["ice", "ev"]\nspeed = [2.0, 4.0]\n[fixed]\nduration = 1.0\n'
# The same four runs as a study declares its sweeps (a dict written as TOML): other text,
# another order of the axes, the duration on the grid.
STUDY_SWEEP = {"scenario": "pothole", "description": "a study's sweep", "grid": {"speed": [2.0, 4.0],
               "vehicle": ["ice", "ev"], "duration": [1.0]}}
TIMING = {"wall_time_s", "engine_wall_time_s", "worker"}  # measurements of the machine


def _rows(out) -> dict:
    return {r["run_id"]: r for r in ResultStore(out).read().to_pylist()}


def _same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def _refuse_to_compute(monkeypatch):
    def computed(*args, **kwargs):
        raise AssertionError("a run was computed")

    monkeypatch.setattr(driver, "run_chunk", computed)


def test_a_study_reads_back_what_a_sweep_computed(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    first = driver.run_sweep(parse_spec(SPEC), tmp_path / "sweep", cache=cache, progress=False)
    assert (first.ran, first.cached, first.where) == (4, 0, "process")
    _refuse_to_compute(monkeypatch)  # from here on, a run computed fails the test
    spec = common.sweep_spec(STUDY_SWEEP, origin="study")
    (again,) = common.run_sweeps({"pothole": spec}, tmp_path / "study", cache=cache, progress=False).values()
    assert (again.ran, again.cached, again.where) == (4, 4, "cache")
    a, b = _rows(tmp_path / "sweep"), _rows(tmp_path / "study" / common.SWEEPS_DIR / "pothole")
    assert a.keys() == b.keys()  # the same runs: the same run_ids
    for run_id, row in a.items():
        assert all(_same(row[k], b[run_id][k]) for k in row.keys() - {"index"}), run_id  # timings included


def test_failed_runs_are_not_cached(tmp_path):
    spec = parse_spec('scenario = "pothole"\n[grid]\nm_wheel = [0.5, 60.0]\n[fixed]\nduration = 0.5\n')
    first = driver.run_sweep(spec, tmp_path / "a", cache=tmp_path / "c", progress=False)
    again = driver.run_sweep(spec, tmp_path / "b", cache=tmp_path / "c", progress=False)
    assert (first.failed, first.cached) == (1, 0)
    assert (again.failed, again.cached) == (1, 1)  # the failed run is run again, the other read back


@pytest.mark.parametrize("workers", [1, 2])
def test_this_process_gives_the_rows_of_the_local_cluster(tmp_path, workers):
    distributed = pytest.importorskip("distributed")
    here = driver.run_sweep(parse_spec(SPEC), tmp_path / "here", workers=workers, progress=False)
    assert here.where == "process"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address="127.0.0.1:0") as lc, distributed.Client(lc) as client:
        there = driver.run_sweep(parse_spec(SPEC), tmp_path / "there", client=client, progress=False)
    assert there.where == lc.scheduler_address and there.ran == here.ran == 4
    a, b = _rows(tmp_path / "here"), _rows(tmp_path / "there")
    assert a.keys() == b.keys()
    for run_id, row in a.items():
        assert all(_same(row[k], b[run_id][k]) for k in row.keys() - TIMING), run_id


def test_the_command_takes_cache_and_no_cache(tmp_path, capsys, monkeypatch):
    spec = tmp_path / "spec.toml"
    spec.write_text(SPEC)
    cache = tmp_path / "cache"
    assert main(["sweep", str(spec), "--out", str(tmp_path / "a"), "--cache", str(cache), "--no-progress"]) == 0
    assert "read from the run cache" not in capsys.readouterr().out
    assert main(["sweep", str(spec), "--out", str(tmp_path / "b"), "--no-cache", "--no-progress"]) == 0
    assert not run_cache.default_folder().exists()  # --no-cache: not the user's cache folder either
    n_entries = len(list(cache.glob("run-*.npz")))
    assert n_entries == 4
    _refuse_to_compute(monkeypatch)
    assert main(["sweep", str(spec), "--out", str(tmp_path / "c"), "--cache", str(cache), "--no-progress"]) == 0
    assert "4 of them read from the run cache" in capsys.readouterr().out
    assert len(list(cache.glob("run-*.npz"))) == n_entries
    not_a_folder = tmp_path / "file"
    not_a_folder.write_text("x")
    assert main(["sweep", str(spec), "--out", str(tmp_path / "d"), "--cache", str(not_a_folder)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cache folder" in err and not (tmp_path / "d").exists()
