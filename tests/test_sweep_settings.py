"""Engine settings a sweep applies: the tread contact (solref, solimp, tread mass) written into
the compiled model with its equilibrium found again, and the engine's terrain geometry."""

import dataclasses

import mujoco
import numpy as np
import pytest

from qc_mujoco.sim import engine, model
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses.sweep import settings
from qc_mujoco.analyses.sweep.settings import EngineSettings

POTHOLE = scenarios.make("pothole", speed=2.0, duration=1.0)


def _rest_drift(built) -> float:
    """Largest excursion [m] of any joint over 0.3 s started at built.qpos_eq with no input:
    zero for a true static equilibrium (an independent check of the root search)."""
    m = built.model
    d = mujoco.MjData(m)
    d.qpos[:] = built.qpos_eq
    drift = 0.0
    for _ in range(int(0.3 / m.opt.timestep)):
        mujoco.mj_step(m, d)
        drift = max(drift, float(np.abs(d.qpos[1:] - built.qpos_eq[1:]).max()))
    return drift


def test_testbed_values_reproduce_the_runner_exactly():
    p = runner.resolve_params("ev")
    plain = runner.prepare("ev", POTHOLE, params=p)
    own = tuple(float(x) for x in plain.built.model.geom("tread").solref)
    same = settings.prepare("ev", POTHOLE, p, EngineSettings(solref=own, tread_mass=model.TREAD_MASS))
    # The testbed's own solref and 0.1 kg tread written again: nothing changes.
    np.testing.assert_array_equal(same.built.qpos_eq, plain.built.qpos_eq)
    a, b = engine.run_batch([plain, same], nthread=1)
    np.testing.assert_array_equal(a.channels["wheel_disp"], b.channels["wheel_disp"])


@pytest.mark.parametrize("contact", [
    pytest.param(dict(solref=(0.02, 1.0), solimp=(0.9, 0.95, 0.001)), id="mujoco-default"),
    pytest.param(dict(solref=(0.005, 1.0)), id="between"),
    pytest.param(dict(tread_mass=1.0), id="tread-1kg"),
])
def test_changed_contact_stands_at_its_new_equilibrium(contact):
    p = runner.resolve_params("ev")
    built = settings.prepare("ev", POTHOLE, p, EngineSettings(**contact)).built
    # 1e-7 m: the root search's tolerance is 1e-15 m; what remains is round-off of the
    # soft contact's force balance over 300 steps, far below the 4e-5 m stiff sink.
    assert _rest_drift(built) < 1e-7
    tread = built.model.geom("tread").id
    if "solref" in contact:
        np.testing.assert_array_equal(built.model.geom_solref[tread], contact["solref"])
    if "tread_mass" in contact:
        m = built.model.body_mass
        # m_wheel is kept: the wheel body gives the tread what it gains.
        assert m[built.model.body("tread").id] + m[built.model.body("wheel").id] == pytest.approx(p.m_wheel, rel=1e-12)


def test_mujoco_default_contact_sinks_the_ev_about_0_2_m():
    p = runner.resolve_params("ev")
    built = settings.prepare("ev", POTHOLE, p, EngineSettings(solref=(0.02, 1.0), solimp=(0.9, 0.95, 0.001))).built
    sink = -built.qpos_eq[built.joint_qpos("tread_z")]
    # The measurement: about 196 mm. Bound +-5 mm: what the soft constraint's
    # impedance (dmin 0.9 to dmax 0.95 over 1 mm) can shift it by.
    assert sink == pytest.approx(0.196, abs=0.005)


def test_terrain_geometry_changes_the_engine_only():
    sc = scenarios.make("iso_road", duration=0.3)
    p = runner.resolve_params("ev")
    plain = runner.prepare("ev", sc, params=p)
    coarse = settings.prepare("ev", sc, p, EngineSettings(terrain_dx=0.05, representation="boxes"))
    # The inputs (what the reference sees) are the scenario's own, sample for sample.
    np.testing.assert_array_equal(coarse.inputs.road, plain.inputs.road)
    assert coarse.x0 == plain.x0 and coarse.speed == plain.speed
    assert coarse.built.model.nhfield == 0 and coarse.built.model.ngeom > plain.built.model.ngeom
    resampled = settings.resample(sc.profile, 0.05)
    assert np.diff(resampled.x).max() <= 0.05 + 1e-12
    np.testing.assert_array_equal(resampled.z, sc.profile.height(resampled.x))


def test_engine_settings_are_checked():
    from qc_mujoco.errors import QcError

    p = runner.resolve_params("ev")
    with pytest.raises(QcError, match="terrain_dx applies to roads sampled on a grid"):
        settings.check(EngineSettings(terrain_dx=0.05), POTHOLE, p)
    with pytest.raises(QcError, match="unknown terrain representation 'mesh'"):
        settings.check(EngineSettings(representation="mesh"), dataclasses.replace(POTHOLE), p)
    with pytest.raises(QcError, match="solimp needs 0 < dmin <= dmax < 1"):
        settings.check(EngineSettings(solimp=(0.95, 0.9, 0.001)), POTHOLE, p)
