"""MuJoCo Warp on CPU (issue 18): the adapted model keeps everything but the autoreset flag; a
smoke run across the pothole's lift-off agrees with MuJoCo C within float32 tolerance; and the
default pothole runs through qc.run, ``qc-mujoco run`` and a sweep, graded like any engine.

Skips without mujoco-warp and warp-lang (pip install -e '.[warp]'). On CPU Warp is
launch-bound: its kernels compile once per process (about 63 s without ~/.cache/warp), then
each step costs 54 ms measured idle (110 ms on 2 loaded cores). So every Warp test is here, in
this process, and the runs are a few hundred steps.
"""

import json

import mujoco
import numpy as np
import pytest

import qc_mujoco as qc
from qc_mujoco import cli
from qc_mujoco.grading.compare import DISPLACEMENTS
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim import engine, engines
from qc_mujoco.sim.engines import warp as warp_engine
from qc_mujoco.analyses.sweep import driver
from qc_mujoco.analyses.sweep.spec import parse_spec
from qc_mujoco.analyses.sweep.store import ResultStore

# 0.2 s at 5 m/s, RK4 at 1 ms (200 steps), started 2.4 m on from the scenario's start (which is
# 0.5 s before the edge at every speed, so 0.02 s before it): the tyre leaves the road and lands
# within the run. Only the engines are compared: the grading's road would not match.
SCENARIO = dict(speed=5.0, duration=0.2)
AHEAD_M = 2.4
# The default pothole (Euler at 0.25 ms) for 0.05 s: 200 steps, graded on the road before the hole.
SHORT = 0.05
PROVENANCE = {"engine": "warp", "precision": "float32", "device": "cpu"}


def test_adapt_clears_only_the_autoreset_flag():
    model = runner.prepare("ev", scenarios.make("pothole", **SCENARIO)).built.model
    adapted = warp_engine.adapt(model)
    autoreset = int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    assert model.opt.disableflags & autoreset  # the original is kept
    assert adapted.opt.disableflags == model.opt.disableflags & ~autoreset
    np.testing.assert_array_equal(adapted.sensor_intprm, model.sensor_intprm)  # netforce sensor as it is


@pytest.fixture(scope="module")
def warp():
    pytest.importorskip("warp")
    pytest.importorskip("mujoco_warp")
    return engines.get("warp", "float32")


def _provenance(prov: dict) -> dict:
    return {k: prov[k] for k in PROVENANCE}


def test_warp_smoke_on_cpu_agrees_with_c_within_float32_tolerance(warp):
    prepared = runner.prepare("ev", scenarios.make("pothole", **SCENARIO), integrator="RK4", timestep=1e-3)
    run = engine.EngineRun(prepared.built, prepared.inputs, x0=prepared.x0 + AHEAD_M, speed=prepared.speed)
    c, w = engine.run_batch([run])[0], warp.run_batch([run], precision="float32")[0]
    assert c.in_contact[0] and not c.in_contact.all() and c.in_contact[-1]  # lift-off and landing
    # float32 tolerance: 7 digits of a carriage position near 1-3 m are 1e-7 m per operation,
    # accumulated over the steps and the contact's stiff landing; 1e-4 m is the float32
    # figure over the whole default pothole (9.9e-5 m on the body) and the MJX float32 bound.
    worst = max(float(np.max(np.abs(w.channels[n] - c.channels[n]))) for n in DISPLACEMENTS)
    assert worst < 1e-4
    np.testing.assert_allclose(w.carriage_x, c.carriage_x, rtol=0, atol=1e-4)
    assert np.mean(w.in_contact == c.in_contact) > 0.98  # a few steps off at lift-off and landing at most
    assert w.warnings == {}
    prov = engines.provenance("warp")
    assert prov["precision"] == "float32" and prov["device"] == warp.device() and prov["engine_version"]


def test_qc_run_warp_is_graded_with_its_provenance(warp):
    c, w = qc.run("ev", "pothole", duration=SHORT), qc.run("ev", "pothole", engine="warp", duration=SHORT)
    assert w.verdict in ("pass", "fail") and w.comparison.channels.keys() == c.comparison.channels.keys()
    assert _provenance(w.provenance) == PROVENANCE and w.provenance["engine_version"]
    # At rest on the flat road before the hole: float32's round-off only (1e-4 m, as above).
    worst = max(float(np.max(np.abs(w.engine.channels[n] - c.engine.channels[n]))) for n in DISPLACEMENTS)
    assert worst < 1e-4


def test_cli_run_warp_prints_a_verdict_and_its_provenance(warp, capsys):
    argv = ["run", "--scenario", "pothole", "--duration", str(SHORT), "--engine", "warp", "--no-recording",
            "--no-advice", "--no-cache", "--json"]
    status = cli.main(argv)
    out = json.loads(capsys.readouterr().out)
    assert out["verdict"] in ("pass", "fail") and status == (0 if out["verdict"] == "pass" else 1)
    assert _provenance(out["provenance"]) == PROVENANCE


def test_sweep_with_warp_writes_its_row(warp, tmp_path):
    spec = parse_spec(f'scenario = "pothole"\n[fixed]\nengine = "warp"\nduration = {SHORT}\n')
    driver.run_sweep(spec, tmp_path / "sweep", workers=1, progress=False)  # workers=1: in this process
    rows = ResultStore(tmp_path / "sweep").read().to_pylist()
    assert len(rows) == 1 and rows[0]["status"] == "ok", rows[0]["error"]
    assert rows[0]["engine"] == "warp" and rows[0]["verdict"] in ("pass", "fail")
    assert rows[0]["engine_wall_time_s"] > 0  # it was simulated, not looked up
