"""A sweep folder holds the user's files too (issue 15): `sweep report` never writes over a
results.csv the testbed did not write; a truncated Parquet part is skipped with one line
and its runs run again on resume; the temporaries a `kill -9` left are removed by the next
run, and nothing else is."""

import os
import subprocess
import sys

import pyarrow.dataset as pads
import pytest

from qc_mujoco.cli import main
from qc_mujoco.analyses.sweep import driver, points
from qc_mujoco.analyses.sweep.report import CSV_NAME
from qc_mujoco.analyses.sweep.rows import RunRecord
from qc_mujoco.analyses.sweep.spec import parse_spec
from qc_mujoco.analyses.sweep.store import ResultStore

SPEC = 'scenario = "pothole"\n[grid]\nvehicle = ["ice", "ev"]\nspeed = [1.0, 2.0, 3.0]\n[fixed]\nduration = 0.3\n'
USER_CSV = "my own table,keep it\n1,2\n"


def _stored_sweep(out, n_parts=2):
    """A sweep folder with made-up results (no cluster): 6 rows in ``n_parts`` parts."""
    spec = parse_spec(SPEC, origin="spec.toml")
    store = ResultStore(out)
    store.bind(spec.source)
    rows = [RunRecord(c.run_id, c.index, "ok", verdict="pass",
                      metrics={"worst_displacement_nrmse": float(c.index + 1)},
                      wall_time_s=1.0, engine_wall_time_s=1.0 / (c.index + 1)).to_row(c)
            for c in points.expand(spec)]
    k = len(rows) // n_parts
    return spec, [store.write_part(rows[i * k:(i + 1) * k]) for i in range(n_parts)]


def _err_lines(capsys):
    err = capsys.readouterr().err
    assert "Traceback" not in err, err
    return err.strip().splitlines()


# --- results.csv: the user's is never overwritten --------------------------------------

def test_report_never_overwrites_a_users_results_csv(tmp_path, capsys):
    _stored_sweep(tmp_path)
    user = tmp_path / CSV_NAME
    user.write_text(USER_CSV)
    assert main(["sweep", "report", str(tmp_path)]) == 2
    (line,) = _err_lines(capsys)
    assert line.startswith(f"qc-mujoco sweep: error: refusing to replace {user}: the testbed did not write it")
    assert user.read_text() == USER_CSV
    assert not (tmp_path / "report").exists()  # refused before the work


def test_report_replaces_its_own_csv_but_not_one_changed_since(tmp_path, capsys):
    _stored_sweep(tmp_path)
    assert main(["sweep", "report", str(tmp_path)]) == 0
    first = (tmp_path / CSV_NAME).read_text()
    assert first.count("\n") == 7  # header + 6 rows
    assert main(["sweep", "report", str(tmp_path)]) == 0  # its own file: replaced
    assert (tmp_path / CSV_NAME).read_text() == first
    capsys.readouterr()
    (tmp_path / CSV_NAME).write_text(first + "a note of mine\n")  # the user edits it
    assert main(["sweep", "report", str(tmp_path)]) == 2
    assert "refusing to replace" in _err_lines(capsys)[0]
    assert (tmp_path / CSV_NAME).read_text().endswith("a note of mine\n")


def test_a_link_named_results_csv_is_not_written_through(tmp_path, capsys):
    _stored_sweep(tmp_path)
    target = tmp_path / "elsewhere.csv"
    target.write_text(USER_CSV)
    (tmp_path / CSV_NAME).symlink_to(target)
    assert main(["sweep", "report", str(tmp_path)]) == 2
    assert "refusing to replace" in _err_lines(capsys)[0]
    assert target.read_text() == USER_CSV and (tmp_path / CSV_NAME).is_symlink()


# --- a truncated part ---------------------------------------------------------------------

def _truncate(part):
    data = part.read_bytes()
    part.write_bytes(data[: len(data) // 2])


def test_report_skips_a_truncated_part_in_one_line(tmp_path, capsys):
    _, parts = _stored_sweep(tmp_path)
    _truncate(parts[0])
    assert main(["sweep", "report", str(tmp_path)]) == 0
    lines = _err_lines(capsys)
    assert len(lines) == 1 and lines[0].startswith(f"qc-mujoco sweep: warning: skipping {parts[0]}: "
                                                   f"not a readable Parquet file")
    md = (tmp_path / "report" / "report.md").read_text()
    assert "3 of 6 runs stored: 3 ok, 0 failed." in md


@pytest.fixture(scope="module")
def client():
    distributed = pytest.importorskip("distributed")
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=1,
                            dashboard_address="127.0.0.1:0") as cl:
        yield cl


def test_resume_reruns_the_runs_of_a_truncated_part_exactly_once(tmp_path, client, capsys):
    spec = parse_spec(SPEC)
    first = driver.run_sweep(spec, tmp_path, client=client, chunk_size=2, progress=False)
    assert (first.ran, first.failed) == (6, 0)
    store = ResultStore(tmp_path)
    part = store.parts()[0]
    n_lost = pads.dataset(part).count_rows()
    _truncate(part)
    capsys.readouterr()
    again = driver.run_sweep(spec, tmp_path, client=client, chunk_size=3, progress=False)  # other chunks
    lines = _err_lines(capsys)
    assert len(lines) == 1 and f"skipping {part}: not a readable Parquet file" in lines[0]
    assert (again.ran, again.skipped) == (n_lost, 6 - n_lost)
    ids = ResultStore(tmp_path).read().column("run_id").to_pylist()
    assert sorted(ids) == sorted(c.run_id for c in points.expand(spec))  # every run exactly once
    # The damaged part is set aside under a hidden name (its runs may land in a new part of
    # the same name, the same runs): a plain pyarrow dataset reads every part.
    assert (part.parent / f".{part.name}.unreadable").is_file()
    assert pads.dataset(tmp_path / "results").count_rows() == 6


# --- temporaries left by kill -9 ----------------------------------------------------------

def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_the_next_run_removes_the_temporaries_a_kill_left_and_nothing_else(tmp_path):
    _stored_sweep(tmp_path)
    dead, alive = _dead_pid(), os.getppid()
    results = tmp_path / "results"
    stale = [results / f".part-0123456789abcdef.parquet.{dead}-0a1b2c3d.part",
             tmp_path / f".spec.toml.{dead}-deadbeef.part",
             tmp_path / f".results.csv.{dead}-00ff00ff.part"]
    kept = [results / f".part-0123456789abcdef.parquet.{alive}-0a1b2c3d.part",  # its writer may still run
            results / "notes.part", results / ".my-own.part",  # the user's, whatever the suffix
            tmp_path / f".results.csv.{dead}-nothex00.part", tmp_path / "my.parquet.part"]
    for p in stale + kept:
        p.write_text("x")
    ResultStore(tmp_path).bind(parse_spec(SPEC, origin="spec.toml").source)  # the next sweep on the folder
    assert [p for p in stale if p.exists()] == []
    assert [p for p in kept if not p.exists()] == []


def test_report_removes_the_temporaries_too(tmp_path):
    _stored_sweep(tmp_path)
    stale = tmp_path / f".results.csv.{_dead_pid()}-0a1b2c3d.part"
    stale.write_text("x")
    assert main(["sweep", "report", str(tmp_path)]) == 0
    assert not stale.exists()
