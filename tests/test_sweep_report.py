"""Sweep reports and their numbers: the Pareto front against a brute-force one, medians per
axis value, the report folder and CSV from a stored table (no cluster needed)."""

import csv

import numpy as np
import pytest

from qc_mujoco.cli import main
from qc_mujoco.errors import QcError
from qc_mujoco.analyses.sweep import analysis, points
from qc_mujoco.analyses.sweep.report import CSV_NAME, write_report
from qc_mujoco.analyses.sweep.rows import RunRecord
from qc_mujoco.analyses.sweep.spec import parse_spec
from qc_mujoco.analyses.sweep.store import ResultStore

SPEC = 'scenario = "pothole"\n[grid]\nvehicle = ["ice", "ev"]\nspeed = [1.0, 2.0, 3.0]\n[fixed]\nduration = 1.0\n'


def _brute_front(x, y):
    out = []
    for i in range(len(x)):
        dominated = any((x[j] <= x[i] and y[j] <= y[i]) and (x[j] < x[i] or y[j] < y[i]) for j in range(len(x)))
        if not dominated:
            out.append(i)
    return sorted(out, key=lambda i: (x[i], y[i]))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pareto_front_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    x, y = rng.random(60), rng.random(60)
    x[:5] = x[5:10]  # ties in x
    y[10] = np.nan  # a nan row is never on the front
    front = analysis.pareto_front(x, y)
    ok = np.isfinite(y)
    brute = _brute_front(np.where(ok, x, np.inf), np.where(ok, y, np.inf))
    assert list(front) == [i for i in brute if ok[i]]


def test_group_by_levels_and_bins():
    g = analysis.group_by(np.array([1.0, 1.0, 2.0, 2.0, 2.0]), np.array([1.0, 3.0, 5.0, 6.0, np.nan]))
    assert g.labels == ("1", "2")
    np.testing.assert_array_equal(g.median, [2.0, 5.5])
    np.testing.assert_array_equal(g.count, [2, 2])
    many = np.linspace(0.0, 1.0, 50)  # more distinct values than MAX_LEVELS: binned
    b = analysis.group_by(many, many)
    assert len(b.labels) == analysis.BINS and b.count.sum() == 50
    text = analysis.group_by(np.array(["ice", "ev", "ice"], dtype=object), np.array([1.0, 2.0, 3.0]))
    assert text.labels == ("ice", "ev") and list(text.median) == [2.0, 2.0]


def _stored_sweep(out):
    """A sweep folder with made-up results: metric = speed (ICE) or 2 x speed (EV), wall
    time falling with speed, and one failed run."""
    spec = parse_spec(SPEC, origin="spec.toml")
    store = ResultStore(out)
    store.bind(spec.source)
    rows = []
    for c in points.expand(spec):
        a = dict(c.axes)
        if c.index == 5:
            rows.append(RunRecord(c.run_id, c.index, "failed", error="QcError: made up").to_row(c))
            continue
        scale = 1.0 if a["vehicle"] == "ice" else 2.0
        rows.append(RunRecord(c.run_id, c.index, "ok", verdict="pass",
                              metrics={"worst_displacement_nrmse": scale * a["speed"]},
                              wall_time_s=1.0 / a["speed"], engine_wall_time_s=1.0 / a["speed"]).to_row(c))
    store.write_part(rows[:3])
    store.write_part(rows[3:])
    return spec


def test_report_folder_csv_and_front(tmp_path):
    _stored_sweep(tmp_path)
    assert main(["sweep", "report", str(tmp_path)]) == 0
    md = (tmp_path / "report" / "report.md").read_text()
    assert "6 of 6 runs stored: 5 ok, 1 failed." in md
    for png in ("worst_displacement_nrmse_vs_vehicle", "worst_displacement_nrmse_vs_speed",
                "worst_displacement_nrmse_heatmap_vehicle_speed", "pareto_engine_wall_time_s_worst_displacement_nrmse"):
        assert (tmp_path / "report" / f"{png}.png").is_file(), png
    # The front of (1/speed, k x speed): every ICE run trades time for error; EV runs are
    # dominated by the ICE run at the same speed.
    assert "3 of 5 runs are on the front" in md
    with open(tmp_path / CSV_NAME) as fh:
        table = list(csv.DictReader(fh))
    assert len(table) == 6 and [r["index"] for r in table] == [str(i) for i in range(6)]
    assert table[5]["status"] == "failed" and table[5]["error"] == "QcError: made up"


def test_report_errors_name_the_problem(tmp_path):
    with pytest.raises(QcError, match="no sweep here"):
        write_report(tmp_path)
    _stored_sweep(tmp_path)
    with pytest.raises(QcError, match=r"^--metric: no column 'nope' in the results; numeric columns: "):
        write_report(tmp_path, metric="nope")
    with pytest.raises(QcError, match=r"^--pareto: no column 'x'"):
        write_report(tmp_path, pareto=("x", "worst_displacement_nrmse"))
