"""`qc-mujoco run` writes its recording beside its own work (issue 17): Rerun is imported only
where a recording is written, by a forked process (recording.background) or, where this process
may not fork, on a thread; an import error is raised where the import was, and the process and
the thread are ended before the command returns, also after an error or a signal.

The import checks run in a fresh interpreter (this one has imported Rerun by now)."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import multiprocessing
from pathlib import Path

import pytest

import qc_mujoco as qc
from qc_mujoco import cli, recording
from qc_mujoco.recording import background
from qc_mujoco.errors import QcError

ROOT = Path(qc.__file__).resolve().parents[1]  # the children import this tree, not an installed one
SHORT = ["run", "--scenario", "pothole", "--duration", "0.5"]  # a short pass: its ladder has a rung


def _child(code: str, *args: str, cwd, start_new_session: bool = False) -> subprocess.CompletedProcess:
    """``start_new_session``: a process group of its own, to which it may send Ctrl-C's SIGINT."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=120, start_new_session=start_new_session)  # hang guard: each takes a few seconds


RERUN_AFTER = "import sys\nfrom qc_mujoco import cli\ntry:\n    cli.main(sys.argv[1:])\nexcept SystemExit:\n" \
              "    pass\nprint('rerun' in sys.modules, file=sys.stderr)\n"


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["run", "--help"], [*SHORT, "--no-recording"]],
                         ids=["help", "version", "run_help", "no_recording"])
def test_rerun_is_imported_only_for_a_recording(argv, tmp_path):
    proc = _child(RERUN_AFTER, *argv, cwd=tmp_path)
    assert proc.stderr.splitlines()[-1] == "False", proc.stderr
    assert list(tmp_path.iterdir()) == []


# The command as RERUN_AFTER runs it, where this process may not fork (a runtime named in
# FORK_UNSAFE loaded: qc_mujoco.cli, loaded before the writer is forked early, stands in for it).
NO_FORK = RERUN_AFTER.replace("from qc_mujoco import cli\n", "from qc_mujoco import cli\n"
                              "import qc_mujoco.recording.background as b\nb.FORK_UNSAFE = ('qc_mujoco.cli',)\n")


def test_a_recording_is_written_by_a_forked_process(tmp_path):
    proc = _child(RERUN_AFTER, *SHORT, "--rrd", "run.rrd", cwd=tmp_path)
    assert proc.stderr.splitlines()[-1] == "False", proc.stderr  # the command's own process: no Rerun
    assert (tmp_path / "run.rrd").is_file() and proc.returncode == 0
    assert f"recording: run.rrd" in proc.stdout


def test_where_it_may_not_fork_rerun_is_imported_here_and_the_file_is_the_same(tmp_path):
    forked = _child(RERUN_AFTER, *SHORT, "--rrd", "forked.rrd", cwd=tmp_path)
    here = _child(NO_FORK, *SHORT, "--rrd", "here.rrd", cwd=tmp_path)
    assert here.stderr.splitlines()[-1] == "True", here.stderr  # the check above can fail
    assert forked.returncode == here.returncode == 0
    compare = subprocess.run([sys.executable, "-m", "rerun", "rrd", "compare", "forked.rrd", "here.rrd"],
                             capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert compare.returncode == 0, compare.stderr  # the advice, found meanwhile, is in neither


@pytest.mark.parametrize("code", [RERUN_AFTER, NO_FORK], ids=["forked", "thread"])
def test_rerun_import_error_is_raised_where_the_recording_is_written(code, tmp_path):
    # sys.modules[name] = None: "import rerun" raises ImportError, as where it is not installed.
    code = code.replace("import sys\n", "import sys\nsys.modules['rerun'] = None\n", 1)
    proc = _child(code, *SHORT, cwd=tmp_path)
    assert proc.returncode == 1, proc.stderr
    assert "ModuleNotFoundError: import of rerun halted" in proc.stderr, proc.stderr
    assert f"{ROOT / 'qc_mujoco' / 'recording' / 'stream.py'}\", line" in proc.stderr  # the import's own traceback, kept
    assert not (tmp_path / "out" / "recordings").exists() or not any((tmp_path / "out" / "recordings").iterdir())
    proc = _child(code, *SHORT, "--no-recording", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr  # no recording: Rerun is not needed


@pytest.mark.parametrize("fork", [True, False], ids=["forked", "thread"])
def test_the_writer_is_ended_when_the_recording_fails(fork, monkeypatch, tmp_path, capsys):
    def refuse(result, path=None, **options):
        raise QcError("cannot write the recording (test)")

    monkeypatch.setattr(recording, "save", refuse)  # the forked process inherits it
    monkeypatch.setattr(background, "can_fork", lambda: fork)
    monkeypatch.chdir(tmp_path)
    assert cli.main([*SHORT, "--rrd", "run.rrd", "--no-cache"]) == cli.EXIT_BAD_INPUT
    assert capsys.readouterr().err == "qc-mujoco run: error: cannot write the recording (test)\n"
    assert not [t for t in threading.enumerate() if t.name.startswith("qc-run")]  # joined
    assert multiprocessing.active_children() == []  # and the process ended
    assert list(tmp_path.iterdir()) == []


INTERRUPTED_BESIDE_IMPORT = """\
import multiprocessing, os, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # a shell's background job ignores it
from qc_mujoco import api, cli
import qc_mujoco.cli.run
import qc_mujoco.recording.background as b
b.FORK_UNSAFE = ("qc_mujoco.cli",) if sys.argv[2] == "thread" else b.FORK_UNSAFE

def signalled(*args, **kwargs):  # the run starts while Rerun is imported beside it
    if sys.argv[1] == "SIGINT":  # Ctrl-C: to the terminal's whole process group
        os.killpg(0, signal.SIGINT)
    else:
        os.kill(os.getpid(), signal.SIGTERM)
    return signal.pause()

api.run = signalled
code = cli.main(["run", "--rrd", "run.rrd"])
assert multiprocessing.active_children() == [], multiprocessing.active_children()  # the writer has ended
sys.exit(code)
"""


@pytest.mark.parametrize("how", ["forked", "thread"])
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_interrupt_during_the_background_import_ends_in_one_line(sig, how, tmp_path):
    proc = _child(INTERRUPTED_BESIDE_IMPORT, sig, how, cwd=tmp_path, start_new_session=True)
    assert (proc.returncode, proc.stderr, proc.stdout) == (130, "qc-mujoco run: interrupted\n", "")
    assert list(tmp_path.iterdir()) == []


def test_where_no_process_can_be_started_the_file_is_written_here(monkeypatch, tmp_path, capsys):
    def refused(self):
        raise OSError(11, "Resource temporarily unavailable")  # EAGAIN: no process to be had

    monkeypatch.setattr(background, "can_fork", lambda: True)
    monkeypatch.setattr(multiprocessing.context.ForkProcess, "start", refused)
    monkeypatch.chdir(tmp_path)
    assert cli.main([*SHORT, "--rrd", "run.rrd", "--no-cache"]) == 0
    assert "recording: run.rrd" in capsys.readouterr().out and (tmp_path / "run.rrd").stat().st_size > 0
    assert multiprocessing.active_children() == []
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]


# Ctrl-C in the instant the writer is forked (a hook run in the new process, before any of its
# code): held until the writer has set its own handlers, which drop it. It used to run the
# command's handler there, inside an at-fork hook: "Exception ignored in: ..." on stderr.
SIGINT_AT_FORK = """\
import os, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # a shell's background job ignores it
from qc_mujoco import cli
import qc_mujoco.recording.background as b
assert b.can_fork()
os.register_at_fork(after_in_child=lambda: os.kill(os.getpid(), signal.SIGINT))
sys.exit(cli.main(["run", "--scenario", "pothole", "--duration", "0.5", "--rrd", "run.rrd"]))
"""


def test_ctrl_c_as_the_writer_is_forked_is_not_the_writers(tmp_path):
    proc = _child(SIGINT_AT_FORK, cwd=tmp_path)
    assert (proc.returncode, proc.stderr) == (0, ""), proc.stderr
    assert (tmp_path / "run.rrd").stat().st_size > 0 and "recording: run.rrd" in proc.stdout
