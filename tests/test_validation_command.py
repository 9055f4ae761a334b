"""``qc-mujoco validate`` on a tiny matrix: the report, the JSON's keys and the exit codes."""

import json

import pytest

from qc_mujoco.sim import model
from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses import validation
from qc_mujoco.cli import main
from qc_mujoco.cli.validate import execute

GRADED = [i for i in model.INTEGRATORS if i != "RK4"]  # what mjd_transitionFD linearises

from tiny_matrix import TINY  # noqa: E402 (tests/tiny_matrix.py)


def test_validate_passes_writes_the_report_and_exits_0(tmp_path, capsys):
    out = tmp_path / "report"
    assert execute(TINY, out, progress=False) == 0
    text = capsys.readouterr().out
    assert "PASSED: every check" in text and "RK4 order of convergence" in text
    assert "agreement map at default settings" in text and "bump and rebound stops" in text
    names = {p.name for p in out.iterdir()}
    assert {"report.md", "data.json", "convergence.png", "modes_frequency.png", "modes_damping.png",
            "frequency_response.png", "agreement_nrmse.png", "agreement_lift_off.png",
            "contact_convergence.png"} <= names
    data = json.loads((out / "data.json").read_text())
    assert data["summary"]["passed"] is True and "convergence" in data


def test_a_failing_check_exits_1_and_json_has_the_promised_keys(tmp_path, capsys):
    # No engine meets a 0 dB bound: the Bode check must fail, and only it.
    assert execute(TINY.replace(bode_tolerance_db=0.0), tmp_path / "r", as_json=True, progress=False) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["passed"] is False
    assert [c["name"] for c in data["checks"] if not c["passed"]] == data["failed"]
    assert len(data["failed"]) == 1 and "Bode" in data["failed"][0]
    for check in data["checks"]:
        assert set(check) == {"name", "passed", "measures", "value", "bound", "comparison", "unit", "detail"}
    for integ in model.INTEGRATORS:
        entry = data["convergence"][integ]
        assert "order" in entry and len(entry["error"]) == len(TINY.convergence_timesteps)
    assert data["convergence"]["RK4"]["order"] >= 3.5
    assert 0.8 <= data["convergence"]["Euler"]["order"] <= 1.2
    for integ in GRADED:
        row = data["modes"][integ]["by_timestep"]["1e-05"]["ice"]
        assert {"mujoco_freqs_hz", "reference_freqs_hz", "freq_rel_error"} <= set(row)
        assert max(abs(e) for e in row["freq_rel_error"]) < 0.002
    assert "excluded_from_mjd_transitionFD" in data["modes"]["RK4"]
    fr = data["frequency_response"]
    assert fr["band_hz"] == [0.5, 20.0] and fr["coherence_threshold"] == 0.95 and fr["max_error_db"] < 0.5
    assert len(data["agreement_map"]["cells"]) == 1
    amap = data["agreement_map"]
    # The map at each cell's default step, graded against the exact contact reference.
    cell = amap["cells"][0]
    sc = scenarios.make("pothole", speed=cell["speed_m_s"], depth=cell["depth_m"], length=cell["length_m"])
    assert amap["timestep_s"] == [sc.timestep, sc.timestep] == [cell["timestep_s"]] * 2
    assert amap["integrator"] == sc.integrator and amap["reference_model"] == "contact"
    assert cell["verdict"] in ("pass", "fail") and cell["missed_flights"] == 0
    assert cell["linear_model_nrmse"] is not None and "verdict_reason" in cell
    assert {"max", "worst_cell", "invalid_cells"} <= set(amap["summary"]["linear_model_nrmse"])
    assert amap["summary"]["all_pass"] is True
    (stop,) = amap["stops"]  # TINY's one car on the default stops case
    assert stop["engaged"] and stop["verdict"] == "pass" and stop["reference_engagements"]["bump"] >= 1
    entry = data["contact_convergence"]["ice/lift_off_pothole"]
    assert entry["timesteps"] == [1e-3, 5e-4, 2.5e-4] and len(entry["nrmse"]) == 3 and entry["order"] >= 1.5
    assert set(entry["largest_timestep_for"]) == {"0.02", "0.005", "0.001"}


@pytest.mark.parametrize("where", ["under_a_file", "is_a_file"])
def test_bad_out_is_one_line_and_exit_2(where, tmp_path, capsys):
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder")
    out = blocker / "report" if where == "under_a_file" else blocker
    assert main(["validate", "--quick", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("qc-mujoco validate: error:") and "file.txt" in err[0]


def test_help_documents_quick_and_the_exit_codes(capsys):
    with pytest.raises(SystemExit):
        main(["validate", "--help"])
    text = capsys.readouterr().out
    assert "--quick" in text
    for code in ("0  every check passed", "1  a check failed", "2  bad input"):
        assert code in text


def test_importing_the_package_draws_nothing():
    # matplotlib is imported (and no backend chosen) only when the report's figures are drawn.
    import subprocess
    import sys

    code = "import sys, qc_mujoco.analyses.validation, qc_mujoco.cli.validate; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
