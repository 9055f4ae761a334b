"""Road files: CSV and OpenCRG read into profiles, the road scenario against the built-in
pothole, and every bad file refused in one line before any simulation."""

import numpy as np
import pycrg
import pytest

from qc_mujoco.sim import engine
from qc_mujoco.scenario import roadfile, scenarios
from qc_mujoco.pipeline import runner
from qc_mujoco.cli import main
from qc_mujoco.errors import QcError

POTHOLE_CSV = "distance [m], height [m]\n0, 0\n0, -0.1\n0.6, -0.1\n0.6, 0\n5, 0\n"  # the default pothole


def write(tmp_path, name, text):
    path = tmp_path / name
    (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
    return str(path)


def test_csv_of_the_default_pothole_gives_the_builtin_potholes_metrics(tmp_path):
    path = write(tmp_path, "pothole.csv", POTHOLE_CSV)
    builtin = scenarios.make("pothole", speed=0.5)
    road = scenarios.make("road", road=path, speed=0.5, duration=builtin.duration)
    assert road.representation == "boxes"  # a repeated distance: not a uniform grid
    dt = builtin.timestep  # the road scenario's own default is finer; compare like with like
    a = runner.run("ev", builtin, timestep=dt)
    b = runner.run("ev", road, timestep=dt)
    assert a.verdict == b.verdict == "pass"
    for name, m in a.comparison.channels.items():
        other = b.comparison.channels[name]
        # The same geometry as boxes of other lengths (the road file's extent differs): the
        # collision arithmetic may differ at round-off, 1e-9 of each figure.
        for key in ("nrmse", "max_abs_error", "rms_error", "peak_engine", "peak_reference"):
            assert getattr(other, key) == pytest.approx(getattr(m, key), rel=1e-9, abs=1e-15), (name, key)


def test_csv_forms_header_comments_separators(tmp_path):
    path = write(tmp_path, "r.csv", "# measured\n x\tz \n1.0\t0.5\n1.5;0.52\n2.0 0.49\n2.5,0.5\n")
    r = roadfile.load(path)
    np.testing.assert_array_equal(r.profile.x, [1.0, 1.5, 2.0, 2.5])
    np.testing.assert_allclose(r.profile.z, [0.0, 0.02, -0.01, 0.0], atol=1e-15)  # relative to the start
    assert r.start_height == 0.5 and r.profile.uniform and r.format == "csv"


def _hand_written_crg(path, u, columns, v=(-1.0, 0.0, 1.0)):
    """An OpenCRG file in its text encoding LRFI, written from the format's definition (not
    by a library): $CT comment, $ROAD_CRG with the u grid and equidistant long sections,
    $KD_Definition naming the data channels, then one cross section per line."""
    lines = ["$CT", "written by hand in test_roadfile", "$", "$ROAD_CRG",
             f"reference_line_start_u = {u[0]}", f"reference_line_end_u = {u[-1]}",
             f"reference_line_increment = {u[1] - u[0]}",
             f"long_section_v_right = {v[0]}", f"long_section_v_left = {v[-1]}",
             f"long_section_v_increment = {v[1] - v[0]}", "$",
             "$KD_Definition", "#:LRFI"] + [f"D:long section {i + 1},m" for i in range(len(v))] + ["$", "$" * 72]
    lines += ["".join(f"{value:10.6f}" for value in row) for row in zip(*columns)]
    path.write_text("\n".join(lines) + "\n")


def test_hand_written_text_crg_reads_back_to_the_same_profile(tmp_path):
    u = np.round(np.arange(101) * 0.1, 10)
    right, centre, left = 0.002 * u, 0.01 * np.sin(3 * u), -0.003 * u + 0.004
    columns = [np.round(c, 6) for c in (right, centre, left)]  # what the file holds
    path = tmp_path / "hand.crg"
    _hand_written_crg(path, u, columns)
    pycrg.DataSet.open(str(path), check=True).close()  # the C API accepts it as valid
    for offset, col in ((0.0, columns[1]), (1.0, columns[2]), (-1.0, columns[0])):
        r = roadfile.load(path, offset=offset)
        assert r.format == "crg" and r.offset == offset and r.profile.uniform
        np.testing.assert_allclose(r.profile.x, u, atol=1e-12)
        # LRFI is single precision: 2e-9 m resolution at these heights (a few cm).
        np.testing.assert_allclose(r.profile.z, col - col[0], atol=1e-8)
        assert r.start_height == pytest.approx(col[0], abs=1e-8)


@pytest.mark.parametrize("fmt, atol", [
    # The C API evaluates in single precision: 2**-24 x 0.02 m = 1.2e-9 m at these heights.
    ("KRBI", 2e-9), ("LDFI", 2e-9), ("KDBI", 2e-9),
    ("LRFI", 6e-8),  # its 9-character text fields hold 7 decimals beside a sign: 5e-8 m rounding
])
def test_every_crg_encoding_reads_back(fmt, atol, tmp_path):
    u = np.arange(201) * 0.05
    z = np.stack([0.02 * np.cos(u), 0.01 * np.sin(2 * u), np.zeros_like(u)], axis=1)
    path = tmp_path / f"road_{fmt}.crg"
    pycrg.write(str(path), z, 0.05, [-0.5, 0.0, 0.5], fmt=fmt)
    r = roadfile.load(path, offset=-0.5)
    np.testing.assert_allclose(r.profile.z, z[:, 0] - z[0, 0], atol=atol)


def test_road_scenario_over_a_crg_runs_and_grades(tmp_path, capsys):
    u = np.arange(1001) * 0.01
    z = np.stack([np.zeros_like(u), 0.01 * np.sin(2 * np.pi * u / 1.7) * (u > 1)], axis=1)
    path = tmp_path / "wavy.crg"
    pycrg.write(str(path), z, 0.01, [0.0, 1.0], fmt="KRBI")
    # An OpenCRG grid is uniform: the heightfield, measured cheaper at the same agreement.
    assert scenarios.make("road", road=str(path), road_offset=1.0).representation == "heightfield"
    code = main(["run", "--scenario", "road", "--road", str(path), "--road-offset", "1", "--speed", "5",
                 "--no-recording"])
    out = capsys.readouterr().out
    assert code == 0 and "verdict: PASS" in out and "road=" in out


BAD = [
    ("missing", None, "no such file"),
    ("empty.csv", "", "is empty"),
    ("folder", "DIR", "it is a folder"),
    ("binary.csv", b"\xff\xfe\x00\x81\x00", "is not a text file"),
    ("one.csv", "0\n1\n", "line 1: expected two columns, distance [m] and height [m]"),
    ("three.csv", "0,0\n1,0,3\n", "line 2: expected two columns"),
    ("word.csv", "0,0\n1,abc\n", "line 2: the height 'abc' is not a number"),
    ("back.csv", "0,0\n1,0\n0.5,0\n2,0\n", "line 3: distance 0.5 m comes after 1 m (line 2); distances must not "
                                          "decrease (a repeated distance is a vertical step)"),
    ("nan.csv", "0,0\n1,0\n2,nan\n3,0\n", "line 3: no height (nan): a hole in the profile"),
    ("hole.csv", "0,0\n1,\n2,0\n", "line 2: no height (empty cell): a hole in the profile"),
    ("nodist.csv", "0,0\n,0.1\n2,0\n", "line 2: no distance (empty cell)"),
    ("inf.csv", "0,0\n1,inf\n", "line 2: the height 'inf' is not finite"),
    ("single.csv", "d,z\n0,0\n", "has 1 data line(s); expected at least 2"),
    ("flat.csv", "0,0\n100,0\n", "is flat within 1e-06 m"),
    ("short.csv", "0,0\n0.5,0.01\n1,0\n", "covers 1 m; at 20 m/s for 5 s the wheel needs 90.31 m of it"),
    ("wall.csv", "0,0\n5,0\n5,0.2\n50,0.2\n", "has a wall near distance 4."),
    ("broken.crg", "$CT\nno data\n$\n", "cannot read OpenCRG road file"),
    ("x" * 300 + ".csv", None, "the file name is too long"),
]


@pytest.mark.parametrize("name, content, message", BAD, ids=[b[0][:12] for b in BAD])
def test_bad_road_file_is_one_line_and_exit_2_before_any_simulation(name, content, message, tmp_path, capsys,
                                                                    monkeypatch):
    path = tmp_path / name
    if content == "DIR":
        path.mkdir()
    elif content is not None:
        write(tmp_path, name, content)
    monkeypatch.setattr(engine, "run_batch", lambda *a, **k: pytest.fail("simulated a bad road file"))
    extra = ["--duration", "5"] if name == "short.csv" else []
    assert main(["run", "--scenario", "road", "--road", str(path), "--no-recording", *extra]) == 2
    captured = capsys.readouterr()
    assert message in captured.err, captured.err
    assert captured.err.count("\n") == 1 and captured.err.startswith("qc-mujoco run: error: ")
    assert captured.out == ""


def test_crg_offset_outside_the_road(tmp_path):
    path = tmp_path / "r.crg"
    pycrg.write(str(path), np.zeros((11, 2)), 0.1, [-1.0, 1.0], fmt="KDBI")
    with pytest.raises(QcError, match=r"road_offset 1.5 m is outside the road .* spans -1 to 1 m"):
        roadfile.load(path, offset=1.5)


def test_offset_is_for_crg_only_and_road_options_for_road_only(tmp_path):
    path = write(tmp_path, "p.csv", POTHOLE_CSV)
    with pytest.raises(QcError, match="--road-offset applies to OpenCRG"):
        scenarios.make("road", road=path, road_offset=0.5)
    with pytest.raises(QcError, match=r"option\(s\) --road do not apply to scenario 'pothole'"):
        scenarios.make("pothole", road=path)
    with pytest.raises(QcError, match="needs a road file: --road FILE"):
        scenarios.make("road")
    with pytest.raises(QcError, match="--terrain heightfield needs a road on a uniform distance grid"):
        scenarios.make("road", road=path, representation="heightfield")
