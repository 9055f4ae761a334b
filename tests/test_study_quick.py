"""Both shipped studies, --quick, end to end through their command (a local cluster of 2)."""

import json
import re

import pytest

from qc_mujoco.analyses import paper
from qc_mujoco.cli import study as study_cmd
from qc_mujoco.analyses.studies import common, ev_retune, settings_study

pytest.importorskip("distributed")


def test_settings_quick(tmp_path, capsys):
    assert study_cmd.main(["settings", "--quick", "--out", str(tmp_path), "--workers", "2", "--no-progress"]) == 0
    md = (tmp_path / "report" / "report.md").read_text()
    data, specs = settings_study.load(quick=True)
    n = sum(s.size for s in specs.values())
    assert f"{n} MuJoCo runs in {len(specs)} sweeps" in md
    for name in specs:
        assert f"## {name}" in md and (tmp_path / "report" / f"pareto_{name}.png").is_file()
        _, table = common.read_sweep(tmp_path, name)
        assert table.num_rows == specs[name].size
    for t in data["thresholds"]:
        assert f"| {100 * t:.3g}% |" in md
    assert re.search(r"\*\*\d+\.\d\dx\*\* the pothole", md)
    # The contact table has the testbed's contact and MuJoCo's default time constant, the
    # latter sinking deeper (its static sink, in mm, is larger).
    sinks = {m.group(1): float(m.group(2)) for m in re.finditer(r"\| ev \| (testbed|0\.02 1) \| testbed \| ([0-9.e+-]+) \|", md)}
    assert sinks.keys() == {"testbed", "0.02 1"} and sinks["0.02 1"] > 10 * sinks["testbed"]


def test_ev_retune_quick(tmp_path):
    assert study_cmd.main(["ev-retune", "--quick", "--out", str(tmp_path), "--workers", "2", "--no-progress"]) == 0
    md = (tmp_path / "report" / "report.md").read_text()
    assert "## Verified in MuJoCo" in md and "| ev-preset | preset |" in md and "| ev-best-1 |" in md
    for png in ("worst_ratio_grid", "pareto_ride_holding", "gobbi_mastinu"):
        assert (tmp_path / "report" / f"{png}.png").is_file()
    for name in ("ice", "ev-preset", "ev-best-1"):
        _, table = common.read_sweep(tmp_path, name)
        assert set(table.column("status").to_pylist()) == {"ok"}
    # The study's MuJoCo ratios (EV preset over ICE) are the paper's on the same road: one
    # definition of the ride metrics and of their window. The quick file has one road and
    # seed, so each ratio is one run's over another's; to rounding, as JSON keeps floats
    # exactly (the sweep rows' old window, from x >= taper, moved the a_w ratios by 0.14%).
    verify = ev_retune.load(quick=True)["verify"]
    road = [verify["grid"][k][0] for k in ("road_class", "speed", "seed")]
    cases = {v: paper.run_road_case(paper.RoadCaseSpec(v, road[0], road[1], verify["fixed"]["duration"], road[2]))
             for v in ("ice", "ev")}
    ratios = json.loads((tmp_path / "report" / "data.json").read_text())["mujoco_ratios"]["ev-preset"]
    for column, field in (("ride_a_w", "a_w"), ("ride_dlc", "dtl_ratio"), ("ride_sws_rms", "susp_rms_m"),
                          ("ride_sws_peak", "susp_peak_m")):
        expected = [getattr(getattr(cases["ev"], part), field) / getattr(getattr(cases["ice"], part), field)
                    for part in ("engine", "reference")]
        assert ratios[column] == pytest.approx(expected, rel=1e-12), column


def test_unknown_study_is_one_line(capsys):
    assert study_cmd.main(["sttings", "--out", "x"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "sttings" in err and "settings" in err
