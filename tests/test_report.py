"""Report folders appear whole or not at all."""

import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from qc_mujoco.errors import QcError  # noqa: E402
from qc_mujoco.report import Progress, Report, to_jsonable  # noqa: E402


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


def test_to_jsonable_handles_numpy_and_nonfinite():
    assert to_jsonable({"a": np.float64(1.5), "b": [np.inf, np.int64(2)]}) == {"a": 1.5, "b": [None, 2]}


def test_progress_prints_deciles_when_not_a_tty(capsys):
    import sys

    p = Progress(20, "work", stream=sys.stderr)
    for _ in range(20):
        p.step()
    lines = capsys.readouterr().err.splitlines()
    assert lines[-1].startswith("work: 20/20")
    assert 10 <= len(lines) <= 11
