"""Parameter files: `qc-mujoco params` writes a preset as TOML, `run --params` reads it back."""

import json
import math
import os
import subprocess
import sys

import pytest

from linear_ref import FIELD_UNITS, PRESETS
from qc_mujoco.fileio import paramfile
from qc_mujoco.cli import main
from qc_mujoco.errors import QcError


@pytest.mark.parametrize("vehicle", sorted(PRESETS))
def test_params_command_round_trips_the_preset(vehicle, capsys, tmp_path):
    assert main(["params", "--vehicle", vehicle]) == 0
    text = capsys.readouterr().out
    path = tmp_path / f"{vehicle}.toml"
    path.write_text(text)
    loaded = paramfile.load(path)
    # Exact: repr of a float round-trips, and TOML reads the same digits back.
    assert loaded == PRESETS[vehicle].to_dict()
    assert PRESETS[vehicle].replace(**loaded) == PRESETS[vehicle]
    for name, unit in FIELD_UNITS.items():  # every field, its unit as a comment
        assert any(line.startswith(f"{name} = ") and f"# [{unit}]" in line for line in text.splitlines()), name
    assert "bump_clearance = inf" in text  # TOML's own infinity


def test_run_takes_a_parameter_file_and_set_wins(capsys, tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("# my car\nm_wheel = 60\nk_susp = 5e4\n")
    assert main(["run", "--scenario", "road_step", "--json", "--no-recording", "--params", str(path),
                 "--set", "k_susp=48000"]) == 0
    params = json.loads(capsys.readouterr().out)["params"]
    assert params["m_wheel"] == 60.0  # from the file
    assert params["k_susp"] == 48000.0  # --set on top of the file
    assert params["m_seat"] == PRESETS["ev"].m_seat  # the rest from the preset


def test_infinity_where_a_field_allows_it(tmp_path):
    path = tmp_path / "stops.toml"
    path.write_text("k_stop = 1e5\nbump_clearance = 0.05\nrebound_clearance = inf\n")
    params = PRESETS["ev"].replace(**paramfile.load(path))
    assert params.bump_clearance == 0.05 and math.isinf(params.rebound_clearance)


@pytest.mark.parametrize("text, message", [
    ("mass = 3\n", "unknown parameter 'mass' in '{path}'; available: m_seat, m_body, m_wheel, k_seat"),
    ("m_wheel = '60'\n", "parameter m_wheel in '{path}' must be a number [kg], got '60'"),
    ("m_wheel = true\n", "parameter m_wheel in '{path}' must be a number [kg], got True"),
    ("m_wheel = nan\n", "must be a number [kg], got nan"),
    ("m_wheel = [60]\n", "must be a number [kg], got [60]"),
    ("m_wheel 60\n", "is not valid TOML"),
    ("[car]\nm_wheel = 60\n", "unknown parameter 'car'"),
])
def test_bad_parameter_file_is_one_line(text, message, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(QcError) as exc:
        paramfile.load(path)
    assert message.format(path=path) in str(exc.value) and "\n" not in str(exc.value)


@pytest.mark.parametrize("text, message", [
    ("m_wheel = inf\n", "m_wheel must be a finite number > 0 kg, got inf"),  # inf where the field forbids it
    ("k_tyre = -1\n", "k_tyre must be a finite number > 0 N/m"),
])
def test_out_of_range_values_fail_in_the_command_line(text, message, tmp_path, capsys):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert main(["run", "--no-recording", "--params", str(path)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


def test_missing_parameter_file(tmp_path, capsys):
    assert main(["run", "--no-recording", "--params", str(tmp_path / "none.toml")]) == 2
    assert "cannot read parameter file" in capsys.readouterr().err


def test_a_fifo_is_refused_at_once_not_waited_on(tmp_path):
    # Reading a FIFO blocks until something writes to it: `--params FIFO` hung forever. Run in
    # a child process with a generous hang guard (60 s; it takes about a second).
    fifo = tmp_path / "params.toml"
    os.mkfifo(fifo)
    try:
        done = subprocess.run([sys.executable, "-m", "qc_mujoco", "run", "--params", str(fifo), "--no-recording"],
                              cwd=tmp_path, capture_output=True, text=True, timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("qc-mujoco run --params FIFO is still waiting after 60 s")
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == (f"qc-mujoco run: error: cannot read parameter file '{fifo}': it is a FIFO; "
                           f"give a regular file\n")


def test_a_device_or_a_folder_is_not_a_parameter_file(tmp_path):
    # /dev/null read as an empty file (no overrides): the preset ran as if no file were given.
    with pytest.raises(QcError, match="cannot read parameter file '/dev/null': it is a character device"):
        paramfile.load("/dev/null")
    with pytest.raises(QcError, match="it is a folder"):
        paramfile.load(tmp_path)


def test_a_huge_file_is_refused_from_its_size(tmp_path):
    path = tmp_path / "big.toml"
    path.write_text("m_wheel = 60\n" + "#" * 1_000_000 + "\n")  # valid TOML, over the limit
    with pytest.raises(QcError, match=r"is 1,000,014 bytes; a parameter file \(13 fields\) is at most 1,000,000 bytes"):
        paramfile.load(path)
    path.write_text("m_wheel = 60\n" + "#" * 1000 + "\n")  # a long comment is fine
    assert paramfile.load(path) == {"m_wheel": 60.0}
