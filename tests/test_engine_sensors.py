"""EngineRun.sensors False (validate's convergence ladders): MuJoCo computes no sensor, the
states come out the same bit for bit, and what sensors give is absent, never a stale number."""

import dataclasses

import numpy as np
import pytest

from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim import engine, model

STATES = ("seat_disp", "body_disp", "wheel_disp", "seat_vel", "body_vel", "wheel_vel", "tyre_defl", "susp_defl")


@pytest.mark.parametrize("integrator", ["Euler", "RK4"])
def test_a_kinematic_run_without_sensors_has_the_same_states(integrator):
    sc = scenarios.make("chirp", duration=1.0)
    built = model.build("ice", kinematic=True, integrator=integrator, timestep=1e-3)
    run = engine.EngineRun(built, sc.inputs(sc.time_grid(1e-3), 0.3))
    flags = built.model.opt.disableflags
    full, bare = engine.run_batch([run, dataclasses.replace(run, sensors=False)], nthread=2)
    assert built.model.opt.disableflags == flags  # the caller's model as it was
    assert all(np.array_equal(full.channels[n], bare.channels[n]) for n in STATES)
    assert "seat_acc" in full.channels and not any(n.endswith("_acc") for n in bare.channels)


def test_a_terrain_run_without_sensors_has_the_same_states_and_no_contact_force():
    prepared = runner.prepare("ev", scenarios.make("pothole", speed=5.0, depth=0.1, length=0.6), timestep=5e-4)
    full, bare = engine.run_batch([prepared, dataclasses.replace(prepared, sensors=False)], nthread=1)
    assert all(np.array_equal(full.channels[n], bare.channels[n]) for n in STATES)
    assert np.array_equal(full.tread_height, bare.tread_height) and full.warnings == bare.warnings
    assert (bare.contact_force, bare.in_contact) == (None, None) and not full.in_contact.all()  # it flew
