"""`qc-mujoco run` forks its recording's writer before its own imports (recording.background.
start_early), so that Rerun's import runs beside them (issue 17: the default run within 1.0 s).
That pays only while the writer imports neither MuJoCo nor SciPy (0.26 s of the 0.4 s the
command imports): it reads plain data. And a writer no Recorder took is ended with the command.

Each case runs the command line in a fresh interpreter: this one has imported everything."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import qc_mujoco as qc

ROOT = Path(qc.__file__).resolve().parents[1]
HEAVY = ("mujoco", "scipy")


def _child(code: str, *args: str, cwd) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=120)  # hang guard: each takes a few seconds


# The writer reports, once the file is written, which modules it had imported and when it was
# forked: before this process imported MuJoCo (the first start), or later.
WRITER_REPORTS = """\
import sys
import qc_mujoco.recording.background as b
written, fork = b._write, b._fork
def _write(conn):
    outcome = written(conn)
    heavy = sorted(m for m in sys.modules if m.partition(".")[0] in %r)
    print("writer imported:", heavy, file=sys.stderr)
    return outcome
def _fork():
    print("forked after MuJoCo's import:", "mujoco" in sys.modules, file=sys.stderr)
    return fork()
b._write, b._fork = _write, _fork
from qc_mujoco import cli
sys.exit(cli.main(sys.argv[1:]))
""" % (HEAVY,)


def test_the_writer_is_forked_first_and_imports_neither_mujoco_nor_scipy(tmp_path):
    proc = _child(WRITER_REPORTS, "run", "--scenario", "pothole", "--duration", "0.5", "--rrd", "run.rrd",
                  cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "forked after MuJoCo's import: False" in proc.stderr.splitlines(), proc.stderr
    assert "writer imported: []" in proc.stderr.splitlines(), proc.stderr
    assert (tmp_path / "run.rrd").stat().st_size > 0


def test_the_recording_read_back_needs_neither_mujoco_nor_scipy(tmp_path):
    # What the writer unpickles and the modules it logs with (Rerun aside), in a fresh interpreter.
    code = ("import sys\nimport qc_mujoco.pipeline.result, qc_mujoco.sim.records, linear_ref\n"
            "import qc_mujoco.recording.scene, qc_mujoco.recording.series, qc_mujoco.recording.stream\n"
            f"print(sorted(m for m in sys.modules if m.partition('.')[0] in {HEAVY!r}))\n")
    proc = _child(code, cwd=tmp_path)
    assert (proc.returncode, proc.stdout) == (0, "[]\n"), proc.stderr


def test_a_writer_no_recorder_took_ends_with_the_command(tmp_path):
    # Bad input, found before any Recorder: exit 2, the early writer ended, nothing written.
    code = WRITER_REPORTS.replace("sys.exit(cli.main(sys.argv[1:]))", """\
import multiprocessing
try:
    status = cli.main(sys.argv[1:])
except SystemExit as exc:  # argparse's usage error
    status = exc.code
print("children:", multiprocessing.active_children(), file=sys.stderr)
sys.exit(status)""")
    for bad, named in ((["--scenario", "potholes"], "potholes"), (["--vehicle", "bus"], "bus")):  # ours, argparse's
        proc = _child(code, "run", *bad, "--rrd", "run.rrd", cwd=tmp_path)
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.splitlines()
        assert "forked after MuJoCo's import: False" in lines and lines[-1] == "children: []", proc.stderr
        assert "error:" in lines[-2] and named in lines[-2], proc.stderr
        assert list(tmp_path.iterdir()) == []


# Ctrl-C (to the whole process group, as a terminal sends it) while the command imports its
# modules, the writer forked already: the command's one line, the writer ended (it ignores
# Ctrl-C), nothing written.
INTERRUPTED_IMPORTING = """\
import multiprocessing, os, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)  # a shell's background job ignores it
from qc_mujoco import cli
import qc_mujoco.recording.background as b
built = cli.build_parser
def build_parser(*args, **kwargs):
    assert b._early is not None  # the writer is running
    os.killpg(0, signal.SIGINT)
    return built(*args, **kwargs)
cli.build_parser = build_parser
status = cli.main(["run", "--rrd", "run.rrd"])
print("children:", multiprocessing.active_children(), file=sys.stderr)
sys.exit(status)
"""


def test_ctrl_c_during_the_commands_imports_ends_the_early_writer(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-c", INTERRUPTED_IMPORTING], capture_output=True, text=True,
                          cwd=tmp_path, env=env, timeout=120, start_new_session=True)  # a group of its own
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr.splitlines() == ["qc-mujoco run: interrupted", "children: []"], proc.stderr
    assert list(tmp_path.iterdir()) == []
