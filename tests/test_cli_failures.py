"""The command line's failures end in one line, never a traceback (issue 15, section 3): a
full disk (checked before the work, and an ENOSPC while writing), a 300-character name,
Ctrl-C while the libraries are still being imported, and --help / --version to a full
device. Disks are never filled: the free-space probe and the failing writes are replaced
in-process."""

import errno
import os
import shutil
import signal
import subprocess
import sys
import time
from collections import namedtuple
from pathlib import Path

import pytest

from qc_mujoco.analyses import paper, validation
from qc_mujoco.fileio import report, resources
from qc_mujoco.cli import main
from qc_mujoco.cli import paper as paper_command
from qc_mujoco.cli import validate as validate_command
from qc_mujoco.errors import QcError

LONG_NAME = "a" * 300  # over the 255 bytes a file name may have on Linux's file systems
DiskUsage = namedtuple("DiskUsage", "total used free")


def one_error_line(stderr: str, prefix: str) -> str:
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    assert lines[0].startswith(prefix), lines[0]
    return lines[0]


def _no_work(*args, **kwargs):
    raise AssertionError("the work started before the refusal")


@pytest.fixture
def no_work(monkeypatch):
    """Any start of validate's matrix or paper's analysis fails the test: refusals come first."""
    monkeypatch.setattr(validation, "run_matrix", _no_work)
    monkeypatch.setattr(paper, "analyse", _no_work)


def _small_disk(free_bytes: int):
    def disk_usage(path):
        return DiskUsage(total=10 * free_bytes + 1, used=9 * free_bytes + 1, free=free_bytes)
    return disk_usage


# --- 1. a full disk -------------------------------------------------------------------------

@pytest.mark.parametrize("command", ["validate", "paper"])
def test_a_disk_without_room_for_the_report_is_refused_before_the_work(command, tmp_path, monkeypatch, capsys,
                                                                       no_work):
    free = 1_000  # bytes: far below any report (the smallest measured, validate --quick, is 1.9 MB)
    monkeypatch.setattr(shutil, "disk_usage", _small_disk(free))
    out = tmp_path / "report"
    assert main([command, "--quick", "--out", str(out)]) == 2
    line = one_error_line(capsys.readouterr().err, f"qc-mujoco {command}: error: the report needs about")
    need = {"validate": validate_command, "paper": paper_command}[command].REPORT_BYTES
    assert f"{need / 1e6:.2g} MB" in line and "1 kB free" in line and "--out" in line
    assert list(tmp_path.iterdir()) == []  # nothing created


def test_enough_room_is_not_refused(tmp_path, monkeypatch):
    # The same probe with a byte more than the report needs: no refusal (the check is not
    # one that always fires).
    monkeypatch.setattr(shutil, "disk_usage", _small_disk(int(validate_command.REPORT_BYTES) + 1))
    resources.check_free_space(tmp_path / "report", validate_command.REPORT_BYTES, what="the report", hint="-")
    monkeypatch.setattr(shutil, "disk_usage", _small_disk(int(validate_command.REPORT_BYTES) - 1))
    with pytest.raises(QcError, match="the report needs about 20 MB, more than the 20 MB free"):
        resources.check_free_space(tmp_path / "report", validate_command.REPORT_BYTES, what="the report", hint="-")


def test_no_space_while_writing_a_figure_is_one_qc_error_and_leaves_nothing(tmp_path):
    from matplotlib.figure import Figure

    def savefig(path, **kwargs):
        Path(path).write_bytes(b"\x89PNG half")  # a partial file, as a real full disk leaves
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    fig = Figure()
    fig.savefig = savefig
    out = tmp_path / "report"
    with pytest.raises(QcError, match="no space left on the device"):
        with report.Report(out, "t") as rep:
            rep.figure("fig", fig)
    assert list(tmp_path.iterdir()) == []  # neither the report nor its temporary folder


def test_a_failed_swap_puts_the_old_report_back(tmp_path, monkeypatch):
    out = tmp_path / "report"
    with report.Report(out, "old") as rep:
        rep.text("the old report")
    before = (out / "report.md").read_text()
    real_rename = Path.rename

    def rename(self, target):
        if Path(target) == out and self.name.endswith(".part"):  # the new report going into place
            raise OSError(errno.EIO, "Input/output error")
        return real_rename(self, target)

    monkeypatch.setattr(Path, "rename", rename)
    with pytest.raises(QcError, match="cannot put the report in place"):
        with report.Report(out, "new") as rep:
            rep.text("the new report")
    assert (out / "report.md").read_text() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # no hidden old or temporary folder


@pytest.mark.parametrize("command", ["validate", "paper"])
def test_no_space_during_the_work_is_one_line(command, tmp_path, monkeypatch, capsys):
    # An ENOSPC raised anywhere while the command works (a library writing a cache, a
    # figure) ends in one line and exit 2, the temporary report folder removed.
    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "somewhere.png"))

    monkeypatch.setattr(validation, "run_matrix", full)
    monkeypatch.setattr(paper, "analyse", full)
    assert main([command, "--quick", "--out", str(tmp_path / "report")]) == 2
    line = one_error_line(capsys.readouterr().err, f"qc-mujoco {command}: error: no space left on the device")
    assert "somewhere.png" in line
    assert list(tmp_path.iterdir()) == []


# --- 2. a 300-character name ----------------------------------------------------------------

@pytest.mark.parametrize("command", ["validate", "paper"])
@pytest.mark.parametrize("name", [LONG_NAME, f"{LONG_NAME}/report", "a" * 240, "b/" * 2100],
                         ids=["300-characters", "under-300", "no-room-for-the-temporary", "path-over-4096"])
def test_an_out_name_too_long_is_one_line_before_the_work(command, name, tmp_path, monkeypatch, capsys, no_work):
    monkeypatch.chdir(tmp_path)
    assert main([command, "--quick", "--out", name]) == 2
    line = one_error_line(capsys.readouterr().err, f"qc-mujoco {command}: error: cannot write the report to")
    assert "long" in line and len(line) < 400  # the name is cut in the message
    assert list(tmp_path.iterdir()) == []


def test_replay_of_a_name_too_long_is_one_line(tmp_path, capsys):
    assert main(["replay", str(tmp_path / f"{LONG_NAME}.rrd")]) == 2
    one_error_line(capsys.readouterr().err, "qc-mujoco replay: error: ")


def test_replay_of_a_fifo_is_refused_without_waiting(tmp_path, capsys):
    fifo = tmp_path / "x.rrd"
    os.mkfifo(fifo)
    assert main(["replay", str(fifo)]) == 2  # an open() of a FIFO would wait for a writer forever
    assert "FIFO" in one_error_line(capsys.readouterr().err, "qc-mujoco replay: error: ")


def test_paper_to_a_folder_that_cannot_be_written_fails_before_the_work(tmp_path, capsys, no_work):
    # /proc refuses every new file, root or not: the report could never be written there.
    assert main(["paper", "--quick", "--out", "/proc/qc-mujoco-report"]) == 2
    one_error_line(capsys.readouterr().err, "qc-mujoco paper: error: cannot write the report")


@pytest.mark.parametrize("manifest", ["[1]", "3", '"qc-mujoco"', '{"written_by": "qc-mujoco", "files": [1]}'],
                         ids=["list", "number", "string", "numbers-as-names"])
def test_a_manifest_that_is_not_one_is_refused_in_one_line(manifest, tmp_path, monkeypatch, capsys, no_work):
    # A user's folder with a report.md and a manifest that is valid JSON but no manifest: it is
    # not the testbed's, so it is refused (never replaced), in one line.
    out = tmp_path / "mine"
    out.mkdir()
    (out / "report.md").write_text("my notes\n")
    (out / report.MANIFEST).write_text(manifest + "\n")
    monkeypatch.chdir(tmp_path)
    assert main(["validate", "--quick", "--out", "mine"]) == 2
    assert "refusing to replace" in one_error_line(capsys.readouterr().err, "qc-mujoco validate: error:")
    assert (out / "report.md").read_text() == "my notes\n"


# --- 3. Ctrl-C while the libraries are imported ----------------------------------------------

def _console_script() -> str | None:
    script = Path(sys.executable).with_name("qc-mujoco")
    return str(script) if script.exists() else None


INTERRUPTED_WITHIN_S = 60  # a hang guard: an interrupted command ends within a second or two


def _wait_for_main(proc: subprocess.Popen, hang_s: float = 60.0) -> None:
    """Until the child has loaded NumPy's core, which only main() imports (the command line's
    own import is cheap: test below): a signal before that lands in Python's own start-up,
    whose KeyboardInterrupt traceback no program can catch. On a loaded CI machine start-up
    alone took more than 0.3 s. Without /proc nothing is waited for."""
    maps = Path(f"/proc/{proc.pid}/maps")
    deadline = time.monotonic() + hang_s
    while maps.exists() and time.monotonic() < deadline and proc.poll() is None:
        try:
            if "_multiarray_umath" in maps.read_text():
                return
        except OSError:
            return
        time.sleep(0.005)


@pytest.mark.skipif(not hasattr(signal, "SIGINT") or os.name != "posix", reason="POSIX signals")
@pytest.mark.parametrize("entry, delay_s", [("module", 0.0), ("module", 0.3), ("module", 1.0), ("script", 0.0),
                                            ("script", 0.3)],
                         ids=["python-m-at-numpy", "python-m-0.3s-later", "python-m-1s-later",
                              "console-script-at-numpy", "console-script-0.3s-later"])
def test_ctrl_c_while_importing_is_one_line(entry, delay_s, tmp_path):
    if entry == "script":
        if _console_script() is None:
            pytest.skip("no qc-mujoco console script beside this interpreter")
        argv = [_console_script()]
    else:
        argv = [sys.executable, "-m", "qc_mujoco"]
    # SIGINT's default disposition in the child: a shell starts background jobs with SIGINT
    # ignored, and the command would inherit that (see test_paper_command, commit ca550ab).
    # A run long enough to be still going at 1 s (a road_step run now ends within a second).
    proc = subprocess.Popen([*argv, "run", "--scenario", "road_step", "--duration", "60", "--no-recording",
                             "--no-cache", "--no-advice"], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        _wait_for_main(proc)
        time.sleep(delay_s)  # importing MuJoCo, NumPy and SciPy takes 1.5-2.5 s here
        assert proc.poll() is None, "the command ended before the signal: nothing to interrupt"
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=INTERRUPTED_WITHIN_S)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err
    assert one_error_line(err, "qc-mujoco run: interrupted") == "qc-mujoco run: interrupted"
    assert out == ""


def test_a_ctrl_c_that_an_import_swallowed_still_interrupts(monkeypatch, capsys):
    # MuJoCo's package imports its renderer in try/except ImportError, and pybind11 turns a
    # Ctrl-C during that import into "ImportError: initialization failed": the run went on and
    # exited 0 (seen once in CI). Here the same swallow, after the parser and before the work.
    from qc_mujoco.sim import library

    def swallowing_import():
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            pass  # what `except ImportError` around a pybind11 module does to it

    if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
        pytest.skip("SIGINT is handled by the test runner here")
    monkeypatch.setattr(library, "quiet_warnings", swallowing_import)
    assert main(["run", "--scenario", "road_step", "--no-recording", "--no-cache", "--no-advice"]) == 130
    captured = capsys.readouterr()
    assert captured.out == ""
    assert one_error_line(captured.err, "qc-mujoco run: interrupted") == "qc-mujoco run: interrupted"


def test_import_of_the_command_line_is_cheap():
    # What runs before main() can catch Ctrl-C: importing qc_mujoco.cli must not import the
    # heavy libraries (they are imported inside main).
    code = ("import sys; import qc_mujoco.cli\n"
            "heavy = [m for m in ('numpy', 'scipy', 'mujoco', 'linear_ref', 'rerun') if m in sys.modules]\n"
            "print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == ""


@pytest.mark.parametrize("args", [["--version"], ["--help"], []], ids=["version", "help", "no-command"])
def test_version_and_help_import_no_command(args):
    # `qc-mujoco --version` and `--help` print the stand-ins' lines: no subcommand module, nor
    # MuJoCo or SciPy, is imported for them (they took 2-3 s when every command was imported).
    code = ("import sys\nfrom qc_mujoco.cli import main\n"
            f"try:\n    main({args!r})\nexcept SystemExit:\n    pass\n"
            "heavy = [m for m in sys.modules if m.startswith('qc_mujoco.cli.') or m in ('mujoco', 'scipy')]\n"
            "print(','.join(sorted(heavy)), file=sys.stderr)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.stderr.strip().splitlines()[-1:] in ([], [""]), proc.stderr


# --- 4. --help and --version to a full device ------------------------------------------------

@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
@pytest.mark.parametrize("args", [["--help"], ["--version"], ["run", "--help"], ["validate", "--help"], []],
                         ids=["help", "version", "run-help", "validate-help", "no-command"])
def test_help_and_version_to_a_full_device_fail(args, tmp_path):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "qc_mujoco", *args], stdout=full, stderr=subprocess.PIPE,
                              text=True, cwd=tmp_path)
    assert proc.returncode == 2
    prefix = f"qc-mujoco {args[0]}" if args and not args[0].startswith("-") else "qc-mujoco"
    line = one_error_line(proc.stderr, f"{prefix}: error: cannot write the output")
    assert "No space left on device" in line


def test_help_and_version_still_work(tmp_path):
    # The same commands to a pipe: exit 0 and the text (the check above is not a refusal of
    # --help as such).
    for args, expected in ((["--version"], "qc-mujoco "), (["--help"], "usage: qc-mujoco")):
        proc = subprocess.run([sys.executable, "-m", "qc_mujoco", *args], capture_output=True, text=True, cwd=tmp_path)
        assert proc.returncode == 0 and proc.stdout.startswith(expected) and proc.stderr == ""
