"""``qc-mujoco run`` from the command line: output, JSON fields, and one-line errors."""

import json
import os
import subprocess
import sys

import pytest

from qc_mujoco.pipeline import runner
from qc_mujoco.cli import main

REQUIRED_CHANNEL_KEYS = {"max_abs_error", "rms_error", "nrmse", "peak_engine", "peak_reference"}
REQUIRED_CONTACT_KEYS = {"lift_off", "airborne_time_s", "max_gap_m", "min_tyre_force_n", "reference_predicts_lift_off"}


def run_json(capsys, *args, status=0):
    assert main(["run", "--json", "--no-recording", *args]) == status
    return json.loads(capsys.readouterr().out)


def test_default_run_prints_table_and_verdict(capsys):
    assert main(["run", "--no-recording"]) == 0
    out = capsys.readouterr().out
    assert "EV pothole" in out and "verdict: PASS" in out
    for name in ("seat_disp", "body_disp", "wheel_disp", "tyre_force", "susp_defl"):
        assert name in out


def test_a_single_run_puts_its_twin_on_a_second_core(capsys, monkeypatch):
    # qc.run uses one thread unless asked; the command line's one run asks for two where the
    # machine has them (the terrain run and its kinematic twin side by side).
    from qc_mujoco import api

    asked = []
    real = api.run

    def spy(*args, **kwargs):
        asked.append(kwargs.get("threads"))
        return real(*args, **kwargs)

    monkeypatch.setattr(api, "run", spy)
    assert main(["run", "--no-recording", "--duration", "1"]) == 0
    assert asked == [min(2, os.cpu_count() or 1)] == [runner.single_run_threads()]


def test_json_has_the_promised_fields(capsys):
    # The tyre flies off the far edge; at the default step MuJoCo matches the exact contact
    # reference (measured 0.2% NRMSE, flights within 1 ms): a pass, exit status 0.
    out = run_json(capsys, "--vehicle", "ice", "--scenario", "pothole", "--speed", "10")
    for key in ("vehicle", "scenario", "integrator", "timestep", "params", "channels", "contact", "linear_valid",
                "verdict"):
        assert key in out
    assert out["vehicle"] == "ice" and out["scenario"] == "pothole" and out["integrator"] == "Euler"
    assert set(out["params"]) >= {"m_seat", "m_body", "m_wheel", "k_seat", "k_susp", "k_tyre", "c_seat", "c_susp",
                                  "c_tyre", "wheel_radius"}
    for name in ("seat_disp", "body_disp", "wheel_disp", "seat_vel", "body_vel", "wheel_vel", "seat_acc",
                 "body_acc", "wheel_acc", "susp_defl", "tyre_force"):
        assert REQUIRED_CHANNEL_KEYS <= set(out["channels"][name])
    assert REQUIRED_CONTACT_KEYS <= set(out["contact"])
    assert out["contact"]["lift_off"] is True and out["verdict"] == "pass"
    # Graded against the exact contact reference (issue 9's keys), the linear model under test.
    assert out["reference_model"] == "contact" and out["verdict_reason"]
    assert out["linear_model"]["valid"] is False and out["linear_valid"] is False
    assert {"engine_flights", "reference_flights", "missed_flights", "lift_off_time_error_s",
            "airborne_time_error_s"} <= set(out["contact"])
    assert len(out["contact"]["reference_flights"]) >= 1 and out["contact"]["missed_flights"] == []
    assert set(out["budget"]["body_disp"]) == {"integration", "contact", "linearisation"}
    assert set(out["linear_model"]["channels"]["body_disp"]) == {"nrmse"}


def test_set_overrides_a_parameter(capsys):
    out = run_json(capsys, "--scenario", "road_step", "--set", "m_wheel=60", "--set", "k_susp=50000")
    assert out["params"]["m_wheel"] == 60.0 and out["params"]["k_susp"] == 50000.0
    assert out["verdict"] == "pass"


@pytest.mark.parametrize("args, message", [
    (["--scenario", "pothol"], "unknown scenario 'pothol'; available: road_step"),
    (["--vehicle", "van"], "invalid choice: 'van'"),
    (["--integrator", "rk45"], "unknown integrator 'rk45'; available: Euler, implicit, implicitfast, RK4, discrete"),
    (["--set", "m_wheel=-3"], "m_wheel must be"),
    (["--set", "mass=3"], "unknown parameter 'mass' in --set; available: m_seat"),
    (["--set", "k_tyre=nan"], "k_tyre must be"),
    (["--speed", "-2"], "speed must be a finite number > 0"),
    (["--scenario", "road_step", "--integrator", "Euler", "--timestep", "0.05"], "diverged"),
    (["--timestep", "0"], "timestep must be a finite number in (0, 0.1] s"),
    (["--timestep", "1e-9"], "steps; at most 1e+07"),
    (["--depth", "0.3"], "depth must be at most half the wheel radius, 0.155 m"),
    (["--scenario", "road_step", "--height", "0.5"], "height must be at most half the wheel radius"),
    (["--scenario", "iso_road", "--road-class", "Z"], "unknown road class 'Z'; available: A, B, C, D, E, F, G, H"),
])
def test_bad_input_is_one_line_and_exit_2(args, message, tmp_path):
    """One line on stderr, exit 2, nothing on stdout, no MuJoCo log file left behind."""
    proc = subprocess.run([sys.executable, "-m", "qc_mujoco", "run", "--no-recording", *args],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    err = [line for line in proc.stderr.splitlines() if line.strip()]
    assert message in proc.stderr
    if message.startswith("invalid choice"):
        assert err[0].startswith("usage:") and err[-1].startswith("qc-mujoco run: error:")  # argparse's form
    else:
        assert err == [f"qc-mujoco run: error: {err[0].split('error: ', 1)[1]}"], proc.stderr  # one line, nothing else
    assert proc.stdout == ""
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


@pytest.mark.parametrize("command", ["run", "params", "linear", "replay", "validate", "paper", "sweep"])
def test_every_subcommand_has_help(command, capsys):
    with pytest.raises(SystemExit) as exc:
        main([command, "--help"])
    assert exc.value.code == 0
    assert "usage: qc-mujoco " + command in capsys.readouterr().out


@pytest.mark.parametrize("target, message", [
    ("folder", "it is a folder"), ("under_a_file", "is a file, not a folder"),
])
def test_bad_recording_path_fails_before_the_run(target, message, tmp_path):
    (tmp_path / "folder").mkdir()
    (tmp_path / "file").write_text("")
    path = {"folder": tmp_path / "folder", "under_a_file": tmp_path / "file" / "x.rrd"}[target]
    proc = subprocess.run([sys.executable, "-m", "qc_mujoco", "run", "--rrd", str(path)],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and message in proc.stderr and proc.stdout == ""
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "folder"]  # nothing written


def test_spawn_without_a_display_fails_before_the_run(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run([sys.executable, "-m", "qc_mujoco", "run", "--spawn"], capture_output=True, text=True,
                          cwd=tmp_path, env=env)
    assert proc.returncode == 2 and "cannot start a viewer" in proc.stderr and proc.stdout == ""


# Issue 17's narrow pothole cut to 1 s: RK4 at 0.25 ms, the previous default, fails it (9.2%
# NRMSE, measured); its default (Euler at 62.5 us) passes.
NARROW = ["--speed", "6.83", "--length", "0.079", "--depth", "0.063", "--duration", "1"]
FAILING = ["--integrator", "RK4", "--timestep", "0.00025"]


def test_a_failing_run_names_the_setting_that_would_pass_and_no_advice_skips_it(capsys):
    out = run_json(capsys, *NARROW, *FAILING, "--no-cache", status=1)
    advice = out["settings_advice"]
    best = advice["cheapest_pass"]
    assert best["verdict"] == "pass" and best["nrmse"] <= out["tolerance_nrmse"]
    assert best in advice["rungs"] and advice["rungs"][0]["role"] == "the run"
    assert all({"integrator", "timestep", "nrmse", "flights_agree", "verdict", "cost_s_per_s"} <= set(r)
               for r in advice["rungs"])
    assert any(f.startswith("the cheapest setting measured to pass this scenario: --integrator "
                            f"{best['integrator']} --timestep {best['timestep']:g}") for f in advice["findings"])
    # The advised setting run on its own passes (the target, on the short run).
    again = run_json(capsys, *NARROW, "--no-cache", "--no-advice", "--integrator", best["integrator"],
                     "--timestep", repr(best["timestep"]), status=0)
    assert again["settings_advice"] is None and again["verdict"] == "pass"


def test_find_settings_prints_the_front_and_writes_its_png(capsys, tmp_path):
    rrd = tmp_path / "narrow.rrd"
    assert main(["run", "--find-settings", "--rrd", str(rrd), "--no-cache", *NARROW, *FAILING]) == 1  # its verdict
    text = capsys.readouterr().out
    assert "settings graded on this scenario" in text and "->" in text  # the table and its cheapest pass
    for integrator in ("RK4", "Euler", "implicitfast", "implicit"):
        assert f"  {integrator} " in text
    png = tmp_path / "narrow.settings.png"
    assert f"settings plot: {png}" in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_no_advice_and_find_settings_exclude_each_other(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", "--no-advice", "--find-settings"])
    assert exc.value.code == 2 and "not allowed with argument" in capsys.readouterr().err
