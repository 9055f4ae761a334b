"""OpenCRG files that must be refused in one line, before any simulation and before the C
library allocates for them: holes on the driven long section, data sections that do not
cover what the header declares, increments that cannot describe a road. The C library's
own stderr lines never reach the user (checked at the file descriptor, capfd). And
chainage: a CRG road starting at u = 730 m runs."""

import numpy as np
import pycrg
import pytest

from qc_mujoco.sim import engine
from qc_mujoco.scenario import roadfile
from qc_mujoco.cli import main
from qc_mujoco.errors import QcError

V = (-1.0, 0.0, 1.0)  # m: the long sections of every file here (right, reference line, left)
N, DU = 221, 0.1  # 221 cross sections every 0.1 m: 22 m declared
U = np.arange(N) * DU
COLUMNS = [0.01 * np.sin(U), 0.0333 * (U > 3.0), 0.02 * np.cos(U)]  # m: one long section each


def crg_text(path, *, start=0.0, inc=DU, end=None, fmt="LRFI", holes=(), rows=None, columns=COLUMNS):
    """An OpenCRG file in a text encoding (LRFI: 10-character fields, LDFI: 20), written
    from the format's definition: $ROAD_CRG with the u grid, equidistant long sections,
    $KD_Definition, then one cross section per line; ``holes`` are (row, column) cells
    written as the standard's '*missing*'; ``rows`` keeps only that many data lines."""
    end = start + inc * (len(columns[0]) - 1) if end is None else end
    lines = ["$CT", "written by hand in test_road_crg_checks", "$", "$ROAD_CRG",
             f"reference_line_start_u = {start}", f"reference_line_end_u = {end}",
             f"reference_line_increment = {inc}",
             f"long_section_v_right = {V[0]}", f"long_section_v_left = {V[-1]}",
             f"long_section_v_increment = {V[1] - V[0]}", "$",
             "$KD_Definition", f"#:{fmt}"] + [f"D:long section {i + 1},m" for i in range(len(V))] + ["$", "$" * 72]
    width = 10 if fmt == "LRFI" else 20
    data = list(zip(*columns))[:rows]
    for i, row in enumerate(data):
        lines.append("".join("*missing*".rjust(width) if (i, j) in holes
                             else f"{value:{width}.{6 if width == 10 else 12}f}" for j, value in enumerate(row)))
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def refused(capfd, monkeypatch, path, *extra):
    """Run the CLI on ``path``; assert exit 2 and one line on stderr (file descriptor 2,
    where the C library writes), nothing on stdout, no simulation; return the line."""
    monkeypatch.setattr(engine, "run_batch", lambda *a, **k: pytest.fail("simulated a bad road file"))
    code = main(["run", "--scenario", "road", "--road", str(path), "--no-recording", *extra])
    out, err = capfd.readouterr()
    assert code == 2, err
    assert out == "" and err.count("\n") == 1 and err.startswith("qc-mujoco run: error: "), err
    return err


@pytest.mark.parametrize("fmt", ["LRFI", "LDFI"])
def test_a_hole_on_the_driven_long_section_is_refused_with_its_u_and_v(fmt, tmp_path, capfd, monkeypatch):
    path = crg_text(tmp_path / f"hole_{fmt}.crg", fmt=fmt, holes={(100, 1)})  # u = 10 m on the reference line
    err = refused(capfd, monkeypatch, path)
    assert "has a hole (a missing value) at u = 10 m, v = 0 m" in err
    # Between two long sections, both carry the height: a hole in either is on the driven line.
    with pytest.raises(QcError, match=r"hole \(a missing value\) at u = 10 m, v = 0 m"):
        roadfile.load(path, offset=0.5)


def test_a_hole_off_the_driven_long_section_is_fine(tmp_path):
    path = crg_text(tmp_path / "edge.crg", holes={(100, 0), (7, 0)})  # the right edge, unmeasured twice
    road = roadfile.load(path, offset=0.0)
    # The reference line as written (LRFI: 6 decimals; the C API holds single precision).
    expected = np.round(COLUMNS[1], 6)
    np.testing.assert_allclose(road.profile.z, expected - expected[0], atol=1e-8)
    with pytest.raises(QcError, match=r"at u = 0.7 m, v = -1 m, on the long section driven at v = -0.5 m"):
        roadfile.load(path, offset=-0.5)


def test_a_truncated_data_section_is_refused_without_the_c_librarys_noise(tmp_path, capfd, monkeypatch):
    path = crg_text(tmp_path / "cut.crg", rows=91)  # 9 m of the 22 m declared
    assert "declares 22 m, holds 9 m" in refused(capfd, monkeypatch, path)
    # pycrg's own writer, binary and double-precision text, cut at 40% of its bytes: the C
    # library prints "calcRefLine: Reference line definition error" straight to fd 2.
    z = np.stack(COLUMNS, axis=1)
    for fmt, message in (("LDFI", "declares 22 m, holds 7.7 m"), ("KRBI", "data section seems too small")):
        whole = tmp_path / f"whole_{fmt}.crg"
        pycrg.write(str(whole), z, DU, list(V), fmt=fmt)
        data = whole.read_bytes()
        cut = tmp_path / f"cut_{fmt}.crg"
        cut.write_bytes(data[:len(data) * 4 // 10 + 3])
        assert message in refused(capfd, monkeypatch, cut), fmt


@pytest.mark.parametrize("header, message", [
    (dict(inc=0.0, end=22.0), "reference_line_increment = 0.0 m; the u increment must be a number > 0 m"),
    (dict(inc=-0.1, end=22.0), "the u increment must be a number > 0 m"),
    (dict(inc=1e-9, end=22.0), "declares 22 m, holds 2.2e-07 m"),  # 2.2e10 cross sections declared
    (dict(end=1e9), "declares 1e+09 m, holds 22 m"),
    (dict(start=5.0, end=1.0), "reference_line_end_u = 1 m is not after reference_line_start_u = 5 m"),
], ids=["increment 0", "negative increment", "increment 1e-9", "END_U 1e9", "end before start"])
def test_a_header_that_does_not_describe_the_data_is_one_line(header, message, tmp_path, capfd, monkeypatch):
    path = crg_text(tmp_path / "h.crg", **header)
    assert message in refused(capfd, monkeypatch, path)


def test_a_consistent_1e9_m_increment_is_refused_before_its_lead_in_is_allocated(tmp_path, capfd, monkeypatch):
    # 221 cross sections 1 nm apart, as declared: the 12.5 m flat lead-in at 20 m/s would
    # take 1.25e10 samples on that grid (a 93 GiB allocation before this check).
    path = crg_text(tmp_path / "nano.crg", inc=1e-9)
    assert "terrain samples" in refused(capfd, monkeypatch, path, "--duration", "1")


def test_a_crg_road_with_its_chainage_at_730_m_runs(tmp_path, capfd):
    # ASAM's Belgian-block sample starts at u = 730 m: a 12 m wavy road from there.
    rel = np.arange(1201) * 0.01
    wave = np.round(0.01 * np.sin(2 * np.pi * rel / 1.7) * (rel > 1), 6)
    path = crg_text(tmp_path / "chainage.crg", start=730.0, inc=0.01, columns=[wave, wave, np.zeros_like(rel)])
    road = roadfile.load(path)
    assert road.profile.x_range[0] == pytest.approx(730.0, abs=1e-9) and road.profile.uniform
    np.testing.assert_allclose(road.profile.z, wave, atol=1e-8)  # LRFI: single precision in the C API
    code = main(["run", "--scenario", "road", "--road", path, "--speed", "5", "--duration", "1.2",
                 "--no-recording"])
    out, err = capfd.readouterr()
    assert code == 0 and "verdict: PASS" in out and "road_start=730" in out, err
    assert err == ""
