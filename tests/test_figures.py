"""qc_mujoco.analyses.figures: a report's figure is drawn once and read back from the run
cache while nothing it draws changes; any change to its data draws it again."""

import dataclasses
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from matplotlib.figure import Figure

from qc_mujoco.analyses.figures import Plot, add, figure_key, png
from qc_mujoco.fileio.report import Report

DRAWN = []  # the arguments of every call of line_figure, in this process


@dataclasses.dataclass(frozen=True)
class Curve:  # a typed result, as the reports draw them
    x: np.ndarray
    label: str


def line_figure(curve: Curve, colour: str) -> Figure:
    DRAWN.append((curve.label, colour))
    fig = Figure(figsize=(2, 2))
    fig.subplots().plot(curve.x, curve.x ** 2, color=colour, label=curve.label)
    return fig


PLOT = f"{__name__}:line_figure"


def _report(tmp_path, name: str, plot: Plot, cache) -> bytes:
    with Report(tmp_path / name, "t", cache=cache) as rep:
        add(rep, plot)
    return (tmp_path / name / f"{plot.name}.png").read_bytes()


def test_a_figure_is_drawn_once_then_read_back_byte_for_byte(tmp_path):
    DRAWN.clear()
    plot = Plot("line", PLOT, (Curve(np.linspace(0, 1, 5), "a"), "red"), caption="a line")
    first = _report(tmp_path, "r1", plot, tmp_path / "cache")
    again = _report(tmp_path, "r2", plot, tmp_path / "cache")
    assert DRAWN == [("a", "red")]  # drawn for the first report only
    assert first == again == png(PLOT, plot.args) and first.startswith(b"\x89PNG")
    assert "![a line](line.png)" in (tmp_path / "r2" / "report.md").read_text()


def test_any_change_to_what_is_drawn_draws_again(tmp_path):
    DRAWN.clear()
    curve = Curve(np.linspace(0, 1, 5), "a")
    changed = [(curve, "red"), (curve, "blue"), (Curve(curve.x + 1e-12, "a"), "red"), (Curve(curve.x, "b"), "red")]
    keys = {figure_key(PLOT, args) for args in changed}
    assert len(keys) == len(changed)  # a colour, one ulp of data, a label: each its own key
    for k, args in enumerate(changed):
        _report(tmp_path, f"r{k}", Plot("line", PLOT, args), tmp_path / "cache")
    assert len(DRAWN) == len(changed)


def test_without_a_cache_every_report_draws_and_stores_nothing(tmp_path):
    DRAWN.clear()
    plot = Plot("line", PLOT, (Curve(np.arange(3.0), "a"), "red"))
    for name in ("r1", "r2"):
        _report(tmp_path, name, plot, False)
    assert len(DRAWN) == 2 and not (tmp_path / "cache").exists()


def broken_figure(curve: Curve) -> Figure:
    raise ValueError(f"cannot draw {curve.label}")


def test_a_reports_new_figures_are_drawn_together_as_each_alone_would_be(tmp_path):
    # Drawn when the report finishes, in forked processes where there are cores for two or more:
    # every PNG the bytes png() draws here alone, each in its place in the text, and kept.
    plots = [Plot(f"line{k}", PLOT, (Curve(np.linspace(0, 1, 5 + k), f"c{k}"), colour), caption=f"curve {k}")
             for k, colour in enumerate(("red", "blue", "green"))]
    with Report(tmp_path / "r", "t", cache=tmp_path / "cache") as rep:
        for plot in plots:
            add(rep, plot)
            rep.text(f"after {plot.name}")
    text = (tmp_path / "r" / "report.md").read_text()
    for plot in plots:
        assert (tmp_path / "r" / f"{plot.name}.png").read_bytes() == png(PLOT, plot.args)
        assert text.index(f"![{plot.caption}]({plot.name}.png)") < text.index(f"after {plot.name}")
    DRAWN.clear()
    with Report(tmp_path / "again", "t", cache=tmp_path / "cache") as rep:
        for plot in plots:
            add(rep, plot)
    assert DRAWN == []  # all three kept: read back, none drawn


def test_one_worker_draws_a_reports_figures_in_this_process(tmp_path):
    DRAWN.clear()
    plots = [Plot(f"line{k}", PLOT, (Curve(np.arange(3.0 + k), f"w{k}"), "red")) for k in range(3)]
    with Report(tmp_path / "r", "t", cache=False, workers=1) as rep:  # --workers 1, paper --quick
        for plot in plots:
            add(rep, plot)
    assert DRAWN == [("w0", "red"), ("w1", "red"), ("w2", "red")]


def test_a_process_with_jax_loaded_draws_here_instead_of_forking(tmp_path, monkeypatch):
    # JAX's threads make fork unsafe (it warns of deadlocks): the figures are drawn in this process.
    monkeypatch.setitem(sys.modules, "jax", sys.modules.get("jax") or type(sys)("jax"))
    DRAWN.clear()
    plots = [Plot(f"line{k}", PLOT, (Curve(np.arange(3.0 + k), f"j{k}"), "red")) for k in range(2)]
    with Report(tmp_path / "r", "t", cache=False, workers=2) as rep:
        for plot in plots:
            add(rep, plot)
    assert DRAWN == [("j0", "red"), ("j1", "red")]


def test_a_figure_that_fails_leaves_no_report_and_raises(tmp_path):
    good = Plot("line", PLOT, (Curve(np.arange(3.0), "a"), "red"))
    bad = Plot("broken", f"{__name__}:broken_figure", (Curve(np.arange(3.0), "b"),))
    try:
        with Report(tmp_path / "r", "t", cache=False) as rep:
            add(rep, good)
            add(rep, bad)
    except ValueError as exc:
        assert "cannot draw b" in str(exc)
    else:
        raise AssertionError("the broken figure did not raise")
    assert not (tmp_path / "r").exists() and not list(tmp_path.glob(".r.*"))  # no report, no temporary


SLOW = '''import os, time
from matplotlib.figure import Figure
def slow(k, flag):
    with open(flag, "a") as f:
        f.write(str(k))  # this figure's drawing has begun
    time.sleep(120)
    return Figure()
'''


@pytest.mark.parametrize("how", ["SIGINT to the group", "SIGTERM to the process"])
def test_an_interrupt_while_figures_are_drawn_ends_every_drawing_process(tmp_path, how):
    # Ctrl-C reaches the whole process group (the drawing processes ignore it: the parent ends
    # them), SIGTERM only the parent: either way nothing is left running and no report is written.
    psutil = pytest.importorskip("psutil")
    if (os.cpu_count() or 1) < 2:
        pytest.skip("one core: the figures are drawn in this process")
    (tmp_path / "slowfig.py").write_text(SLOW)
    flag, out = tmp_path / "flag", tmp_path / "report"
    code = (f"import sys; sys.path.insert(0, {str(tmp_path)!r})\n"
            "from qc_mujoco.analyses.figures import Plot, add\nfrom qc_mujoco.fileio.report import Report\n"
            f"with Report({str(out)!r}, 't') as rep:\n"
            f"    add(rep, Plot('a', 'slowfig:slow', (1, {str(flag)!r})))\n"
            f"    add(rep, Plot('b', 'slowfig:slow', (2, {str(flag)!r})))\n")
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 60
        while (not flag.exists() or len(flag.read_text()) < 2) and time.monotonic() < deadline:
            assert proc.poll() is None, proc.communicate()[1][-2000:]
            time.sleep(0.01)
        children = psutil.Process(proc.pid).children(recursive=True)
        assert len(children) == 2  # both figures being drawn, one process each
        if how.startswith("SIGINT"):
            os.killpg(proc.pid, signal.SIGINT)
        else:
            proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=30)  # well before the drawings' 120 s
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    _, alive = psutil.wait_procs(children, timeout=10)
    assert not alive and proc.returncode != 0
    assert not out.exists() and not list(tmp_path.glob(".report.*"))  # no report, no temporary
