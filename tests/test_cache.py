"""The run cache through qc.run: a cached result is the computed one, byte for byte in
``--json`` but for ``timing``; the key changes with whatever changes a result and with
nothing else; caching is off unless asked for."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest

import qc_mujoco as qc
from qc_mujoco.sim import engine
from qc_mujoco import recording
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.fileio import summary
from qc_mujoco.pipeline import cache

# 1 s at 10 m/s: the wheel flies off the pothole's far edge at 0.51 s (README), so the
# entry holds flights; 1 s keeps the run to about a second.
FLYING = dict(speed=10.0, duration=1.0)


@pytest.fixture
def no_simulation(monkeypatch):
    monkeypatch.setattr(engine, "run_batch", lambda *a, **k: pytest.fail("simulated although the run was cached"))


def _json(result) -> dict:
    return json.loads(json.dumps(summary.to_dict(result), sort_keys=True))


def _same(a, b, where="result"):
    """Deep equality of two results, type for type: arrays by dtype, shape and values (nan
    equal to nan), dataclasses field by field. Independent of the cache's codec."""
    assert type(a) is type(b), f"{where}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, where
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), where
    elif dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            if f.name != "cached":
                _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, dict):
        assert list(a) == list(b), where
        for k in a:
            _same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and a != a:
        assert b != b, where
    else:
        assert a == b, f"{where}: {a!r} vs {b!r}"


@pytest.fixture(scope="module")
def computed_and_cached(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cache")
    computed = qc.run("ev", "pothole", cache=folder, **FLYING)
    cached = qc.run("ev", "pothole", cache=folder, **FLYING)
    return computed, cached, folder


def test_a_cached_result_is_the_computed_one(computed_and_cached):
    computed, cached, _ = computed_and_cached
    assert (computed.cached, cached.cached) == (False, True)
    assert computed.comparison.flights.reference_flights, "the run should hold flights"
    _same(computed, cached)


def test_json_is_identical_but_for_timing_which_says_cached(computed_and_cached):
    computed, cached, _ = computed_and_cached
    a, b = _json(computed), _json(cached)
    ta, tb = a.pop("timing"), b.pop("timing")
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert ta["cached"] is False and tb["cached"] is True
    assert tb["engine_wall_time_s"] == ta["engine_wall_time_s"]  # the original run's engine time


def test_summary_text_and_recording_from_a_cached_result(computed_and_cached, tmp_path):
    computed, cached, _ = computed_and_cached
    assert summary.format_run(cached) == summary.format_run(computed)
    path = recording.save(cached, tmp_path / "cached.rrd")
    assert path.stat().st_size > 0


def test_a_hit_does_not_simulate(computed_and_cached, no_simulation):
    _, _, folder = computed_and_cached
    assert qc.run("ev", "pothole", cache=folder, **FLYING).cached


def test_a_kinematic_run_keeps_its_reference_the_linear_response(tmp_path):
    # For kinematic runs the reference *is* the linear model's response (one object).
    first = qc.run("ice", "road_step", duration=0.2, cache=tmp_path)
    again = qc.run("ice", "road_step", duration=0.2, cache=tmp_path)
    assert again.cached and again.reference is again.linear
    _same(first, again)


def _key(vehicle="ev", scenario="pothole", *, params=None, integrator=None, timestep=None, **options):
    sc = scenarios.make(scenario, duration=options.pop("duration", 1.0), **options)
    resolved = runner.resolve_params(vehicle, params)
    prepared = runner.prepare(vehicle, sc, params=resolved, integrator=integrator, timestep=timestep)
    return cache.run_key(vehicle, sc, prepared)


CHANGES = {
    "param": dict(params={"m_wheel": 80.001}),
    "timestep": dict(timestep=2e-4),
    "integrator": dict(integrator="RK4"),  # the pothole's default is Euler
    "scenario option": dict(depth=0.0999),
    "tolerance": dict(tolerance=0.0201),
    "duration": dict(duration=1.001),
    "vehicle": dict(vehicle="ice"),
    "scenario": dict(scenario="bump"),
}


def test_the_same_run_has_the_same_key_and_each_change_another():
    base = _key()
    assert base == _key() and len(base) == 64
    keys = {name: _key(**change) for name, change in CHANGES.items()}
    assert base not in keys.values()
    assert len(set(keys.values())) == len(keys)


def test_threads_are_not_part_of_the_key(tmp_path):
    qc.run("ice", "road_step", duration=0.2, cache=tmp_path, threads=1)
    assert qc.run("ice", "road_step", duration=0.2, cache=tmp_path, threads=2).cached


def test_the_key_is_the_same_in_a_fresh_process():
    code = ("from qc_mujoco.pipeline import runner\nfrom qc_mujoco.scenario import scenarios\nfrom qc_mujoco.pipeline import cache\n"
            "sc = scenarios.make('pothole', duration=1.0)\n"
            "print(cache.run_key('ev', sc, runner.prepare('ev', sc)))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120)
    assert out.stdout.strip() == _key()


def test_caching_is_off_unless_asked_for(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert not qc.run("ice", "road_step", duration=0.2).cached
    assert list(tmp_path.iterdir()) == []
    qc.run("ice", "road_step", duration=0.2, cache=True)  # the user's cache folder
    assert cache.default_folder() == tmp_path / "qc-mujoco"
    assert len(list((tmp_path / "qc-mujoco").glob("run-*.npz"))) == 1
    assert qc.run("ice", "road_step", duration=0.2, cache=True).cached
    assert not qc.run("ice", "road_step", duration=0.2, cache=False).cached


def test_bad_cache_arguments_are_one_line_before_any_work(tmp_path, monkeypatch):
    monkeypatch.setattr(engine, "run_batch", lambda *a, **k: pytest.fail("simulated with a bad cache argument"))
    a_file = tmp_path / "notes.txt"
    a_file.write_text("mine\n")
    foreign = tmp_path / "photos"
    foreign.mkdir()
    (foreign / "a.jpg").write_bytes(b"\xff\xd8")
    cases = [(3, r"cache must be None or False \(no cache\), True .* or a folder path, got 3$"),
             (b"dir", r"cache must be .* got b'dir' \(bytes\)"),
             ("", r"cache folder name is empty"),
             (a_file, r"cannot use cache folder .*notes.txt': it is a file, not a folder"),
             (foreign, r"cache folder .*photos' is not a qc-mujoco cache .* give a new or empty folder")]
    for value, match in cases:
        with pytest.raises(qc.QcError, match=match) as exc:
            qc.run("ice", "road_step", duration=0.2, cache=value)
        assert "\n" not in str(exc.value)
    assert a_file.read_text() == "mine\n" and sorted(p.name for p in foreign.iterdir()) == ["a.jpg"]


def test_a_bad_run_creates_no_cache_folder(tmp_path):
    with pytest.raises(qc.QcError, match="depth must be"):
        qc.run("ev", "pothole", depth=0.5, cache=tmp_path / "new")
    assert not (tmp_path / "new").exists()
