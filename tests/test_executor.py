"""The task executor (qc_mujoco.pipeline.executor) and the codec under it: results in task
order, cache hits read back without work, a corrupt entry recomputed, the same results in
this process and on a local Dask cluster, and dataclasses rebuilt only from our packages."""

import dataclasses
import os
import sys

import numpy as np
import pytest

import linear_ref
from qc_mujoco.pipeline import cache, codec
from qc_mujoco.pipeline.executor import CLUSTER_START_S, Task, run_tasks
from qc_mujoco.analyses.validation.agreement import CellRun
from qc_mujoco.analyses.validation.config import QUICK

# Two real tasks of the validation matrix: one convergence batch (every integrator on the
# road step at 2 ms, ~0.3 s) and MuJoCo-free linear modes of a preset (complex eigenvectors).
CONV = "qc_mujoco.analyses.validation.matrix:part_task"


def _tasks(cost_s: float = 0.1) -> list:
    return [Task(CONV, ("convergence", "ice", "road_step", 2e-3), "conv 2 ms", cost_s),
            Task("linear_ref:modes", (linear_ref.PRESETS["ev"],), "modes ev", cost_s),
            Task(CONV, ("convergence", "ev", "road_step", 4e-3), "conv 4 ms", cost_s)]


def _digest(results) -> str:
    return cache.digest(tuple(results))


def test_results_come_in_task_order_and_a_second_run_is_all_cache_hits(tmp_path):
    first = run_tasks(_tasks(), cache=tmp_path / "c", progress=False)
    assert (first.hits, first.computed, first.where) == (0, 3, "process")
    assert np.array_equal(first.results[1].freqs_hz, linear_ref.modes(linear_ref.PRESETS["ev"]).freqs_hz)
    assert first.results[0].value != first.results[2].value  # different tasks, different errors
    told = []
    again = run_tasks(_tasks(), cache=tmp_path / "c", progress=lambda label, cost: told.append(label))
    assert (again.hits, again.computed, again.where) == (3, 0, "cache")
    assert told == ["conv 2 ms", "modes ev", "conv 4 ms"]
    assert _digest(again.results) == _digest(first.results)  # byte for byte the same data


def test_a_corrupt_entry_is_recomputed_and_rewritten(tmp_path):
    folder = tmp_path / "c"
    first = run_tasks(_tasks(), cache=folder, progress=False)
    victim = cache.RunCache(folder).path(_tasks()[1].key)
    victim.write_bytes(victim.read_bytes()[:100])  # truncated, as a killed writer without atomic rename would
    again = run_tasks(_tasks(), cache=folder, progress=False)
    assert (again.hits, again.computed) == (2, 1)
    assert _digest(again.results) == _digest(first.results)
    assert codec.loads(victim.read_bytes(), header={}) is not None  # rewritten whole


def test_no_cache_computes_everything_and_stores_nothing(tmp_path):
    out = run_tasks(_tasks(), cache=False, progress=False)
    assert (out.hits, out.computed) == (0, 3)
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("fork", [True, False], ids=["local processes", "local cluster"])
def test_local_workers_give_what_this_process_gives(tmp_path, monkeypatch, fork):
    from qc_mujoco.pipeline import forked

    here = run_tasks(_tasks(), cache=False, progress=False, workers=1)
    # Estimated costs above a cluster's start send the tasks to 2 workers: forked from this
    # process, or (where it may not fork) a local Dask cluster's.
    monkeypatch.setattr(forked, "can_fork", lambda: fork)
    there = run_tasks(_tasks(cost_s=CLUSTER_START_S), cache=tmp_path / "c", progress=False, workers=2)
    assert (here.where, there.where) == ("process", "local processes" if fork else "local cluster")
    assert _digest(there.results) == _digest(here.results)


def test_a_task_key_follows_its_function_and_arguments():
    a, b, c = _tasks()
    assert a.key == Task(a.function, a.args, "another label", 99.0).key  # label and cost are not inputs
    assert len({a.key, b.key, c.key}) == 3
    assert a.key != Task(a.function, ("convergence", "ice", "road_step", 1e-3), "x").key


def test_frozen_dataclasses_of_our_packages_round_trip():
    cell = CellRun(0.01, float("nan"), "z_s", "pass", "ok", False, True, -3.5, -2.0, 0.02, True, 1, 0, 0,
                   1e-3, float("nan"), 5e-3)
    value = {"config": QUICK, "cell": cell, "modes": linear_ref.modes(linear_ref.PRESETS["ice"]),
             "z": np.complex128(1 - 2j)}
    back = codec.loads(codec.pack(*codec.encode(value), header={}), header={})
    assert back["config"] == QUICK and back["z"] == np.complex128(1 - 2j)
    assert repr(back["cell"]) == repr(cell)  # nan != nan, so compare the text
    assert np.array_equal(back["modes"].shapes, value["modes"].shapes)


def test_other_types_are_refused_and_never_imported():
    @dataclasses.dataclass(frozen=True)
    class Local:
        x: int

    with pytest.raises(TypeError, match="cannot store"):
        codec.encode(Local(1))
    with pytest.raises(TypeError, match="cannot store"):
        codec.encode(os.stat_result((0,) * 10))
    assert "xml.dom.minidom" not in sys.modules  # the test below must not be the one importing it
    structure = {"$dataclass": "xml.dom.minidom:Node", "$id": 0, "fields": {}}
    with pytest.raises(codec.CodecError, match="only frozen dataclasses of qc_mujoco, linear_ref"):
        codec.decode(structure, [])
    assert "xml.dom.minidom" not in sys.modules
    with pytest.raises(codec.CodecError, match="not a frozen dataclass"):
        codec.decode({"$dataclass": "qc_mujoco.analyses.validation.config:RunLog", "$id": 0, "fields": {}}, [])


def test_a_batch_stays_in_this_process_while_a_cluster_would_not_pay():
    from qc_mujoco.pipeline.executor import GIL_SHARE, IN_PROCESS_LOSS, in_process

    # On 2 cores a batch runs IN_PROCESS_LOSS slower here: the cluster pays once the loss
    # exceeds its start, at CLUSTER_START_S * 2 / (IN_PROCESS_LOSS - 1) of work.
    even = CLUSTER_START_S * 2 / (IN_PROCESS_LOSS - 1)
    assert in_process(0.99 * even, workers=2, batch=True) and not in_process(1.01 * even, workers=2, batch=True)
    # On 16 cores the GIL bounds the threads here (1 / GIL_SHARE of them busy): far sooner.
    even_16 = CLUSTER_START_S / (GIL_SHARE * IN_PROCESS_LOSS - 1 / 16)
    assert in_process(0.99 * even_16, workers=16, batch=True) and not in_process(1.01 * even_16, workers=16, batch=True)
    # Plain tasks run one after another here: only work below one cluster start stays.
    assert in_process(0.99 * CLUSTER_START_S, workers=2, batch=False)
    assert not in_process(CLUSTER_START_S, workers=2, batch=False)
