"""Road files the terrain cannot carry or the machine cannot hold: zero-width spikes and
features too narrow for the terrain's boxes are refused (the engine and the reference must
see one geometry), a FIFO is refused instead of waited on, and a file too large for
--max-memory is refused from its size before it is read."""

import os
import subprocess
import sys

import numpy as np
import pytest

from qc_mujoco.sim import engine, model
from qc_mujoco.fileio import files, resources
from qc_mujoco.scenario import roadfile, terrain
from qc_mujoco.cli import main
from qc_mujoco.errors import QcError


def write(tmp_path, name, text):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def refused(capsys, monkeypatch, path, *extra):
    monkeypatch.setattr(engine, "run_batch", lambda *a, **k: pytest.fail("simulated a bad road file"))
    code = main(["run", "--scenario", "road", "--road", str(path), "--no-recording", *extra])
    captured = capsys.readouterr()
    assert code == 2, captured.err
    assert captured.out == "" and captured.err.count("\n") == 1, captured.err
    return captured.err


@pytest.mark.parametrize("start", [0.0, 1200.0], ids=["at 0 m", "at 1200 m"])
def test_a_zero_width_spike_is_refused_at_its_distance(start, tmp_path, capsys, monkeypatch):
    # The spike: the reference's wheel rolled over it, MuJoCo's boxes had none (FAIL, 19.4%).
    rows = [(0, 0), (5, 0), (5, 0.05), (5, 0), (20, 0)]
    path = write(tmp_path, "spike.csv", "".join(f"{start + d:g},{h:g}\n" for d, h in rows))
    err = refused(capsys, monkeypatch, path, "--speed", "5", "--duration", "2.5")
    assert f"has a spike of zero width at distance {start + 5:g} m" in err


def test_zero_width_spikes_against_hand_counted_profiles():
    def prof(x, z):
        return terrain.Profile(np.array(x, float), np.array(z, float))

    np.testing.assert_array_equal(terrain.zero_width_spikes(prof([0, 5, 5, 5, 9], [0, 0, 0.05, 0, 0])), [5.0])
    # A step (two vertices at one x) and a zero-width crack (below both ends) are carried:
    # a wall is two box faces, and no wheel reaches into a crack of no width.
    assert terrain.zero_width_spikes(prof([0, 5, 5, 9], [0, 0, 0.1, 0.1])).size == 0
    assert terrain.zero_width_spikes(prof([0, 5, 5, 5, 9], [0, 0, -0.05, 0, 0])).size == 0
    # Four vertices at one x, the tip in the middle: one spike; a pothole's walls: none.
    np.testing.assert_array_equal(
        terrain.zero_width_spikes(prof([0, 2, 2, 2, 2, 9], [0, 0, 0.01, 0.07, 0.02, 0.02])), [2.0])
    assert terrain.zero_width_spikes(terrain.pothole()).size == 0


def test_a_feature_too_narrow_for_the_boxes_is_refused(tmp_path, capsys, monkeypatch):
    # 0.2 mm wide, 5 cm high, steep sides: the box under each side is 0.5 m deep along its
    # (almost horizontal) normal and stood 0.05 m above the road beside it (body NRMSE 30%).
    path = write(tmp_path, "narrow.csv", "0,0\n5,0\n5.0001,0.05\n5.0002,0\n20,0\n")
    err = refused(capsys, monkeypatch, path, "--speed", "5", "--duration", "2.5")
    assert "has a feature too narrow for MuJoCo's terrain boxes near distance 5 m" in err
    with pytest.raises(QcError, match="too narrow for MuJoCo's terrain boxes"):  # model.build guards it too
        model.build("ev", terrain=terrain.Profile(np.array([-5, 5, 5.0001, 5.0002, 20]),
                                                  np.array([0, 0, 0.05, 0, 0])))
    # The same feature with vertical walls is exactly what the boxes carry: accepted.
    model.check_boxes(terrain.Profile(np.array([-5, 5, 5, 5.0002, 5.0002, 20.0]), np.array([0, 0, 0.05, 0.05, 0, 0])))


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_fifo_as_road_is_refused_not_waited_on(tmp_path):
    fifo = tmp_path / "road.csv"
    os.mkfifo(fifo)
    # A subprocess, so that a reader that blocks is killed by the hang guard (60 s: the
    # import alone takes a few seconds on a busy machine) instead of hanging the suite.
    cmd = [sys.executable, "-m", "qc_mujoco", "run", "--scenario", "road", "--road", str(fifo), "--no-recording"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "it is a FIFO; give a regular file" in proc.stderr
    assert proc.stderr.count("\n") == 1 and proc.stdout == ""


def test_a_file_over_the_memory_budget_is_refused_from_its_size_before_it_is_read(tmp_path, capsys, monkeypatch):
    path = tmp_path / "huge.csv"
    with open(path, "wb") as f:
        f.truncate(60_000_000)  # a sparse 60 MB file: made at once, no disk written
    monkeypatch.setattr(files, "read_input", lambda *a, **k: pytest.fail("read a file over the budget"))
    # The interpreter's base plus 50 MB: less than reading 60 MB takes (3 B a byte).
    limit = f"{(resources.BASE_BYTES + 50e6) / resources.GB:.4f}"
    err = refused(capsys, monkeypatch, path, "--max-memory", limit)
    assert "is 60 MB: reading it needs about" in err and f"more than the {float(limit):g} GB allowed" in err


def test_a_file_with_more_samples_than_the_budget_is_refused_before_parsing(tmp_path, capsys, monkeypatch):
    path = tmp_path / "many.csv"
    path.write_bytes(b"".join(b"%d,0\n" % i for i in range(300_000)))  # 2.6 MB, 300,000 samples
    monkeypatch.setattr(np, "loadtxt", lambda *a, **k: pytest.fail("parsed a file over the budget"))
    # A budget between what the bytes alone need (base + 3 x 2.6 MB) and what they need with
    # the 300,001 samples held (+ 300,001 x 250 B = 75 MB more): refused on the count.
    size = path.stat().st_size
    bytes_alone = resources.BASE_BYTES + resources.ROAD_READ_BYTES_PER_FILE_BYTE * size
    with_samples = bytes_alone + resources.ROAD_BYTES_PER_SAMPLE * 300_001
    err = refused(capsys, monkeypatch, path, "--max-memory", f"{(bytes_alone + with_samples) / 2 / resources.GB:.4f}")
    assert f"and its 300,001 samples needs about {with_samples / resources.GB:.2g} GB" in err


def test_the_fast_reader_and_the_line_checked_reader_agree(tmp_path):
    # Two independent parsers of one file: NumPy's C reader and the line-by-line one.
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.uniform(0.0, 0.02, 5000)) + 730.0
    z = rng.normal(0.0, 0.01, 5000)
    text = "distance;height\r\n" + "".join(f"{a:.9f};{b:.9f}\r\n" for a, b in zip(x, z))
    data = text.encode()
    fx, fz = roadfile._parse_fast(data)
    cx, cz = roadfile._parse_checked("r.csv", data)
    np.testing.assert_array_equal(fx, cx)
    np.testing.assert_array_equal(fz, cz)
    np.testing.assert_allclose(fx, x, atol=5e-10)  # 9 decimals written


def test_a_file_that_is_no_text_or_one_endless_line_is_refused_quickly(tmp_path, capsys, monkeypatch):
    zeros = tmp_path / "zeros.csv"
    with open(zeros, "wb") as f:
        f.truncate(1_000_000)  # NUL bytes: the sparse files read as one 1 MB "line"
    assert "is not a text file (it holds NUL bytes)" in refused(capsys, monkeypatch, zeros)
    line = write(tmp_path, "line.csv", "1" * 1_000_000)
    assert "line 1: 1,000,000 bytes long" in refused(capsys, monkeypatch, line)
