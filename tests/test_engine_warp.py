"""MuJoCo Warp on CPU, a smoke test (issue 18): the adapted model keeps everything but the
autoreset flag, and a few hundred steps across the pothole agree with MuJoCo C within float32
tolerance.

Skips without mujoco-warp and warp-lang (pip install -e '.[warp]'). On CPU Warp is
launch-bound: its kernels compile once (about 63 s, cached in ~/.cache/warp), then each step
costs 54 ms measured idle (110 ms on 2 loaded cores), so the run is 400 steps.
"""

import mujoco
import numpy as np
import pytest

from qc_mujoco.grading.compare import DISPLACEMENTS
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim import engine, engines
from qc_mujoco.sim.engines import warp as warp_engine


# 0.4 s at 5 m/s, RK4 at 1 ms (400 steps), started 2 m on from the scenario's start (which is
# 0.5 s before the edge at every speed): the tyre leaves the road at 0.116 s and lands at
# 0.205 s (measured in C). Only the engines are compared: the grading's road would not match.
SCENARIO = dict(speed=5.0, duration=0.4)
AHEAD_M = 2.0


def test_adapt_clears_only_the_autoreset_flag():
    model = runner.prepare("ev", scenarios.make("pothole", **SCENARIO)).built.model
    adapted = warp_engine.adapt(model)
    autoreset = int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    assert model.opt.disableflags & autoreset  # the original is kept
    assert adapted.opt.disableflags == model.opt.disableflags & ~autoreset
    np.testing.assert_array_equal(adapted.sensor_intprm, model.sensor_intprm)  # netforce sensor as it is


def test_warp_smoke_on_cpu_agrees_with_c_within_float32_tolerance():
    pytest.importorskip("warp")
    pytest.importorskip("mujoco_warp")
    warp = engines.get("warp", "float32")
    prepared = runner.prepare("ev", scenarios.make("pothole", **SCENARIO), integrator="RK4", timestep=1e-3)
    run = engine.EngineRun(prepared.built, prepared.inputs, x0=prepared.x0 + AHEAD_M, speed=prepared.speed)
    c, w = engine.run_batch([run])[0], warp.run_batch([run], precision="float32")[0]
    assert not c.in_contact.all()  # the tyre does leave the road
    # float32 tolerance: 7 digits of a carriage position near 1-3 m are 1e-7 m per operation,
    # accumulated over 400 steps and the contact's stiff landing; 1e-4 m is the float32
    # figure over the whole default pothole (9.9e-5 m on the body) and the MJX float32 bound.
    worst = max(float(np.max(np.abs(w.channels[n] - c.channels[n]))) for n in DISPLACEMENTS)
    assert worst < 1e-4
    np.testing.assert_allclose(w.carriage_x, c.carriage_x, rtol=0, atol=1e-4)
    assert np.mean(w.in_contact == c.in_contact) > 0.98  # a few steps off at lift-off and landing at most
    assert w.warnings == {}
    prov = engines.provenance("warp")
    assert prov["precision"] == "float32" and prov["device"] == warp.device() and prov["engine_version"]
