"""The executor's forked workers (qc_mujoco.pipeline.forked): a task's exception raised here with
its worker's traceback, a worker that dies named, Ctrl-C to the process group and SIGTERM to this
process end every worker; none outlives the call."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from qc_mujoco.pipeline import forked
from qc_mujoco.pipeline.executor import CLUSTER_START_S, Task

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


# Each case in a fresh interpreter: where this one has loaded JAX (the engine tests), it may not
# fork and the executor rightly goes to Dask instead.
CASE = """
import json, multiprocessing, sys
sys.path.insert(0, {tests!r})
import test_forked as t
from qc_mujoco.pipeline import forked
from qc_mujoco.pipeline.executor import run_tasks
assert forked.can_fork()
try:
    out = run_tasks(t._tasks(*json.loads(sys.argv[1])), cache=False, progress=False, workers=2)
    answer = {{"where": out.where, "results": list(out.results)}}
except Exception as exc:
    answer = {{"error": type(exc).__name__, "message": str(exc), "cause": str(exc.__cause__)}}
answer["children"] = len(multiprocessing.active_children())  # none outlives the call
print(json.dumps(answer))
"""


def _case(*xs) -> dict:
    done = subprocess.run([sys.executable, "-c", CASE.format(tests=str(Path(__file__).parent)), json.dumps(xs)],
                          cwd=REPO, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(REPO)})
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1])


def test_results_come_in_task_order_from_the_workers():
    assert _case(1, 2, 3, 4, 5) == {"where": "local processes", "results": [2, 4, 6, 8, 10], "children": 0}


def test_a_task_exception_is_raised_here_with_the_workers_traceback():
    out = _case(1, "fail", 2)
    assert (out["error"], out["message"], out["children"]) == ("ValueError", "case fail failed", 0)
    assert "_value" in out["cause"]  # the worker's traceback, as text


def test_ctrl_c_as_a_worker_is_forked_is_the_commands_not_the_workers():
    # A hook run in each new worker before any of its code signals it: held until the worker has
    # set its own handlers, which drop it (it used to raise there: "Exception ignored in: ...").
    hook = "import os, signal\nos.register_at_fork(after_in_child=lambda: os.kill(os.getpid(), signal.SIGINT))\n"
    done = subprocess.run([sys.executable, "-c", hook + CASE.format(tests=str(Path(__file__).parent)),
                           json.dumps([1, 2, 3])], cwd=REPO, capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(REPO)})
    assert (done.returncode, done.stderr) == (0, ""), done.stderr
    assert json.loads(done.stdout.splitlines()[-1]) == {"where": "local processes", "results": [2, 4, 6],
                                                        "children": 0}


def test_a_worker_that_dies_is_named_and_the_others_are_stopped():
    out = _case(1, "die", 2)
    assert out["error"] == "WorkerDied" and "exit code 3" in out["message"] and out["children"] == 0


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


def _worker_state(x):  # module level: the workers resolve it by name
    import gc

    return [forked.in_worker(), gc.get_freeze_count() > 0]


# What a task sees in a worker, and what this process has after: one MuJoCo thread per task there
# (forked.in_worker), the parent's objects frozen there (forked.heap_frozen), none frozen here after.
STATE = """
import gc, json, sys
sys.path.insert(0, {tests!r})
from qc_mujoco.pipeline import forked
from qc_mujoco.pipeline.executor import CLUSTER_START_S, Task, run_tasks
tasks = [Task("test_forked:_worker_state", (k,), str(k), CLUSTER_START_S) for k in range(3)]
out = run_tasks(tasks, cache=False, progress=False, workers=2)
print(json.dumps({{"where": out.where, "results": list(out.results), "here": [forked.in_worker(),
                  gc.get_freeze_count()]}}))
"""


def test_workers_know_they_are_workers_and_keep_the_parents_objects_frozen():
    done = subprocess.run([sys.executable, "-c", STATE.format(tests=str(Path(__file__).parent))], cwd=REPO,
                          capture_output=True, text=True, timeout=120, env={**os.environ, "PYTHONPATH": str(REPO)})
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.splitlines()[-1]) == {
        "where": "local processes", "results": [[True, True]] * 3, "here": [False, 0]}
