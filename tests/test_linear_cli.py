"""The ``qc-mujoco linear`` subcommand."""

import json

import pytest

from qc_mujoco.cli import main

STEP_OUTPUTS = ("seat_disp", "body_disp", "wheel_disp", "seat_vel", "body_vel", "wheel_vel", "seat_acc")


def test_table_for_both_cars(capsys):
    assert main(["linear"]) == 0
    out = capsys.readouterr().out
    assert "1 m road step (values per metre of step" in out
    assert "\nICE: m_seat 90 kg, m_body 110 kg" in out and "\nEV: m_seat 90 kg, m_body 130 kg" in out
    for name in STEP_OUTPUTS:
        assert out.count(f"    {name} ") == 2, name
    assert "(overdamped)" in out and "within 2% of final value 1" in out


def test_json_is_strict_and_complete(capsys):
    assert main(["linear", "--vehicle", "ice", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)  # strict: no NaN tokens would parse in JSON
    assert list(data) == ["ice"]
    ice = data["ice"]
    assert ice["params"]["k_susp"] == 44070.0
    assert [m["label"] for m in ice["modes"]] == ["body", "wheel", "seat"]
    step = ice["step"]
    settings = (step["amplitude_m"], step["duration_s"], step["timestep_s"], step["band"])
    assert settings == (1.0, 5.0, 0.001, 0.02)
    assert list(step["outputs"]) == list(STEP_OUTPUTS)
    assert step["outputs"]["body_vel"]["overshoot"] is None  # nan -> null
    body = step["outputs"]["body_disp"]
    assert body["final_value"] == 1.0 and 0 < body["settling_time_s"] < 5.0


def test_json_both(capsys):
    assert main(["linear", "--json"]) == 0
    assert list(json.loads(capsys.readouterr().out)) == ["ice", "ev"]


def test_help_and_bad_vehicle(capsys):
    with pytest.raises(SystemExit) as info:
        main(["linear", "--help"])
    assert info.value.code == 0
    assert "--vehicle {ice,ev,both}" in capsys.readouterr().out
    with pytest.raises(SystemExit) as info:
        main(["linear", "--vehicle", "bus"])
    assert info.value.code == 2  # argparse's usage error
