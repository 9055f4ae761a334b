"""Ctrl-C to a sweep's process group (issue 15): a terminal sends SIGINT to every process
of the group, the sweep's local Dask workers included. Only "interrupted" may be printed
(no worker tracebacks), the exit status is 130 and nothing is left running."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import qc_mujoco

from qc_mujoco.analyses.sweep.store import ResultStore

psutil = pytest.importorskip("psutil")
pytest.importorskip("distributed")

REPO = Path(qc_mujoco.__file__).resolve().parents[1]  # the code under test: subprocesses run it
SMALL = ('scenario = "pothole"\n[grid]\nspeed = [1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5]\n'
         'm_wheel = [40.0, 50.0, 60.0]\n[fixed]\nduration = 3.0\nintegrator = "RK4"\ntimestep = 2.5e-4\n')  # 24 runs of ~0.4 s: in this process
# 240 runs at the previous default setting (RK4 at 0.25 ms), estimated at ~100 s of work: enough for the executor to start a local cluster
# (executor.in_process). Each test stops it after its first part, so it never runs them all.
LARGE = SMALL.replace("[40.0, 50.0, 60.0]", "[" + ", ".join(f"{30.0 + 2 * k}" for k in range(30)) + "]")


def _interrupt(tmp_path, text: str, *, local_cluster: bool):
    """`qc-mujoco sweep` of ``text`` in a process group of its own, sent SIGINT once it
    stored a part: (exit status, stderr, the sweep's ResultStore)."""
    spec = tmp_path / "slow.toml"
    spec.write_text(text)
    store = ResultStore(tmp_path / "out")
    argv = [str(spec), "--out", str(store.out), "--workers", "2", "--chunk-size", "1", "--no-progress"]
    code = f"import sys; from qc_mujoco.cli import main; sys.exit(main(['sweep', *{argv!r}]))"
    # SIGINT as a terminal delivers it: to a process group of its own, with SIGINT's default
    # disposition (a shell's background job would inherit it ignored).
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    children = []
    try:
        deadline = time.monotonic() + 120
        while not store.parts() and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.005)
        assert proc.poll() is None, proc.communicate()[1][-3000:]  # still working: interrupted mid-sweep
        children = psutil.Process(proc.pid).children(recursive=True)
        assert bool(children) == local_cluster  # the local cluster's workers, in the same process group
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    _, alive = psutil.wait_procs(children, timeout=30)
    assert not alive, alive
    return proc.returncode, err, store


@pytest.mark.parametrize("text, local_cluster, n", [(LARGE, True, 240), (SMALL, False, 24)],
                         ids=["local cluster", "in this process"])
def test_ctrl_c_to_the_process_group_prints_one_line(tmp_path, text, local_cluster, n):
    status, err, store = _interrupt(tmp_path, text, local_cluster=local_cluster)
    assert status == 130, err[-3000:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-3000:]
    assert err.strip().splitlines() == ["qc-mujoco sweep: interrupted"], err[-3000:]
    assert 1 <= len(store.stored()) < n  # what was stored is kept


def test_the_worker_preload_ignores_sigint_in_the_main_thread_only():
    code = ("import signal, threading; from qc_mujoco.pipeline import cluster as w; "
            "t = threading.Thread(target=lambda: print(w.ignore_sigint())); t.start(); t.join(); "
            "print(signal.getsignal(signal.SIGINT) is signal.default_int_handler); "
            "w.dask_setup(None); print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN)")
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    assert out.stdout.split() == ["False", "True", "True"], out.stderr
    from qc_mujoco.pipeline import cluster

    assert cluster.__name__ in cluster.LOCAL_CONFIG["distributed.worker.preload"]
