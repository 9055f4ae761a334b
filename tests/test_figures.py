"""qc_mujoco.analyses.figures: a report's figure is drawn once and read back from the run
cache while nothing it draws changes; any change to its data draws it again."""

import dataclasses

import numpy as np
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
