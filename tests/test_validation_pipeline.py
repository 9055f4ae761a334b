"""``validate`` on the task executor: a second run is all cache hits and prints the same
report; a run interrupted by SIGINT resumes, computing only the tasks it had not finished."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from qc_mujoco.analyses import validation
from qc_mujoco.cli.validate import execute
from qc_mujoco.pipeline import cache
from qc_mujoco.pipeline.executor import run_tasks

ROOT = Path(__file__).resolve().parent.parent
# The tiny matrix of tests/tiny_matrix.py; the interrupted run below imports it in a subprocess.
from tiny_matrix import TINY  # noqa: E402
TINY_SOURCE = "from tiny_matrix import TINY\n"
TESTS = Path(__file__).resolve().parent


def _entries(folder: Path) -> dict:
    """Entry name -> inode (a rewritten entry is a new file: atomic rename)."""
    return {p.name: p.stat().st_ino for p in folder.glob("run-*.npz")}


def _without_timing(text: str) -> dict:
    data = json.loads(text)
    data.pop("timing_s")
    return data


def test_a_second_validate_is_all_cache_hits_and_prints_the_same_report(tmp_path, capsys):
    folder = tmp_path / "cache"
    assert execute(TINY, tmp_path / "r1", as_json=True, progress=False, cache=folder) == 0
    first, before = capsys.readouterr().out, _entries(folder)
    assert execute(TINY, tmp_path / "r2", as_json=True, progress=False, cache=folder) == 0
    second = capsys.readouterr().out
    assert _entries(folder) == before  # nothing written again: every task and figure read back
    pngs = sorted(p.name for p in (tmp_path / "r1").glob("*.png"))
    assert len(pngs) == 7 and pngs == sorted(p.name for p in (tmp_path / "r2").glob("*.png"))
    for name in pngs:  # the figures kept in the cache: the same bytes
        assert (tmp_path / "r1" / name).read_bytes() == (tmp_path / "r2" / name).read_bytes(), name
    a, b = _without_timing(first), _without_timing(second)
    assert a.pop("report") != b.pop("report") and a == b
    # The report's words and the figures' data: the same but for the wall time in line 3.
    md1, md2 = ((tmp_path / r / "report.md").read_text().splitlines() for r in ("r1", "r2"))
    assert [line for line in md1 if " MuJoCo runs in " not in line] == \
        [line for line in md2 if " MuJoCo runs in " not in line]
    d1, d2 = (json.loads((tmp_path / r / "data.json").read_text()) for r in ("r1", "r2"))
    for d in (d1, d2):
        for k in ("timing_s", "report"):
            d["summary"].pop(k, None)
    assert d1 == d2
    outcome = run_tasks(validation.matrix.tasks(TINY), cache=folder, progress=False)
    assert (outcome.hits, outcome.computed) == (len(before) - len(pngs), 0)  # a task's entry or a figure's


def test_a_report_from_the_cache_copies_its_figures_without_importing_matplotlib(tmp_path):
    cache.source_sha256.cache_clear()  # keys of the code as the subprocesses read it (a checkout being edited)
    folder = tmp_path / "cache"
    code = TINY_SOURCE + ("import sys\nfrom qc_mujoco.cli.validate import execute\n"
                          "out = sys.argv[1]\nexecute(TINY, out, progress=False, workers=1, cache=sys.argv[2])\n"
                          "print('matplotlib' in sys.modules)\n")
    code_root = Path(cache.__file__).resolve().parents[2]  # the checkout whose qc_mujoco is under test
    env = {**os.environ, "PYTHONPATH": os.pathsep.join((str(code_root), str(TESTS)))}
    seen = [subprocess.run([sys.executable, "-c", code, str(tmp_path / r), str(folder)], cwd=code_root, env=env,
                           capture_output=True, text=True, check=True).stdout.splitlines()[-1] for r in ("r1", "r2")]
    assert seen == ["True", "False"]  # drawn the first time; the second, every figure from the cache
    for png in (tmp_path / "r1").glob("*.png"):
        assert png.read_bytes() == (tmp_path / "r2" / png.name).read_bytes(), png.name


def test_an_interrupted_validate_resumes_with_only_the_unfinished_tasks(tmp_path):
    cache.source_sha256.cache_clear()  # keys of the code as the subprocess reads it (a checkout being edited)
    folder, tasks = tmp_path / "cache", validation.matrix.tasks(TINY)
    code = TINY_SOURCE + (f"from qc_mujoco.cli.validate import execute\n"
                          f"execute(TINY, {str(tmp_path / 'r')!r}, progress=False, workers=1, cache={str(folder)!r})\n")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE,
                            env={**os.environ, "PYTHONPATH": os.pathsep.join((str(ROOT), str(TESTS)))})
    try:
        while proc.poll() is None and len(_entries(folder) if folder.exists() else {}) < 3:
            time.sleep(0.05)
        assert proc.poll() is None, "the run ended before it could be interrupted"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode != 0 and b"KeyboardInterrupt" in err
    kept = _entries(folder)
    assert 3 <= len(kept) < len(tasks)
    assert not (tmp_path / "r").exists()  # no half-written report
    outcome = run_tasks(tasks, cache=folder, progress=False, workers=1)
    assert (outcome.hits, outcome.computed) == (len(kept), len(tasks) - len(kept))
    after = _entries(folder)
    assert len(after) == len(tasks) and all(after[name] == ino for name, ino in kept.items())
    assert {t.key for t in tasks} == {name[4:-4] for name in after}



def test_validate_on_an_external_scheduler_and_worker_gives_the_same_report(tmp_path, capsys):
    # Issue 16: `validate --scheduler tcp://...` on a `dask scheduler` + `dask worker` started
    # here on 127.0.0.1 gives the report the in-process run gives (timing and path aside).
    from dask_services import external_scheduler

    assert execute(TINY, tmp_path / "here", as_json=True, progress=False, workers=1) == 0
    here = capsys.readouterr().out
    code_root = Path(cache.__file__).resolve().parents[2]  # the checkout under test, for the worker
    with external_scheduler(code_root) as address:
        assert execute(TINY, tmp_path / "there", as_json=True, progress=False, scheduler=address) == 0
        there = capsys.readouterr().out
    a, b = _without_timing(here), _without_timing(there)
    assert a.pop("report") != b.pop("report") and a == b
