"""Files are never damaged: recording targets that are not regular files are refused, a
full disk is one error with nothing left behind, default names never collide, SIGTERM
cleans up as Ctrl-C does (qc_mujoco.fileio.files and qc_mujoco.recording.writer)."""

from __future__ import annotations

import errno
import os
import signal
import socket
import stat
import subprocess
import sys
import textwrap
import time

import pytest

from qc_mujoco.fileio import files
from qc_mujoco import recording
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.errors import QcError

SHORT = dict(duration=0.5)  # a recording of any content will do: these tests are about files


@pytest.fixture(scope="module")
def result():
    return runner.run("ev", scenarios.make("pothole", **SHORT))


def _leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.endswith((".part", ".probe")))


# --- Targets that are not regular files ----------------------------------------------------
def test_a_fifo_a_folder_a_socket_are_refused(result, tmp_path):
    fifo = tmp_path / "pipe.rrd"
    os.mkfifo(fifo)
    folder = tmp_path / "dir.rrd"
    folder.mkdir()
    sock_path = tmp_path / "s.rrd"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(sock_path))
    try:
        for target, kind in ((fifo, "a FIFO"), (folder, "a folder"), (sock_path, "a socket")):
            with pytest.raises(QcError, match=f"cannot write recording .*: it is {kind}") as err:
                recording.check_destination(target)
            assert "\n" not in str(err.value)
            with pytest.raises(QcError, match=kind):
                recording.save(result, target)
        assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and folder.is_dir() and stat.S_ISSOCK(os.lstat(sock_path).st_mode)
    finally:
        sock.close()
    assert list(folder.iterdir()) == [] and _leftovers(tmp_path) == []


def test_a_device_is_refused():
    # /dev/null is a character device on every Linux and macOS; run as root, the code as it
    # was replaced it with a 2.9 MB regular file.
    with pytest.raises(QcError, match="it is a character device"):
        recording.check_destination("/dev/null")
    assert stat.S_ISCHR(os.lstat("/dev/null").st_mode)


def test_a_symbolic_link_is_never_replaced_nor_written_through(result, tmp_path):
    target = tmp_path / "real.rrd"
    target.write_text("precious")
    link = tmp_path / "link.rrd"
    link.symlink_to(target)
    dangling = tmp_path / "dangling.rrd"
    dangling.symlink_to(tmp_path / "nowhere.rrd")
    for path in (link, dangling):
        with pytest.raises(QcError, match="it is a symbolic link; it is never replaced"):
            recording.save(result, path)
        assert path.is_symlink()
    assert target.read_text() == "precious" and not (tmp_path / "nowhere.rrd").exists()


def test_a_regular_file_is_replaced(result, tmp_path):
    path = tmp_path / "run.rrd"
    path.write_text("old")
    assert recording.save(result, path) == path
    assert path.stat().st_size > 1000 and _leftovers(tmp_path) == []


def test_written_files_get_the_mode_open_gives(result, tmp_path):
    old = os.umask(0o022)
    try:
        path = recording.save(result, tmp_path / "run.rrd")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


# --- A full disk ----------------------------------------------------------------------------
def test_a_full_disk_is_one_error_and_leaves_nothing(result, tmp_path, monkeypatch):
    def full(fd, data):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(files, "_write_all", full)
    path = tmp_path / "run.rrd"
    path.write_text("previous")
    with pytest.raises(QcError, match="cannot write recording .*: no space left on the device") as err:
        recording.save(result, path)
    assert "\n" not in str(err.value)
    assert path.read_text() == "previous" and sorted(p.name for p in tmp_path.iterdir()) == ["run.rrd"]


def test_a_full_disk_on_a_real_tmpfs(result, tmp_path):
    """Where the tests may mount (root), a 64 KiB tmpfs: the recording (~1 MB) cannot fit."""
    mount = tmp_path / "tiny"
    mount.mkdir()
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)], capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    try:
        # recording.save itself (the command line checks the free space first, and stops there).
        with pytest.raises(QcError, match="cannot write recording .*: no space left on the device") as err:
            recording.save(result, mount / "run.rrd")
        assert "\n" not in str(err.value)
        assert list(mount.iterdir()) == []  # no .part, no partial recording
    finally:
        subprocess.run(["umount", str(mount)], check=False)


# --- Default names ---------------------------------------------------------------------------
def test_default_names_never_collide(result, tmp_path, monkeypatch):
    now, localtime = time.time(), time.localtime
    monkeypatch.setattr(time, "localtime", lambda secs=None: localtime(now))  # every run in the same second
    written = [recording.save(result, out_dir=tmp_path) for _ in range(3)]
    assert len(set(written)) == 3
    first = recording.default_path(result, tmp_path)
    assert written[0] == first
    assert [p.name for p in written[1:]] == [f"{first.stem}-2.rrd", f"{first.stem}-3.rrd"]
    assert _leftovers(tmp_path) == []


def test_check_destination_probes_the_default_folder(tmp_path):
    assert recording.check_destination(None, out_dir=tmp_path / "new") == tmp_path / "new"
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(QcError, match="cannot write recordings to .*file. is a file, not a folder"):
        recording.check_destination(None, out_dir=blocker / "recordings")
    with pytest.raises(QcError, match="it is a folder"):
        recording.check_destination(tmp_path)


# --- SIGTERM ---------------------------------------------------------------------------------
def test_sigterm_while_writing_leaves_no_part_file(tmp_path):
    """A child writes a file slowly; SIGTERM mid-write: KeyboardInterrupt, temporary removed."""
    target = tmp_path / "slow.bin"
    code = textwrap.dedent(f"""
        import sys, time
        from qc_mujoco.fileio import files
        try:
            with files.atomic_file({str(target)!r}, what="file") as out:
                print("writing", flush=True)
                for _ in range(600):
                    out.write(b"x" * 1024)
                    time.sleep(0.1)
        except KeyboardInterrupt as exc:
            print("interrupted", type(exc).__name__, flush=True)
            sys.exit(130)
    """)
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "writing"
    child.send_signal(signal.SIGTERM)
    out, _ = child.communicate(timeout=60)
    assert child.returncode == 130 and "interrupted Terminated" in out
    assert list(tmp_path.iterdir()) == []


def test_terminate_as_interrupt_restores_the_handler():
    before = signal.getsignal(signal.SIGTERM)
    with files.terminate_as_interrupt():
        assert signal.getsignal(signal.SIGTERM) is not before
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(1)  # the handler runs at the next bytecode; this never finishes
    assert signal.getsignal(signal.SIGTERM) is before


def test_atomic_path_for_writers_that_take_a_name(tmp_path):
    path = tmp_path / "table.csv"
    with files.atomic_path(path, what="table") as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".table.csv.")
        tmp.write_text("a,b\n1,2\n")
    assert path.read_text() == "a,b\n1,2\n"
    with pytest.raises(RuntimeError):
        with files.atomic_path(path, what="table") as tmp:
            tmp.write_text("half")
            raise RuntimeError("writer failed")
    assert path.read_text() == "a,b\n1,2\n" and sorted(p.name for p in tmp_path.iterdir()) == ["table.csv"]
    with pytest.raises(QcError, match="cannot write table .*: No such file"):
        with files.atomic_path(tmp_path / "table2.csv", what="table"):
            pass  # the writer wrote nothing: nothing to put in place


@pytest.mark.parametrize("open_fd", [True, False], ids=["fd", "path"])
def test_a_file_is_fsynced_unless_its_reader_can_do_without(open_fd, tmp_path, monkeypatch):
    synced = []
    real = os.fsync
    monkeypatch.setattr(os, "fsync", lambda fd: (synced.append(fd), real(fd)))
    for durable in (True, False):
        path = tmp_path / f"{durable}.bin"
        with files.atomic_file(path, what="file", open_fd=open_fd, durable=durable) as out:
            if open_fd:
                out.write(b"data")
            else:
                out.path.write_bytes(b"data")
        assert path.read_bytes() == b"data"
        assert len(synced) == 1  # the durable one only
    assert sorted(p.name for p in tmp_path.iterdir()) == ["False.bin", "True.bin"]
