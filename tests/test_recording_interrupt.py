"""An interrupted recording (Ctrl-C or SIGTERM while `qc-mujoco run` writes the .rrd) ends
with the one line "interrupted" and nothing after it: no Rerun "Dropping data" warning
(issue 15, section 3), no file, no temporary; where the file is written by a forked process
(recording.background) as where it is written by the command's own."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

# The child runs the real command line and signals itself once the series are logged
# (Rerun's stream then holds the scene and every series, ~1 MB not yet written): the
# signal arrives while recording, at the same point every time.
CHILD = textwrap.dedent("""\
    import os, signal, sys
    signal.signal(signal.SIGINT, signal.default_int_handler)  # a shell's background job ignores it
    from qc_mujoco import cli
    import qc_mujoco.recording.stream as stream

    logged = stream.log_series
    def log_then_signal(rec, result):
        logged(rec, result)
        os.kill(os.getpid(), getattr(signal, sys.argv[1]))
    stream.log_series = log_then_signal
    sys.exit(cli.main(["run", "--scenario", "pothole", "--duration", "1", "--rrd", sys.argv[2]]))
""")


# The same where a forked process writes the file: the signal as the user sends it (Ctrl-C: the
# whole process group; SIGTERM: the command), once the writer has logged the series; the writer
# then waits to be ended by the command (it ignores Ctrl-C), its temporary half written.
FORKED = textwrap.dedent("""\
    import os, signal, sys, time
    signal.signal(signal.SIGINT, signal.default_int_handler)  # a shell's background job ignores it
    from qc_mujoco import cli
    import qc_mujoco.recording.background as background

    saved = background._save
    def save_then_signal(result, path, layout=None):  # in the writing process
        import qc_mujoco.recording.stream as stream
        logged = stream.log_series
        def log_then_signal(rec, result):
            logged(rec, result)
            if sys.argv[1] == "SIGINT":
                os.killpg(0, signal.SIGINT)
            else:
                os.kill(os.getppid(), signal.SIGTERM)
            time.sleep(60)
        stream.log_series = log_then_signal
        return saved(result, path, layout)
    background._save = save_then_signal
    assert background.can_fork()
    sys.exit(cli.main(["run", "--scenario", "pothole", "--duration", "1", "--rrd", sys.argv[2]]))
""")


@pytest.mark.parametrize("code", [CHILD, FORKED], ids=["here", "forked"])
@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_interrupted_recording_ends_with_one_line(sig, code, tmp_path):
    path = tmp_path / "run.rrd"
    proc = subprocess.run([sys.executable, "-c", code, sig, str(path)], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path, start_new_session=True)  # a process group of its own  # hang guard: the run takes a few seconds
    assert proc.returncode == 130, proc.stderr
    assert proc.stderr == "qc-mujoco run: interrupted\n"  # no Rerun warning after it, nothing else
    assert proc.stdout == ""
    assert list(tmp_path.iterdir()) == []  # no recording, no temporary left behind

