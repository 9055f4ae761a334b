"""``qc-mujoco paper``: the command writing its report (the quick configuration), data.json's
keys, and the command's worker processes ending with it."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from qc_mujoco.analyses import paper
from qc_mujoco.cli import main
from qc_mujoco.analyses.paper.config import all_cores


# data.json's keys are an interface: readers of earlier reports rely on them.
DATA_KEYS = ["constants", "step_road_body", "step_road_wheel", "step_road_seat", "step_force_body", "step_force_wheel",
             "step_force_seat", "claims", "bode", "bode_checks", "conclusion", "iso_roads", "mass_sweep", "config",
             "wall_s"]
CLAIM_KEYS = ["claim", "change_pct_testbed", "change_holds", "ev_slower", "primary_mujoco_s", "closest_mujoco_s",
              "candidates", "primary", "closest"]
# New keys are added after the old ones: the exact reference's grading and the linear model.
ROAD_CASE_KEYS = ["vehicle", "road_class", "speed", "m_wheel", "m_body", "engine", "reference", "verdict", "max_nrmse",
                  "timestep", "start_s", "wall_s", "linear_valid", "reference_model", "verdict_reason", "linear",
                  "linear_max_nrmse", "reference_flights"]
CONCLUSION_KEYS = ["bode_peak_db", "bode_peak_hz", "bode_peak_diff_db", "harsher_bode", "a_w_ratio_ev_over_ice",
                   "harsher_iso2631", "linear_roads", "a_w_ratio_ev_over_ice_reference_linear",
                   "harsher_iso2631_reference_linear", "body_mode_hz", "paper_band_of_peak", "paper_band_of_body_mode",
                   "comfortable_paper_bands", "ev_reactions", "ev_roads_not_uncomfortable", "comfortable_iso2631",
                   "harsher_iso2631_reference", "passing_roads"]


def test_command_writes_the_report(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["paper", "--quick", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "Settling-time claims" in printed and "report:" in printed
    report = (out / "report.md").read_text()
    for claim in paper.CLAIMS:
        assert claim.response in report
    for heading in ("## Table 2 and derived constants", "## The paper's settling-time claims",
                    "## Bode plot (Figure 11)", "## The paper's conclusion", "### Ride comfort (ISO 2631-1)",
                    "### Road holding", "### Suspension working space", "## Beyond the paper: the unsprung mass swept"):
        assert heading in report
    assert "44074 N/m" in report and "1557 N s/m" in report
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == sorted(["step_road_body.png", "step_road_wheel.png", "step_road_seat.png", "step_force_body.png",
                           "step_force_wheel.png", "step_force_seat.png", "bode.png", "claims.png", "iso_roads.png",
                           "mass_sweep.png"])
    for png in pngs:
        assert (out / png).stat().st_size > 20_000, png  # a real figure, not an empty canvas
    data = json.loads((out / "data.json").read_text())
    assert list(data) == DATA_KEYS
    assert list(data["claims"][0]) == CLAIM_KEYS and list(data["iso_roads"][0]) == ROAD_CASE_KEYS
    assert list(data["mass_sweep"]) == ["cases", "reference_line"] and list(data["conclusion"]) == CONCLUSION_KEYS
    assert list(data["bode"]["mujoco_sines"]["ice"]) == ["freqs_hz", "engine_re", "engine_im"]
    assert len(data["claims"]) == len(paper.CLAIMS)
    assert {c["vehicle"] for c in data["iso_roads"]} == {"ice", "ev"}
    # Every ISO road and sweep run is graded against the exact contact reference (the runs
    # whose tyre left the road were 'nonlinear' before, which graded nothing).
    for c in data["iso_roads"] + data["mass_sweep"]["cases"]:
        assert c["verdict"] in ("pass", "fail") and c["reference_model"] == "contact", c
    assert list(data["conclusion"]["a_w_ratio_ev_over_ice"]) == ["reference", "engine", "linear"]
    assert data["conclusion"]["bode_peak_diff_db"] > 0


def test_bad_jobs_is_a_one_line_error(tmp_path, capsys):
    assert main(["paper", "--jobs", "0", "--out", str(tmp_path / "x")]) == 2
    assert "--jobs must be at least 1, got 0" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_quick_is_documented_and_jobs_default_to_every_core(capsys):
    with pytest.raises(SystemExit):
        main(["paper", "--help"])
    text = capsys.readouterr().out
    assert "--quick" in text and "--jobs N" in text
    assert paper.PaperConfig().jobs == all_cores() == max(1, os.cpu_count() or 1)
    assert paper.FULL.jobs == all_cores()


# --- worker processes end with the command ----------------------------------------------


def _children(pid: int) -> set:
    """The pids whose parent is ``pid``, from /proc (no psutil needed)."""
    out = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    stat = f.read()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.add(int(entry))
    return out


def _cmdline(pid: int) -> str:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def _alive(pid: int) -> bool:
    """Running (a zombie waiting for its reaper counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


WORKER_WAIT_S = 240  # the quick analysis reaches its road runs after ~2 s alone, longer on a loaded machine
GONE_WITHIN_S = 10  # the workers are stopped within a few seconds


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc; PR_SET_PDEATHSIG is Linux's")
# SIGTERM and SIGINT: the command unwinds (exit 130, qc_mujoco.cli's for an interrupt) and stops
# its workers; SIGKILL: nothing runs in the command, the kernel's PR_SET_PDEATHSIG ends them.
@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 130), (signal.SIGINT, 130),
                                       (signal.SIGKILL, -signal.SIGKILL)], ids=["SIGTERM", "SIGINT", "SIGKILL"])
def test_workers_end_with_the_command(tmp_path, sig, code):
    out = tmp_path / "report"
    # SIGINT as a terminal delivers it: a shell starts background jobs (`.ci/run &`) with
    # SIGINT ignored, children inherit that, and Python then installs no KeyboardInterrupt
    # handler: the command would rightly run on (seen twice in a backgrounded CI run).
    proc = subprocess.Popen([sys.executable, "-m", "qc_mujoco", "paper", "--quick", "--jobs", "2", "--out", str(out)],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + WORKER_WAIT_S
        workers = set()
        while len(workers) < 2:
            assert proc.poll() is None and time.monotonic() < deadline, "no worker processes started"
            # Forked from the command (pipeline.forked), or a Dask cluster's spawned workers.
            workers = {p for p in _children(proc.pid) if "resource_tracker" not in _cmdline(p)}
            time.sleep(0.05)
        time.sleep(1.0)  # let them start work
        family = _children(proc.pid)  # the workers and multiprocessing's resource tracker
        assert workers <= family
        assert proc.poll() is None, "the command ended before the signal: nothing to interrupt"
        proc.send_signal(sig)
        assert proc.wait(timeout=60) == code, proc.stderr.read().decode()
        deadline = time.monotonic() + GONE_WITHIN_S
        while any(_alive(p) for p in family) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert not [p for p in family if _alive(p)], [_cmdline(p) for p in family if _alive(p)]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        proc.stderr.close()
    # Nothing half-written: no report folder, no hidden temporary folder beside it.
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def _fails(x):  # module level: picklable for the workers
    if x == 1:
        raise RuntimeError("case 1 failed")
    time.sleep(30 if x == 0 else 0)  # case 0 still running when case 1 fails
    return x


def test_a_failing_case_stops_the_other_workers():
    from qc_mujoco.pipeline.executor import CLUSTER_START_S, Task, run_tasks

    start = time.monotonic()
    with pytest.raises(RuntimeError, match="case 1 failed"):
        run_tasks([Task(f"{__name__}:_fails", (x,), str(x), CLUSTER_START_S) for x in (0, 1)], workers=2,
                  cache=False, progress=False)
    # Case 0 sleeps 30 s: returning well before means its worker was stopped, not waited for
    # (the tasks run on a local Dask cluster, closed on the way out).
    assert time.monotonic() - start < 25
    import multiprocessing

    assert not multiprocessing.active_children()


# --- the one serialiser -------------------------------------------------------------------


def test_to_json_follows_field_metadata():
    import dataclasses

    import numpy as np

    from qc_mujoco.fileio.jsonable import json_field, to_json

    @dataclasses.dataclass(frozen=True)
    class Inner:
        x: float
        hidden: str = json_field(omit=True, default="")

    @dataclasses.dataclass(frozen=True)
    class Outer:
        renamed: float = json_field(key="other")
        shown: Inner = json_field(view=lambda inner: inner.x, default=None)
        items: tuple = ()
        JSON_EXTRA = ("twice",)

        @property
        def twice(self):
            return 2 * self.renamed

    value = Outer(renamed=float("nan"), shown=Inner(1.5, "no"), items=(Inner(np.float64(2.0)), np.arange(2)))
    assert to_json(value) == {"other": None, "shown": 1.5, "items": [{"x": 2.0}, [0, 1]], "twice": None}
    with pytest.raises(TypeError, match="complex arrays"):
        to_json(np.ones(2, dtype=complex))


# --- the executor: cached, and the same on a local cluster ---------------------------------


def _without_wall(value):
    if isinstance(value, dict):
        return {k: _without_wall(v) for k, v in value.items() if k != "wall_s"}
    if isinstance(value, list):
        return [_without_wall(v) for v in value]
    return value


def test_a_second_analysis_comes_from_the_cache_and_matches_the_cluster_run(tmp_path):
    from qc_mujoco.fileio.jsonable import to_json
    from qc_mujoco.analyses.paper.sections import report_data

    folder = tmp_path / "cache"
    here = paper.analyse(paper.QUICK, workers=1, cache=folder)  # in this process
    entries = {p.name: p.stat().st_ino for p in folder.glob("run-*.npz")}
    # The steps, the sines, the grid's two cars, the sweep's two masses (neither the ICE's
    # own, so neither reused from the grid), the ICE's reference line: one entry each.
    assert len(entries) == 7
    again = paper.analyse(paper.QUICK, cache=folder)
    assert {p.name: p.stat().st_ino for p in folder.glob("run-*.npz")} == entries  # nothing recomputed
    there = paper.analyse(paper.QUICK, workers=2, cache=False)  # on a 2-worker local cluster
    data = [json.dumps(_without_wall(to_json(report_data(a))), allow_nan=True) for a in (here, again, there)]
    assert data[0] == data[1] == data[2]
