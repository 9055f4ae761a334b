"""Sweep inputs a user can get wrong or make large (issue 15): road files in a spec (paths
relative to the spec, their hash in every row), a FIFO as the spec, over-long folder names,
--workers 0 and an unreachable scheduler (refused before anything is written, within 5 s),
and a spec of 10^6 runs (checked with progress shown, and every run_id as the hash of its
canonical configuration says)."""

import hashlib
import json
import os
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

import qc_mujoco as qc
from qc_mujoco.cli import main
from qc_mujoco.errors import QcError
from qc_mujoco.pipeline import cluster
from qc_mujoco.analyses.sweep import driver, points, rows, settings
from qc_mujoco.analyses.sweep.spec import load_spec, parse_spec

REPO = Path(qc.__file__).resolve().parents[1]  # the code under test: subprocesses run it
# A 5 cm deep, 0.5 m long sharp pothole at 1 m, on 20 m of road (as the README's road file).
ROAD_CSV = "distance [m],height [m]\n0,0\n1,0\n1,-0.05\n1.5,-0.05\n1.5,0\n20,0\n"
ROAD_SPEC = 'scenario = "road"\n[grid]\nspeed = [1.0, 2.0]\n[fixed]\nroad = "roads/pothole.csv"\nduration = 2.0\n'


def _one_line_error(capsys, status, match):
    err = capsys.readouterr().err
    assert status == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert re.search(match, lines[0]), lines[0]
    return lines[0]


# --- road files -----------------------------------------------------------------------

def _road_spec(tmp_path, text=ROAD_SPEC):
    folder = tmp_path / "specs"
    (folder / "roads").mkdir(parents=True)
    road = folder / "roads" / "pothole.csv"
    road.write_text(ROAD_CSV)
    spec_path = folder / "spec.toml"
    spec_path.write_text(text)
    return spec_path, road


def test_a_road_file_in_fixed_is_relative_to_the_spec_and_hashed(tmp_path, monkeypatch):
    spec_path, road = _road_spec(tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # not the spec's folder: the path is the spec's, not the working folder's
    spec = load_spec(os.path.relpath(spec_path))
    configs = points.expand(spec)
    assert len(configs) == 2
    digest = hashlib.sha256(road.read_bytes()).hexdigest()  # independent of the testbed's reader
    for c in configs:
        assert dict(c.options)["road"] == str(road.resolve())
        assert c.road_sha256 == digest
        assert dict(c.axes)["road"] == "roads/pothole.csv"  # the row shows it as the spec gives it
        row = rows.RunRecord(c.run_id, c.index, "ok").to_row(c)
        assert row["prov_road_sha256"] == digest


def test_a_road_sweep_row_equals_the_single_run(tmp_path, monkeypatch):
    spec_path, road = _road_spec(tmp_path)
    (config,) = points.expand(load_spec(spec_path))[:1]
    (record,) = driver.run_chunk((config,))  # what a worker does with a task
    assert record.status == "ok", record.error
    single = qc.run("ev", "road", road=str(road), speed=1.0, duration=2.0)
    assert record.verdict == single.verdict
    assert single.comparison.channels["body_disp"].nrmse > 0  # the wheel drove over the pothole
    # Exactly equal: the same model, inputs and deterministic arithmetic (as for potholes).
    assert record.metrics["body_disp_nrmse"] == single.comparison.channels["body_disp"].nrmse


def test_road_files_in_a_grid_with_road_offset(tmp_path):
    spec_path, road = _road_spec(tmp_path, 'scenario = "road"\n[grid]\nroad = ["roads/pothole.csv", "roads/b.csv"]\n'
                                           '[fixed]\nroad_offset = 0.0\nspeed = 1.0\nduration = 1.0\n')
    other = road.with_name("b.csv")
    other.write_text(ROAD_CSV.replace("-0.05", "-0.04"))
    spec = load_spec(spec_path)
    try:
        configs = points.expand(spec)
    except QcError as exc:
        # A CSV has no lateral offset: the road reader may refuse road_offset for it, in one
        # line naming it; the spec's own parsing took both names.
        assert "offset" in str(exc), exc
        configs = points.expand(parse_spec(spec.source.replace("road_offset = 0.0\n", ""), base=spec.base))
    assert [c.road_sha256 for c in configs] == [hashlib.sha256(p.read_bytes()).hexdigest() for p in (road, other)]
    assert configs[0].run_id != configs[1].run_id


def test_the_same_road_under_two_names_is_one_run(tmp_path):
    spec_path, road = _road_spec(tmp_path, 'scenario = "road"\n[grid]\nroad = ["roads/pothole.csv", '
                                           '"roads/../roads/pothole.csv"]\n[fixed]\nspeed = 1.0\nduration = 1.0\n')
    with pytest.raises(QcError, match="have the same configuration"):
        points.expand(load_spec(spec_path))


def test_a_road_file_changed_after_the_check_fails_its_run(tmp_path):
    spec_path, road = _road_spec(tmp_path)
    config = points.expand(load_spec(spec_path))[0]
    road.write_text(ROAD_CSV.replace("-0.05", "-0.04"))
    (record,) = driver.run_chunk((config,))
    assert record.status == "failed" and "changed since the sweep checked it" in record.error


@pytest.mark.parametrize("text, match", [
    ('scenario = "road"\n[fixed]\nroad = 3.0\n', r"fixed\.road: expected a file name"),
    ('scenario = "road"\n[fixed]\nroad = ""\n', r"fixed\.road: empty file name"),
    ('scenario = "road"\n[fixed]\nroad = "nope.csv"\n', r"road file .*nope\.csv.*no such file"),
    ('scenario = "road"\n[random]\nsamples = 2\n[random.ranges]\nroad = [0.0, 1.0]\n',
     r"random\.ranges\.road: ranges apply to real-valued names only"),
])
def test_bad_road_entries_are_one_line(tmp_path, text, match):
    path = tmp_path / "spec.toml"
    path.write_text(text)
    with pytest.raises(QcError, match=match):
        points.expand(load_spec(path))


def test_a_spring_too_stiff_for_the_step_is_refused_when_the_spec_is_checked(tmp_path):
    """k_tyre = 1e300 N/m: its natural period is ~1e-150 s, no timestep can integrate it, and
    the spec is refused at once naming the run (qc_mujoco.sim.stiffness), not in a worker after
    MuJoCo diverges. The preset's tyre beside it is accepted."""
    path = tmp_path / "spec.toml"
    path.write_text('scenario = "pothole"\n[grid]\nk_tyre = [125000.0, 1e300]\n[fixed]\nduration = 1.0\n')
    start = time.monotonic()
    with pytest.raises(QcError, match=r"run 1 .*k_tyre = 1e\+300 N/m.*natural period"):
        points.expand(load_spec(path))
    assert time.monotonic() - start < 60  # a hang guard: the old code let every such run diverge


# --- run_ids: the bulk check hashes what the configuration is ---------------------------

def _canonical_id(config, scenario, params, extras=()):
    """The run_id from its definition (points.RunConfig): SHA-256 of the canonical JSON."""
    canonical = {"scenario": scenario.name, "kind": scenario.kind, "duration": scenario.duration,
                 "tolerance": scenario.tolerance, "options": scenario.options,
                 "representation": scenario.representation, "vehicle": config.vehicle, "params": params.to_dict(),
                 "engine": settings.canonical(config.engine, scenario)}
    if extras:
        canonical["extras"] = list(extras)
    return hashlib.sha256(json.dumps(canonical, sort_keys=True, default=str).encode()).hexdigest()[:16]


@pytest.mark.parametrize("text", [
    'scenario = "pothole"\n[grid]\nvehicle = ["ice", "ev"]\nspeed = [2.0, 5.0]\nm_wheel = [40.0, 60.0]\n'
    '[fixed]\nduration = 2.0\n',
    'scenario = "iso_road"\nextras = ["ride"]\n[grid]\nseed = [1, 2]\nintegrator = ["RK4", "implicitfast"]\n'
    '[fixed]\nduration = 1.0\nsolref = [0.0005, 1.0]\n[random]\nsamples = 3\n[random.ranges]\nk_susp = [3e4, 5e4]\n',
])
def test_run_ids_are_the_hash_of_the_canonical_configuration(text):
    spec = parse_spec(text)
    configs = points.expand(spec)
    assert len({c.run_id for c in configs}) == len(configs) == spec.size
    for c in configs:
        params, scenario = points.resolve(c)
        assert c.run_id == _canonical_id(c, scenario, params, spec.extras)


# --- files that are not files, names that are too long ---------------------------------

def test_a_fifo_as_the_spec_is_refused_not_waited_on(tmp_path):
    fifo = tmp_path / "spec.toml"
    os.mkfifo(fifo)
    code = ("import sys; from qc_mujoco.cli import main; "
            f"sys.exit(main(['sweep', {str(fifo)!r}, '--out', {str(tmp_path / 'out')!r}]))")
    try:
        # Hang guard: on a FIFO with no writer, reading it would block forever.
        out = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("the sweep waited on the FIFO")
    assert out.returncode == 2, out.stderr
    assert out.stderr.strip().splitlines() == [
        f"qc-mujoco sweep: error: cannot read the sweep spec {str(fifo)!r}: it is a FIFO; give a regular file"]
    assert not (tmp_path / "out").exists()


def test_long_names_are_one_line(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "pothole"\n[fixed]\nduration = 0.5\n')
    long = str(tmp_path / ("x" * 300))
    _one_line_error(capsys, main(["sweep", str(spec), "--out", long]), r"--out .*: the name is too long")
    _one_line_error(capsys, main(["sweep", "report", long]), r"sweep report .*: the name is too long")
    _one_line_error(capsys, main(["sweep", str(spec), "--out", str(tmp_path / ("y" * 300) / "sub")]),
                    r"the name is too long")
    _one_line_error(capsys, main(["study", "settings", "--quick", "--out", long]), r"--out .*: the name is too long")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["spec.toml"]


# --- the cluster: refused before the folder is written ---------------------------------

def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # nothing listens here once closed


def test_workers_zero_is_refused_before_the_folder_is_written(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "pothole"\n[fixed]\nduration = 0.5\n')
    out = tmp_path / "out"
    _one_line_error(capsys, main(["sweep", str(spec), "--out", str(out), "--workers", "0"]),
                    r"--workers must be at least 1, got 0")
    _one_line_error(capsys, main(["sweep", str(spec), "--out", str(out), "--workers", "-3"]),
                    r"--workers must be at least 1, got -3")
    assert not out.exists()


def test_an_unreachable_scheduler_is_refused_within_5_s_before_the_folder_is_written(tmp_path, capsys):
    spec = tmp_path / "spec.toml"
    spec.write_text('scenario = "pothole"\n[fixed]\nduration = 0.5\n')
    out = tmp_path / "out"
    address = f"tcp://127.0.0.1:{_closed_port()}"
    _one_line_error(capsys, main(["sweep", str(spec), "--out", str(out), "--scheduler", address]),
                    rf"cannot reach the Dask scheduler at {address}: ")
    assert not out.exists()
    # The bound on the connection itself (Dask is imported by now): nothing listens,
    # so the answer is immediate; 5 s is the hang guard.
    start = time.monotonic()
    with pytest.raises(QcError, match=rf"^cannot reach the Dask scheduler at {address}: "):
        with cluster.connect(address):
            pass
    assert time.monotonic() - start < 5.0


def test_probe_refuses_a_malformed_address():
    with pytest.raises(QcError, match="expected tcp://HOST:PORT"):
        cluster.probe("tcp://127.0.0.1")


# --- a spec of 10^6 runs -----------------------------------------------------------------

MILLION = ('scenario = "pothole"\n[grid]\nspeed = [{s}]\nm_wheel = [{m}]\nk_susp = [{k}]\n[fixed]\nduration = 0.5\n'
           .format(s=", ".join(f"{1.0 + 0.05 * i:.2f}" for i in range(100)),
                   m=", ".join(f"{40.0 + 0.2 * i:.1f}" for i in range(100)),
                   k=", ".join(f"{30000.0 + 100.0 * i:.1f}" for i in range(100))))


def test_a_spec_of_a_million_runs_shows_its_progress(tmp_path):
    assert parse_spec(MILLION).size == 10 ** 6  # at the limit (spec.MAX_RUNS): accepted, so checked
    spec = tmp_path / "million.toml"
    spec.write_text(MILLION)
    code = ("import sys; from qc_mujoco.cli import main; "
            f"sys.exit(main(['sweep', {str(spec)!r}, '--out', {str(tmp_path / 'out')!r}]))")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=REPO, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    seen = bytearray()

    def read():
        while chunk := proc.stderr.read1(4096):
            seen.extend(chunk)

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    counted = re.compile(rb"checking the spec's runs:\s+\d+%.*?\s([1-9]\d*)/1000000")
    deadline = time.monotonic() + 180  # hang guard: the bar shows runs checked within seconds
    try:
        while time.monotonic() < deadline and proc.poll() is None and not counted.search(bytes(seen)):
            time.sleep(0.2)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=60)
        reader.join(timeout=10)
    assert counted.search(bytes(seen)), bytes(seen)[-2000:]
