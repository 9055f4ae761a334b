"""`qc-mujoco run` imports Rerun on a thread beside its own work (issue 17): Rerun is imported
only where a recording is written, an import error is raised where the import was, and the
thread is joined before the command returns, also after an error or a signal.

The import checks run in a fresh interpreter (this one has imported Rerun by now)."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

import qc_mujoco as qc
from qc_mujoco import cli, recording
from qc_mujoco.errors import QcError

ROOT = Path(qc.__file__).resolve().parents[1]  # the children import this tree, not an installed one
SHORT = ["run", "--scenario", "pothole", "--duration", "0.5"]  # a short pass: its ladder has a rung


def _child(code: str, *args: str, cwd) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=120)  # hang guard: each takes a few seconds


RERUN_AFTER = "import sys\nfrom qc_mujoco import cli\ntry:\n    cli.main(sys.argv[1:])\nexcept SystemExit:\n" \
              "    pass\nprint('rerun' in sys.modules, file=sys.stderr)\n"


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["run", "--help"], [*SHORT, "--no-recording"]],
                         ids=["help", "version", "run_help", "no_recording"])
def test_rerun_is_imported_only_for_a_recording(argv, tmp_path):
    proc = _child(RERUN_AFTER, *argv, cwd=tmp_path)
    assert proc.stderr.splitlines()[-1] == "False", proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_recording_imports_rerun(tmp_path):  # the check above can fail
    proc = _child(RERUN_AFTER, *SHORT, "--rrd", "run.rrd", cwd=tmp_path)
    assert proc.stderr.splitlines()[-1] == "True", proc.stderr
    assert (tmp_path / "run.rrd").is_file()


def test_rerun_import_error_is_raised_where_the_recording_is_written(tmp_path):
    # sys.modules[name] = None: "import rerun" raises ImportError, as where it is not installed.
    code = ("import sys\nsys.modules['rerun'] = None\nfrom qc_mujoco import cli\n"
            "print(cli.main(sys.argv[1:] + ['--no-recording']))\ncli.main(sys.argv[1:])\n")
    proc = _child(code, *SHORT, cwd=tmp_path)
    assert proc.stdout.splitlines()[-1] == "0"  # no recording: Rerun is not needed
    last = proc.stderr.rstrip().splitlines()[-1]
    assert proc.returncode == 1 and last.startswith("ModuleNotFoundError: import of rerun halted"), proc.stderr
    assert f"{ROOT / 'qc_mujoco' / 'recording' / 'stream.py'}\", line" in proc.stderr  # the import's own traceback, kept


def test_the_thread_is_joined_when_the_recording_fails(monkeypatch, tmp_path, capsys):
    def refuse(result, path=None):
        raise QcError("cannot write the recording (test)")

    monkeypatch.setattr(recording, "save", refuse)
    monkeypatch.chdir(tmp_path)
    assert cli.main([*SHORT, "--rrd", "run.rrd", "--no-cache"]) == cli.EXIT_BAD_INPUT
    assert capsys.readouterr().err == "qc-mujoco run: error: cannot write the recording (test)\n"
    assert not [t for t in threading.enumerate() if t.name.startswith("qc-run")]  # joined
    assert list(tmp_path.iterdir()) == []


INTERRUPTED_BESIDE_IMPORT = """\
import os, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # a shell's background job ignores it
from qc_mujoco import api, cli
import qc_mujoco.cli.run

def signalled(*args, **kwargs):  # the run starts while Rerun is imported on the thread beside it
    os.kill(os.getpid(), getattr(signal, sys.argv[1]))
    return signal.pause()

api.run = signalled
sys.exit(cli.main(["run", "--rrd", "run.rrd"]))
"""


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_interrupt_during_the_background_import_ends_in_one_line(sig, tmp_path):
    proc = _child(INTERRUPTED_BESIDE_IMPORT, sig, cwd=tmp_path)
    assert (proc.returncode, proc.stderr, proc.stdout) == (130, "qc-mujoco run: interrupted\n", "")
    assert list(tmp_path.iterdir()) == []
