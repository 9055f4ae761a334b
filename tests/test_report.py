"""Report folders appear whole or not at all, and never over anything the testbed did not write."""

import json
import os
import signal
import stat
import subprocess
import sys
import textwrap

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from qc_mujoco.errors import QcError  # noqa: E402
from qc_mujoco.fileio.report import MANIFEST, Report  # noqa: E402


def test_report_writes_markdown_figures_and_data(tmp_path):
    out = tmp_path / "rep"
    with Report(out, "Title") as rep:
        rep.text("hello")
        fig, ax = plt.subplots()
        ax.plot([0, 1], [0, 1])
        rep.figure("line", fig, data={"x": np.array([0.0, 1.0]), "bad": float("nan")}, caption="a line")
        rep.table(["a", "b"], [[1, 2.5]])
    assert (out / "report.md").read_text().startswith("# Title")
    assert (out / "line.png").stat().st_size > 1000
    data = json.loads((out / "data.json").read_text())
    assert data["line"] == {"x": [0.0, 1.0], "bad": None}
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]  # no temporary folder left


def test_failed_report_leaves_the_old_folder_alone(tmp_path):
    out = tmp_path / "rep"
    with Report(out, "old") as rep:
        rep.text("old")
    with pytest.raises(RuntimeError):
        with Report(out, "T") as rep:
            rep.text("partial")
            raise RuntimeError("boom")
    assert "old" in (out / "report.md").read_text()
    assert [p.name for p in tmp_path.iterdir()] == ["rep"]


def test_a_folder_that_is_not_a_report_is_never_replaced(tmp_path, monkeypatch):
    out = tmp_path / "out"
    (out / "recordings").mkdir(parents=True)
    with pytest.raises(QcError, match="refusing to replace .* holds no report.md"):
        Report(out, "T")
    assert (out / "recordings").is_dir()
    monkeypatch.chdir(out)
    for bad in (".", str(tmp_path)):
        with pytest.raises(QcError, match="working folder or above it"):
            Report(bad, "T")


def test_rewrite_replaces_the_folder(tmp_path):
    out = tmp_path / "rep"
    for text in ("first", "second"):
        with Report(out, text) as rep:
            rep.text(text)
    assert "second" in (out / "report.md").read_text()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]


# --- Folders are never damaged (issue 10, item 5) ----------------------------------------------
def _write(out, text="r"):
    with Report(out, text) as rep:
        rep.text(text)


def test_a_user_folder_with_a_report_md_is_refused(tmp_path):
    # A folder that looks like a report but that the testbed did not write (no manifest).
    out = tmp_path / "mine"
    out.mkdir()
    (out / "report.md").write_text("my notes")
    (out / "precious.txt").write_text("keep me")
    with pytest.raises(QcError, match="refusing to replace .* holds no report.md"):
        Report(out, "T")
    assert sorted(p.name for p in out.iterdir()) == ["precious.txt", "report.md"]


def test_a_report_with_a_file_added_is_refused(tmp_path):
    out = tmp_path / "rep"
    _write(out)
    (out / "precious.txt").write_text("keep me")
    with pytest.raises(QcError, match=r"files the earlier report did not write \(precious.txt\)"):
        Report(out, "T")
    assert (out / "precious.txt").read_text() == "keep me"


def test_files_created_while_the_job_runs_are_not_lost(tmp_path):
    out = tmp_path / "rep"
    _write(out, "first")
    with pytest.raises(QcError, match="precious.txt.*the new report is in"):
        with Report(out, "second") as rep:
            rep.text("second")
            (out / "precious.txt").write_text("made while the job ran")
    assert (out / "precious.txt").read_text() == "made while the job ran"
    assert "first" in (out / "report.md").read_text()
    (kept,) = [p for p in tmp_path.iterdir() if p.name.startswith("rep.new-")]
    assert "second" in (kept / "report.md").read_text()  # the new report is not lost either
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no hidden folder left


def test_siblings_are_never_deleted(tmp_path):
    out = tmp_path / "rep"
    _write(out)
    sibling = tmp_path / ".rep.old"  # the name the code as it was deleted without a word
    sibling.mkdir()
    (sibling / "data").write_text("someone's")
    _write(out)
    assert (sibling / "data").read_text() == "someone's"
    assert sorted(p.name for p in tmp_path.iterdir()) == [".rep.old", "rep"]


def test_report_folders_get_normal_permissions(tmp_path):
    old = os.umask(0o022)
    try:
        _write(tmp_path / "rep")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "rep").stat().st_mode) == 0o755  # mkdtemp alone gives 0700
    assert stat.S_IMODE((tmp_path / "rep" / "report.md").stat().st_mode) == 0o644
    manifest = json.loads((tmp_path / "rep" / MANIFEST).read_text())
    assert manifest["files"] == ["data.json", "report.md"]


def test_sigterm_removes_the_temporary_folder(tmp_path):
    out = tmp_path / "rep"
    code = textwrap.dedent(f"""
        import sys, time
        from qc_mujoco.fileio.report import Report
        try:
            with Report({str(out)!r}, "T") as rep:
                print("working", flush=True)
                time.sleep(60)
        except KeyboardInterrupt:
            sys.exit(130)
    """)
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert child.stdout.readline().strip() == "working"
    child.send_signal(signal.SIGTERM)
    child.communicate(timeout=60)
    assert child.returncode == 130
    assert list(tmp_path.iterdir()) == []  # no hidden .rep.*.part folder
