"""What scripts rely on: `run`'s exit status, deterministic --json, and output that fails in
one line (a full device, a closed pipe, a file name too long), never a traceback."""

import json
import os
import subprocess
import sys

import pytest

from qc_mujoco.sim import engine
from qc_mujoco.cli import join_negative_numbers, build_parser, main

# Every wall-clock figure --json prints (the lead moves them into one "timing" object).
WALL_CLOCK_KEYS = ("timing", "engine_wall_time_s")


def qc(*args, cwd, **kwargs):
    return subprocess.run([sys.executable, "-m", "qc_mujoco", *args], capture_output=True, text=True, cwd=cwd,
                          **kwargs)


def one_error_line(stderr: str) -> str:
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in stderr, stderr
    return lines[0]


def test_exit_status_is_0_on_pass_and_1_on_fail(capsys):
    assert main(["run", "--scenario", "road_step", "--no-recording"]) == 0
    assert "verdict: PASS" in capsys.readouterr().out
    # A tolerance below RK4's own error on this run (NRMSE ~1e-8) makes it a fail.
    assert main(["run", "--scenario", "road_step", "--tolerance", "1e-12", "--no-recording"]) == 1
    assert "verdict: FAIL" in capsys.readouterr().out


def test_exit_status_of_the_process_and_help(tmp_path):
    proc = qc("run", "--scenario", "road_step", "--tolerance", "1e-12", "--no-recording", cwd=tmp_path)
    assert proc.returncode == 1 and "verdict: FAIL" in proc.stdout and proc.stderr == ""
    help_text = qc("run", "--help", cwd=tmp_path).stdout
    assert "exit status:" in help_text
    for line in ("0  the verdict is pass", "1  the verdict is anything else", "2  bad input"):
        assert line in help_text


def test_two_identical_runs_print_identical_json_but_for_timing(capsys):
    texts = []
    for _ in range(2):
        assert main(["run", "--scenario", "pothole", "--json", "--no-recording", "--no-cache", "--no-advice"]) == 0
        texts.append(capsys.readouterr().out)
    a, b = (json.loads(t) for t in texts)
    for key in WALL_CLOCK_KEYS:
        a.pop(key, None), b.pop(key, None)
    assert json.dumps(a, indent=2) == json.dumps(b, indent=2)
    # ...and the raw texts differ in nothing else: the same lines apart from the timing ones.
    strip = [[ln for ln in t.splitlines() if not any(f'"{k}"' in ln for k in WALL_CLOCK_KEYS)] for t in texts]
    assert strip[0] == strip[1]


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_stdout_to_a_full_device_is_one_line(tmp_path):
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "qc_mujoco", "run", "--no-recording"], stdout=full,
                              stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    assert one_error_line(proc.stderr) == "qc-mujoco run: error: cannot write the output: No space left on device"


def test_stdout_to_a_closed_pipe_is_one_line(tmp_path):
    # `| head -c 10` closes the pipe after 10 bytes, but whether the run writes after that
    # is a race (the whole table may fit in the pipe's buffer first). A pipe whose reading
    # end is closed before the run starts makes every write fail, as the late ones do there.
    read_end, write_end = os.pipe()
    os.close(read_end)
    try:
        proc = subprocess.run([sys.executable, "-m", "qc_mujoco", "run", "--no-recording"], stdout=write_end,
                              stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    finally:
        os.close(write_end)
    assert proc.returncode == 2
    assert one_error_line(proc.stderr) == "qc-mujoco run: error: cannot write the output: Broken pipe"


def test_a_300_character_recording_name_fails_before_the_run(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(engine, "run_batch", lambda *a, **k: pytest.fail("simulated before checking --rrd"))
    assert main(["run", "--rrd", str(tmp_path / ("x" * 300 + ".rrd"))]) == 2
    err = capsys.readouterr().err
    assert "cannot write recording" in err and "too long" in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_an_empty_recording_name_is_an_error(capsys, monkeypatch):
    monkeypatch.setattr(engine, "run_batch", lambda *a, **k: pytest.fail("simulated with --rrd ''"))
    assert main(["run", "--rrd", ""]) == 2
    assert "--rrd needs a file name" in capsys.readouterr().err


@pytest.mark.parametrize("argv, expected", [
    (["run", "--force", "-1e3"], ["run", "--force=-1e3"]),
    (["run", "--height", "-.05", "--speed", "-inf"], ["run", "--height=-.05", "--speed=-inf"]),
    (["run", "--set", "m_wheel=-3", "--json"], ["run", "--set", "m_wheel=-3", "--json"]),  # not an option value
    (["run", "--force=-2"], ["run", "--force=-2"]),
    (["run", "--json", "-1e3"], ["run", "--json", "-1e3"]),  # --json takes no value: left to argparse
])
def test_negative_numbers_are_joined_to_their_option(argv, expected):
    assert join_negative_numbers(build_parser(), argv) == expected


def test_negative_number_in_exponent_notation_runs(capsys):
    assert main(["run", "--scenario", "force_step", "--force", "-1e3", "--json", "--no-recording"]) == 0
    assert json.loads(capsys.readouterr().out)["scenario_options"]["force"] == -1000.0
    assert main(["run", "--speed", "-inf", "--no-recording"]) == 2  # a number, refused as such
    assert "speed must be a finite number > 0" in capsys.readouterr().err
