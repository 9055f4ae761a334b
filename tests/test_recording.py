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

import rerun as rr

from qc_mujoco import cli, recording
from qc_mujoco.sim import model
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios, terrain
from qc_mujoco.cli import replay
import qc_mujoco.recording.stream as recording_stream
from qc_mujoco.recording import entities, scene, stream
from qc_mujoco.grading.compare import CHANNEL_UNITS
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


def _entity_series(path, entity) -> dict[str, np.ndarray]:
    """The series of the entity ``entity``, read back by its path: {name: (N,) array}, the
    names from the entity's static SeriesLines, the values from its Scalars, instance by
    instance (each row holds one value of every series)."""
    (names,) = _chunk(path, entity, static=True).column("SeriesLines:names").to_pylist()
    rb = _chunk(path, entity)
    field = rb.schema.field(entities.SCALARS)
    assert field.metadata[b"rerun:archetype"] == b"rerun.archetypes.Scalars"  # Rerun's own, not a custom struct
    column = rb.column(entities.SCALARS)
    assert column.type.value_type == pa.float64()
    assert np.all(np.diff(column.offsets.to_numpy()) == len(names)), "one value of every series per row"
    values = column.flatten().to_numpy().reshape(-1, len(names))
    return {name: values[:, k] for k, name in enumerate(names)}


def _series(path) -> dict[str, dict[str, np.ndarray]]:
    """Every series entity under plots/ read back: {entity path: {field: (N,) array}}."""
    found = sorted({c.entity_path.lstrip("/") for c in _chunks(path)
                    if c.entity_path.startswith(f"/{entities.PLOTS}/") and not c.is_static})
    return {e: _entity_series(path, e) for e in found}


def _blueprint_chunks(path):
    reader = RrdReader(path)
    (store,) = reader.blueprints()
    return [c.to_record_batch() for c in reader.stream(store=store).to_chunks()]


def _component(batches, name) -> list:
    """Every instance of component ``name`` in the record batches, row after row."""
    return [value for rb in batches if name in rb.schema.names for row in rb.column(name).to_pylist() for value in row]


# --- What the file holds ----------------------------------------------------------------------
def test_one_channel_read_back_by_entity_path(result, saved):
    # A user's query: one channel by its path, compared with the run's own arrays. The file
    # holds float64, so the values are the run's own, bit for bit.
    got = _entity_series(saved, "plots/body_disp")
    assert list(got) == ["reference", "engine", "error"]  # the reference first: the engine is drawn over it
    np.testing.assert_array_equal(got["engine"], result.engine.channels["body_disp"])
    np.testing.assert_array_equal(got["reference"], result.reference["body_disp"])
    np.testing.assert_array_equal(got["error"], result.engine.channels["body_disp"] - result.reference["body_disp"])


def test_series_equal_the_run(result, saved):
    series = _series(saved)
    for name in CHANNEL_UNITS:
        got = series[f"plots/{name}"]
        np.testing.assert_array_equal(got["engine"], result.engine.channels[name], err_msg=name)
        np.testing.assert_array_equal(got["reference"], result.reference[name], err_msg=name)
        np.testing.assert_array_equal(got["error"], result.engine.channels[name] - result.reference[name])
    np.testing.assert_array_equal(series["plots/road_input"]["road"], result.road)
    np.testing.assert_array_equal(series["plots/road_input"]["tread"], result.engine.tread_disp)
    np.testing.assert_array_equal(series["plots/tyre_load"]["engine"], result.engine.contact_force)
    np.testing.assert_array_equal(series["plots/tyre_load"]["reference"],
                                  result.params.static_tyre_load + result.reference["tyre_force"])
    expected = recording.series_columns(result)
    assert series.keys() == expected.keys()
    assert all(list(series[e]) == list(expected[e]) for e in expected)  # same series, same instance order


def test_series_on_the_simulated_time(result, saved):
    for entity in recording.series_columns(result):
        rb = _chunk(saved, entity)
        ns = rb.column(entities.TIME).cast(pa.int64()).to_numpy()
        np.testing.assert_array_equal(ns, np.round(result.t * 1e9).astype(np.int64))  # whole ns, not truncated
        assert entities.STEP not in rb.schema.names  # a row per sample: the row is the step (size budget)
    rb = _chunk(saved, entities.BODY)  # the scene, thinned, keeps both timelines
    np.testing.assert_array_equal(rb.column(entities.STEP).to_numpy(), recording.scene_rows(result))


def test_only_simulation_timelines(saved):
    # No log_time or log_tick anywhere: they would differ between two writes of one run.
    timelines = {name for chunk in _chunks(saved) for name in chunk.timeline_names}
    assert timelines == {entities.TIME, entities.STEP}


def test_scene_moves_with_the_engine(result, saved):
    rows = recording.scene_rows(result)
    rb = _chunk(saved, entities.BODY)
    np.testing.assert_array_equal(rb.column(entities.STEP).to_numpy(), rows)
    z = np.array([v[0][2] for v in rb.column("Transform3D:translation").to_pylist()])
    body_z = model.layout(result.vehicle, result.params).body_z  # the body box centre at rest, from the MJCF
    expected = (body_z + result.engine.channels["body_disp"][rows]).astype(np.float32)
    np.testing.assert_array_equal(z, expected)  # float32 in the file
    car = _chunk(saved, entities.CAR)
    x = np.array([v[0][0] for v in car.column("Transform3D:translation").to_pylist()])
    np.testing.assert_array_equal(x, result.engine.carriage_x[rows].astype(np.float32))


def test_airborne_marked_where_the_tyre_leaves(tmp_path):
    run = _run(**LIFT_OFF)
    assert run.comparison.contact.lift_off, "the scenario must lift off for this test to mean anything"
    path = recording.save(run, tmp_path / "air.rrd")
    rb = _chunk(path, entities.AIRBORNE)
    steps = rb.column(entities.STEP).to_numpy()
    labels = rb.column("Points3D:labels").to_pylist()
    # The label follows the flights as graded (the massless-tyre equivalent above the road,
    # RunResult.gap > 0), as plots/airborne does: it changes exactly where they begin and end.
    on_road = run.gap <= 0.0
    changes = np.concatenate([[0], np.flatnonzero(on_road[1:] != on_road[:-1]) + 1])
    np.testing.assert_array_equal(steps, changes)
    assert labels == [[] if on_road[k] else [entities.AIRBORNE_LABEL] for k in changes]
    assert len(changes) > 1  # the run flies
    # The force arrow is there exactly while the tread touches (its own contact force).
    touching = run.engine.in_contact
    contact = _chunk(path, entities.CONTACT)
    shown = np.array([len(v) for v in contact.column("Arrows3D:vectors").to_pylist()])
    np.testing.assert_array_equal(shown, touching[contact.column(entities.STEP).to_numpy()].astype(int))


def test_report_and_blueprint(result, saved):
    (text,) = _component([_chunk(saved, entities.REPORT, static=True)], "TextDocument:text")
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
    if getattr(result.reference, "flights", None) is not None:
        expected.add(recording_stream.AIRBORNE_TITLE)
    assert views == dict.fromkeys(expected, "TimeSeries")
    # Every plot shows the series it needs of its entity, named for the plot, the others hidden:
    # per plot one override with a name and a visibility for each series the entity has.
    overrides = [(rb.column("SeriesLines:names").to_pylist()[0], rb.column("SeriesLines:visible_series").to_pylist()[0])
                 for rb in batches if "SeriesLines:visible_series" in rb.schema.names]
    assert len(overrides) == len(views)
    counts = {len(e) for e in _series(saved).values()}
    assert all(len(names) == len(shown) and len(shown) in counts for names, shown in overrides)
    shown = sorted(tuple(n for n, v in zip(names, vis) if v) for names, vis in overrides)
    assert shown.count(("engine - reference",)) == len(CHANNEL_UNITS)
    assert shown.count(("reference", "engine")) == len(CHANNEL_UNITS) + ("airborne" in str(expected))
    assert ("road input (reference)", "tread (engine)") in shown
    assert ("static + tyre force (reference)", "contact force (engine)") in shown
    # Each plot shows one entity: the channel's.
    origins = set(_component(batches, "ViewBlueprint:space_origin"))
    assert {f"/plots/{n}" for n in CHANNEL_UNITS} <= origins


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
    px, pz = scene.nearest_on_profile(profile, x, z, radius)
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

    monkeypatch.setattr(stream, "log_series", broken)  # fails after the scene is written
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
    monkeypatch.setenv("DISPLAY", ":0")
    monkeypatch.setattr(rr, "spawn", lambda **kwargs: kwargs["recording"].save(streamed))
    recording.spawn(result)
    assert _series(streamed).keys() == _series(saved).keys()
    for key, fields in _series(saved).items():
        for field, values in fields.items():
            np.testing.assert_array_equal(_series(streamed)[key][field], values, err_msg=f"{key} {field}")
    assert len(RrdReader(streamed).blueprints()) == 1


def test_spawn_without_display_is_a_qc_error(result, monkeypatch):
    monkeypatch.setattr(sys, "platform", "linux")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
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
    assert cli.main(["replay", str(saved)]) == replay.EXIT_NO_DISPLAY == 3  # not 1, a viewer's failure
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
    out = capsys.readouterr().out
    assert "PATH" in out
    assert f"{replay.EXIT_NO_DISPLAY}   no display" in out  # the exit codes are documented


def test_default_path(result):
    now = time.mktime((2026, 12, 12, 14, 5, 1, 0, 0, -1))
    assert str(recording.default_path(result, now=now)) == "out/recordings/ev_pothole_20261212-140501.rrd"


# --- Size (the budget: at most 10 MB per 10,000 samples; the time it takes is
# measured by benchmarks/bench_engine.py, not here: timings on a shared machine are noise).
# Measured: 5.6 MB for the pothole, 6.1 for iso_road (its terrain mesh is 0.5 MB more), of
# which ~0.6 MB is the blueprint whatever the length; float64 series (see series.py).
@pytest.mark.parametrize("name, options", [("pothole", dict(duration=10.0)), ("iso_road", dict(duration=2.0))],
                         ids=["pothole_1kHz", "iso_road_5kHz"])
def test_ten_thousand_samples_are_below_10_mb(name, options, tmp_path):
    timestep = 1e-3 if name == "pothole" else 2e-4  # 10 s at 1 kHz; 2 s at 5 kHz
    run = runner.run("ev", scenarios.make(name, **options), timestep=timestep)
    path = recording.save(run, tmp_path / "ten.rrd")
    assert run.t.size == 10_001
    assert path.stat().st_size <= 10e6
