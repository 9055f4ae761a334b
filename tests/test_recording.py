"""The Rerun recording of a run: what the file holds, that it is deterministic and written
atomically, and the ``qc-mujoco replay`` command."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from qc_mujoco import cli, model, recording, runner, scenarios, terrain
from qc_mujoco.compare import CHANNEL_UNITS
from qc_mujoco.errors import QcError

SHORT = dict(duration=2.0)  # 2 s at the default 0.5 m/s: the wheel crosses the whole pothole
LIFT_OFF = dict(speed=2.0, duration=1.0)  # fast enough for the tyre to leave the road at the edges


def _run(**options):
    return runner.run("ev", scenarios.make("pothole", **options))


@pytest.fixture(scope="module")
def result():
    return _run(**SHORT)


@pytest.fixture(scope="module")
def saved(result, tmp_path_factory):
    return recording.save(result, tmp_path_factory.mktemp("rrd") / "sub" / "run.rrd")


def _rerun(*args) -> subprocess.CompletedProcess:
    """The rerun CLI of the installed wheel (``-m rerun``: ``-m rerun_cli`` always exits 0 in 0.41)."""
    return subprocess.run([sys.executable, "-m", "rerun", *args], capture_output=True, text=True, timeout=60)


def _chunks(path, store=None):
    reader = RrdReader(path)
    return reader.stream(store=store).to_chunks()


def _chunk(path, entity, *, static=False):
    """The one temporal (or static) chunk of ``entity`` as a record batch."""
    found = [c for c in _chunks(path) if c.entity_path == f"/{entity}" and c.is_static == static]
    assert len(found) == 1, f"expected one {'static' if static else 'temporal'} chunk for /{entity}, got {len(found)}"
    return found[0].to_record_batch()


def _series(path) -> dict[str, np.ndarray]:
    """The SERIES struct column, flattened to {"engine.seat_disp": (N,) array, ...}."""
    column = _chunk(path, recording.SERIES).column(f"{recording.SERIES_ARCHETYPE}:{recording.SERIES_COMPONENT}")
    assert np.all(np.diff(column.offsets.to_numpy()) == 1), "one struct per row"
    rows = column.flatten()
    return {f"{kind.name}.{field.name}": rows.field(kind.name).field(field.name).to_numpy(zero_copy_only=False)
            for kind in rows.type for field in kind.type}


def _blueprint_chunks(path):
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    return [c.to_record_batch() for c in reader.stream(store=store).to_chunks()]


def _component(batches, name) -> list:
    """Every instance of component ``name`` in the record batches, row after row."""
    return [value for rb in batches if name in rb.schema.names for row in rb.column(name).to_pylist() for value in row]


# --- What the file holds ----------------------------------------------------------------------
def test_series_equal_the_run(result, saved):
    series = _series(saved)
    for name in CHANNEL_UNITS:
        np.testing.assert_array_equal(series[f"engine.{name}"], result.engine.channels[name], err_msg=name)
        np.testing.assert_array_equal(series[f"reference.{name}"], result.reference[name], err_msg=name)
        np.testing.assert_array_equal(series[f"error.{name}"], result.engine.channels[name] - result.reference[name])
    np.testing.assert_array_equal(series["input.road"], result.road)
    np.testing.assert_array_equal(series["input.contact_force"], result.engine.contact_force)
    assert set(series) == set(recording.series_columns(result))


def test_series_on_both_timelines(result, saved):
    rb = _chunk(saved, recording.SERIES)
    ns = rb.column(recording.TIME).cast(pa.int64()).to_numpy()
    np.testing.assert_array_equal(ns, np.round(result.t * 1e9).astype(np.int64))  # whole ns, not truncated
    np.testing.assert_array_equal(rb.column(recording.STEP).to_numpy(), np.arange(result.t.size))


def test_only_simulation_timelines(saved):
    # No log_time or log_tick anywhere: they would differ between two writes of one run.
    timelines = {name for chunk in _chunks(saved) for name in chunk.timeline_names}
    assert timelines == {recording.TIME, recording.STEP}


def test_scene_moves_with_the_engine(result, saved):
    rows = recording.scene_rows(result)
    rb = _chunk(saved, recording.BODY)
    np.testing.assert_array_equal(rb.column(recording.STEP).to_numpy(), rows)
    z = np.array([v[0][2] for v in rb.column("Transform3D:translation").to_pylist()])
    body_z = model.layout(result.vehicle, result.params).body_z  # the body box centre at rest, from the MJCF
    expected = (body_z + result.engine.channels["body_disp"][rows]).astype(np.float32)
    np.testing.assert_array_equal(z, expected)  # float32 in the file
    car = _chunk(saved, recording.CAR)
    x = np.array([v[0][0] for v in car.column("Transform3D:translation").to_pylist()])
    np.testing.assert_array_equal(x, result.engine.carriage_x[rows].astype(np.float32))


def test_airborne_marked_where_the_tyre_leaves(tmp_path):
    run = _run(**LIFT_OFF)
    assert run.comparison.contact.lift_off, "the scenario must lift off for this test to mean anything"
    path = recording.save(run, tmp_path / "air.rrd")
    rb = _chunk(path, recording.AIRBORNE)
    steps = rb.column(recording.STEP).to_numpy()
    labels = rb.column("Points3D:labels").to_pylist()
    touching = run.engine.in_contact
    changes = np.concatenate([[0], np.flatnonzero(touching[1:] != touching[:-1]) + 1])
    np.testing.assert_array_equal(steps, changes)
    assert labels == [[] if touching[k] else [recording.AIRBORNE_LABEL] for k in changes]
    # The force arrow is there exactly while the tyre touches.
    contact = _chunk(path, recording.CONTACT)
    shown = np.array([len(v) for v in contact.column("Arrows3D:vectors").to_pylist()])
    np.testing.assert_array_equal(shown, touching[contact.column(recording.STEP).to_numpy()].astype(int))


def test_report_and_blueprint(result, saved):
    (text,) = _component([_chunk(saved, recording.REPORT, static=True)], "TextDocument:text")
    assert f"verdict **{result.verdict}**" in text and result.provenance["model_sha256"] in text
    assert all(finding in text for finding in result.comparison.findings)

    batches = _blueprint_chunks(saved)
    views = {name: kind for rb in batches if "ViewBlueprint:display_name" in rb.schema.names
             for name, kind in zip(_component([rb], "ViewBlueprint:display_name"),
                                   _component([rb], "ViewBlueprint:class_identifier"))}
    assert views.pop("quarter car") == "3D"
    assert views.pop("report") == "TextDocument"
    expected = {f"{n} [{u}]" for n, u in CHANNEL_UNITS.items()} | {f"error {n} [{u}]" for n, u in CHANNEL_UNITS.items()}
    expected |= {"road input, tread [m]", "tyre load [N]"}
    assert views == dict.fromkeys(expected, "TimeSeries")
    # Every plotted line reads a field that the series column has.
    mappings = _component(batches, "VisualizerInstruction:component_map")
    fields = set(_series(saved))
    assert len(mappings) == 2 * len(CHANNEL_UNITS) + 4 + len(CHANNEL_UNITS)
    assert {m["selector"].lstrip(".") for m in mappings} <= fields


def test_rerun_verifies_the_file(saved):
    out = _rerun("rrd", "verify", str(saved))
    assert out.returncode == 0, out.stderr


def _nearest_plain(profile, px, pz):
    """Reference for the contact point: the nearest point over every segment, one by one."""
    best = None
    for x0, z0, x1, z1 in zip(profile.x[:-1], profile.z[:-1], profile.x[1:], profile.z[1:]):
        d = np.array([x1 - x0, z1 - z0])
        s = 0.0 if not d.any() else np.clip(np.dot([px - x0, pz - z0], d) / np.dot(d, d), 0.0, 1.0)
        q = np.array([x0, z0]) + s * d
        if best is None or np.hypot(*(q - [px, pz])) < np.hypot(*(best - [px, pz])):
            best = q
    return best


@pytest.mark.parametrize("profile", [terrain.pothole(x_min=-3, x_max=6),
                                     terrain.bump(segment=0.01, x_min=-3, x_max=6)], ids=["pothole", "bump"])
def test_contact_point_is_the_nearest_on_the_road(profile):
    radius = 0.31
    x = np.linspace(-1.0, 4.5, 67)  # edges, ramps and the bump in between, in ~8 cm steps
    z = terrain.wheel_centre_height(profile, x, radius)  # tread centres resting on the road
    px, pz = recording._nearest_on_profile(profile, x, z, radius)
    plain = np.array([_nearest_plain(profile, a, b) for a, b in zip(x, z)])
    np.testing.assert_allclose(px, plain[:, 0], atol=1e-12)
    np.testing.assert_allclose(pz, plain[:, 1], atol=1e-12)
    np.testing.assert_allclose(np.hypot(px - x, pz - z), radius, rtol=1e-9)  # on the tyre's surface


# --- Determinism and atomic writes ------------------------------------------------------------
def test_identical_runs_give_equal_recordings(result, saved, tmp_path):
    again = recording.save(_run(**SHORT), tmp_path / "again.rrd")
    out = _rerun("rrd", "compare", str(saved), str(again))
    assert out.returncode == 0, out.stderr
    # ...and compare does tell different runs apart.
    other = recording.save(_run(duration=2.5), tmp_path / "other.rrd")
    assert _rerun("rrd", "compare", str(saved), str(other)).returncode != 0


def test_recording_id_from_content(result):
    assert recording.recording_id(result) == recording.recording_id(_run(**SHORT))
    assert recording.recording_id(result) != recording.recording_id(_run(duration=2.5))


def test_failed_write_leaves_no_file(result, tmp_path, monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(recording, "_log_series", broken)  # fails after the scene is written
    path = tmp_path / "run.rrd"
    with pytest.raises(RuntimeError, match="disk on fire"):
        recording.save(result, path)
    assert list(tmp_path.iterdir()) == []  # nothing at path, no temporary left behind

    path.write_text("previous")
    with pytest.raises(RuntimeError):
        recording.save(result, path)
    assert path.read_text() == "previous"  # replaced only on success
    assert list(tmp_path.iterdir()) == [path]


def test_unwritable_folder_is_a_qc_error(result, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(QcError, match="cannot write recording"):
        recording.save(result, blocker / "run.rrd")


# --- Viewer and replay ------------------------------------------------------------------------
def test_no_display_reason():
    assert recording.no_display_reason({}, "linux")
    assert recording.no_display_reason({"DISPLAY": ":0"}, "linux") is None
    assert recording.no_display_reason({"WAYLAND_DISPLAY": "wayland-0"}, "linux") is None
    assert recording.no_display_reason({}, "darwin") is None


def test_spawn_streams_what_save_writes(result, saved, tmp_path, monkeypatch):
    # A stand-in viewer: the stream goes to a file instead of a spawned process.
    streamed = tmp_path / "streamed.rrd"
    monkeypatch.setattr(recording, "no_display_reason", lambda: None)
    monkeypatch.setattr(recording.rr, "spawn", lambda **kwargs: kwargs["recording"].save(streamed))
    recording.spawn(result)
    assert _series(streamed).keys() == _series(saved).keys()
    for key, values in _series(saved).items():
        np.testing.assert_array_equal(_series(streamed)[key], values, err_msg=key)
    assert len(RrdReader(streamed).blueprints()) == 1


def test_spawn_without_display_is_a_qc_error(result, monkeypatch):
    monkeypatch.setattr(recording, "no_display_reason", lambda: "no display (test)")
    with pytest.raises(QcError, match="--rrd PATH"):
        recording.spawn(result)


def _no_viewer(*args, **kwargs):
    raise AssertionError("no viewer may start")


def test_replay_missing_file(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(subprocess, "call", _no_viewer)
    assert cli.main(["replay", str(tmp_path / "nope.rrd")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no such file" in err


def test_replay_not_a_recording(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(subprocess, "call", _no_viewer)
    bad = tmp_path / "notes.rrd"
    bad.write_text("not a recording\n")
    assert cli.main(["replay", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a readable Rerun recording" in err


def test_replay_without_display_prints_the_command(saved, capsys, monkeypatch):
    monkeypatch.setattr(subprocess, "call", _no_viewer)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    assert cli.main(["replay", str(saved)]) == 1
    captured = capsys.readouterr()
    assert captured.out == ""
    assert captured.err.count("\n") == 1 and "no display" in captured.err
    assert captured.err.rstrip().endswith(f"rerun {saved}")


def test_replay_opens_the_viewer(saved, monkeypatch):
    calls = []
    monkeypatch.setattr(subprocess, "call", lambda cmd: calls.append(cmd) or 0)
    monkeypatch.setenv("DISPLAY", ":0")
    assert cli.main(["replay", str(saved)]) == 0
    assert calls == [[sys.executable, "-m", "rerun", str(saved)]]


def test_replay_help(capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(["replay", "--help"])
    assert exit_.value.code == 0
    assert "PATH" in capsys.readouterr().out


def test_default_path(result):
    now = time.mktime((2026, 12, 12, 14, 5, 1, 0, 0, -1))
    assert str(recording.default_path(result, now=now)) == "out/recordings/ev_pothole_20261212-140501.rrd"


# --- Size (the budget: a 10 s pothole at 1 kHz below 5 MB; the time it takes is
# measured by benchmarks/bench_engine.py, not here: timings on a shared machine are noise).
def test_ten_second_pothole_is_below_5_mb(tmp_path):
    run = _run(duration=10.0)
    path = recording.save(run, tmp_path / "ten.rrd")
    assert run.t.size == 10_001
    assert path.stat().st_size < 5e6

