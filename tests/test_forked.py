"""The executor's forked workers (qc_mujoco.pipeline.forked): a task's exception raised here with
its worker's traceback, a worker that dies named, Ctrl-C to the process group and SIGTERM to this
process end every worker; none outlives the call."""

import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from qc_mujoco.pipeline import forked
from qc_mujoco.pipeline.executor import CLUSTER_START_S, Task, run_tasks

pytestmark = pytest.mark.skipif(not forked.can_fork(), reason="this platform cannot fork")
REPO = Path(__file__).resolve().parents[1]


def _value(x):  # module level: the workers resolve it by name
    if x == "fail":
        raise ValueError("case fail failed")
    if x == "die":
        os._exit(3)
    time.sleep(0.05)
    return x * 2


def _tasks(*xs) -> list:
    return [Task(f"{__name__}:_value", (x,), str(x), CLUSTER_START_S) for x in xs]


def test_results_come_in_task_order_from_the_workers():
    out = run_tasks(_tasks(1, 2, 3, 4, 5), cache=False, progress=False, workers=2)
    assert out.where == "local processes" and out.results == (2, 4, 6, 8, 10)
    assert not multiprocessing.active_children()


def test_a_task_exception_is_raised_here_with_the_workers_traceback():
    with pytest.raises(ValueError, match="case fail failed") as info:
        run_tasks(_tasks(1, "fail", 2), cache=False, progress=False, workers=2)
    assert "_value" in str(info.value.__cause__)  # the worker's traceback, as text
    assert not multiprocessing.active_children()


def test_a_worker_that_dies_is_named_and_the_others_are_stopped():
    with pytest.raises(forked.WorkerDied, match="exit code 3"):
        run_tasks(_tasks(1, "die", 2), cache=False, progress=False, workers=2)
    assert not multiprocessing.active_children()


# Sleeps long enough to be interrupted; prints its workers' pids once they run.
SLOW = """
import os, sys, time
from qc_mujoco.fileio import files
from qc_mujoco.pipeline.executor import CLUSTER_START_S, Task, run_tasks
sys.path.insert(0, {tests!r})
with files.terminate_as_interrupt():
    tasks = [Task("test_forked:_sleep", (k,), str(k), CLUSTER_START_S) for k in range(4)]
    try:
        run_tasks(tasks, cache=False, progress=False, workers=2)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        sys.exit(130)
"""


def _sleep(k):
    os.write(1, f"{os.getpid()}\n".encode())  # one write: the two workers' lines never interleave
    time.sleep(60)


@pytest.mark.parametrize("how", ["Ctrl-C to the group", "SIGTERM to the parent"])
def test_an_interrupt_ends_every_worker(how):
    psutil = pytest.importorskip("psutil")
    proc = subprocess.Popen([sys.executable, "-c", SLOW.format(tests=str(Path(__file__).parent))], cwd=REPO,
                            start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONPATH": str(REPO)})
    try:
        pids = [int(proc.stdout.readline()) for _ in range(2)]  # both workers are in a task
        workers = [psutil.Process(pid) for pid in pids]
        if how.startswith("Ctrl-C"):
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGTERM)
        out, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert (proc.returncode, out.strip(), err) == (130, "interrupted", "")
    _, alive = psutil.wait_procs(workers, timeout=10)
    assert not alive, alive
