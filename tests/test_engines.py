"""Engines under test (qc_mujoco.sim.engines): the registry's errors, and MJX on CPU against
MuJoCo C on the same compiled model and graded against the same exact reference.

The MJX tests skip where jax and mujoco-mjx are not installed (pip install -e '.[mjx]').
Each distinct compiled model, integrator, precision, control layout, batch size and step count
compiles once per process (30-60 s on 2 CPU cores; another speed is another model), so the
tests share four compilations: RK4 float64 on the default pothole (also test_engine_runs.py),
Euler float64 on the study's quick pothole (also test_study_engines.py), RK4 float32 with two
worlds, and the kinematic road's layout. Runs change speed on one compiled model instead.
"""

import copy
import dataclasses

import mujoco
import numpy as np
import pytest

from qc_mujoco.errors import QcError
from qc_mujoco.grading.compare import DISPLACEMENTS
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim import engine, engines
from qc_mujoco.sim.engines import mjx as mjx_engine

# The default pothole cut short: at 2 m/s the wheel starts 1 m before the edge, crosses the
# 0.6 m hole from t = 0.5 s to 0.8 s (lift-off and landing) and settles: 1 s in all.
POTHOLE = dict(speed=2.0, duration=1.0)
# The default pothole (0.5 m/s) long enough to cross both edges of the 0.6 m hole (t = 0.5 s
# to about 1.7 s), RK4 at the default 0.25 ms: 8000 steps (test_engine_runs.py runs it too).
DEFAULT_RK4 = dict(duration=2.0, integrator="RK4", timestep=2.5e-4)
# The study's quick pothole cell at Euler 0.25 ms (test_study_engines.py grades it too).
STUDY_EULER = dict(speed=5.0, depth=0.1, duration=0.8)


def test_unknown_engine_is_one_line_error():
    with pytest.raises(QcError, match=r"^unknown engine 'warpx'; available: mujoco, mjx, warp$"):
        engines.get("warpx")


NEEDS = [("mjx", "jax and mujoco-mjx"), ("warp", "mujoco-warp and warp-lang")]


@pytest.mark.parametrize("name, needs", NEEDS)
def test_missing_dependency_is_one_line_error(monkeypatch, name, needs):
    monkeypatch.setattr(type(engines.ENGINES[name]), "available", lambda self: False)
    install = rf"install with pip install -e '\.\[{name}\]'$"
    with pytest.raises(QcError, match=rf"^engine '{name}' needs {needs}: {install}"):
        engines.get(name)


def test_precision_and_integrator_are_checked_before_any_work():
    with pytest.raises(QcError, match="unknown precision for engine 'mujoco' 'float32'; available: float64"):
        engines.get("mujoco", "float32")
    with pytest.raises(QcError, match=r"^unknown precision 'float16'; available: float64, float32$"):
        engines.get("mujoco", "float16")
    with pytest.raises(QcError, match="unknown precision for engine 'warp' 'float64'; available: float32"):
        engines.get("warp", "float64")  # refused whether or not warp is installed
    defaults = [engines.ENGINES[n].precisions[0] for n in ("mujoco", "mjx", "warp")]
    assert defaults == ["float64", "float64", "float32"]
    run = runner.prepare("ev", scenarios.make("road_step", duration=0.01), integrator="implicit", timestep=1e-3)
    with pytest.raises(QcError, match="unknown integrator for engine 'mjx' 'implicit'; available: Euler, RK4"):
        mjx_engine.ENGINE.run_batch([run])  # refused before jax is imported


def test_mujoco_engine_is_todays_engine():
    run = runner.prepare("ev", scenarios.make("pothole", **POTHOLE))
    ours, today = engines.get("mujoco").run_batch([run])[0], engine.run_batch([run])[0]
    for name in DISPLACEMENTS:
        np.testing.assert_array_equal(ours.channels[name], today.channels[name])
    assert engines.get("mujoco").version() == runner.provenance("ev")["mujoco"]
    assert engines.get("mujoco").device() == "cpu"


@pytest.fixture(scope="module")
def mjx():
    pytest.importorskip("jax")
    pytest.importorskip("mujoco.mjx")
    mjx_engine._import()  # JAX started as the engine starts it (one CPU device per core), not by a test's jit
    return engines.get("mjx")


def _worst(a: engine.EngineResult, b: engine.EngineResult, names=DISPLACEMENTS) -> float:
    return max(float(np.max(np.abs(a.channels[n] - b.channels[n]))) for n in names)


def test_adapted_model_keeps_the_sensor_layout():
    run = runner.prepare("ev", scenarios.make("pothole", **POTHOLE))
    model = run.built.model
    adapted, replaced, accels = mjx_engine.adapt(model)
    sid = model.sensor("tyre_contact").id
    assert replaced == ((int(model.sensor_adr[sid]), model.geom("tread").id),)
    assert adapted.sensor_intprm[sid, 1] == 0 and model.sensor_intprm[sid, 1] == 3  # the original is untouched
    np.testing.assert_array_equal(adapted.sensor_adr, model.sensor_adr)
    # Every joint slides: the three accelerometers come from qacc, so MJX's sensor stage is off
    # (in the copy only). Each mass slides on the carriage: its own joint and the carriage's.
    sensor_off = mujoco.mjtDisableBit.mjDSBL_SENSOR
    assert adapted.opt.disableflags & sensor_off and not model.opt.disableflags & sensor_off
    assert [adr for adr, _ in accels] == [int(model.sensor_adr[model.sensor(f"{m}_acc").id])
                                          for m in ("seat", "body", "wheel")]
    for (_, dofs), mass in zip(accels, ("seat", "body", "wheel")):
        assert {joint for joint, _ in dofs} == {model.joint(f"{mass}_z").id, model.joint("carriage_x").id}


def test_the_line_search_loop_runs_the_same_iterates_and_is_put_back(mjx):
    # The adapter traces MJX's line search with a lax.while_loop in place of its scan of conds
    # (solver._while_loop_scan): the same body applied while the test holds, at most max_iter
    # times, so the same value whether the test stops it first or the bound does.
    import jax
    from mujoco.mjx._src import solver

    original = solver._while_loop_scan
    cases = [(lambda v: v < 10.0, lambda v: v + 3.0, 0.0, 50), (lambda v: v < 10.0, lambda v: v + 3.0, 0.0, 2),
             (lambda v: v > 1e-6, lambda v: 0.5 * v, 1.0, 50), (lambda v: v < 0.0, lambda v: v + 1.0, 5.0, 50)]
    scanned = [float(jax.jit(lambda x, c=c, b=b, n=n: original(c, b, x, n))(x0)) for c, b, x0, n in cases]
    with mjx_engine._linesearch_while_loop():
        assert solver._while_loop_scan is not original
        looped = [float(jax.jit(lambda x, c=c, b=b, n=n: solver._while_loop_scan(c, b, x, n))(x0))
                  for c, b, x0, n in cases]
    assert solver._while_loop_scan is original
    assert looped == scanned == [12.0, 6.0, 0.5 ** 20, 5.0]


def test_adapt_integrates_euler_explicitly_only_where_c_does():
    # MJX's euler always refactors M + h diag(dof_damping) and solves for qacc again; C's mj_Euler
    # uses the solver's qacc as it is where no dof is damped (no damping polynomial, no joint
    # actuator either). The adapter sets mjDSBL_EULERDAMP there: with it C's own results do not
    # change to the bit (the same path), and MJX skips a Cholesky and two solves a step.
    run = runner.prepare("ev", scenarios.make("pothole", **POTHOLE))
    model, off = run.built.model, mujoco.mjtDisableBit.mjDSBL_EULERDAMP
    assert run.built.integrator == "Euler"
    assert mjx_engine.adapt(model)[0].opt.disableflags & off and not model.opt.disableflags & off
    flagged = copy.deepcopy(model)
    flagged.opt.disableflags |= off
    c, c_flagged = engine.run_batch([run, engine.EngineRun(dataclasses.replace(run.built, model=flagged),
                                                           run.inputs, x0=run.x0, speed=run.speed)], nthread=1)
    assert _worst(c, c_flagged, list(c.channels)) == 0.0
    damped, rk4 = copy.deepcopy(model), copy.deepcopy(model)
    damped.dof_damping[0] = 1.0  # C integrates this damping implicitly: MJX must too
    rk4.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4  # the flag is Euler's only
    for other in (damped, rk4):
        assert not mjx_engine.adapt(other)[0].opt.disableflags & off


def test_a_batch_split_across_devices_equals_the_batch_on_one_device(mjx, monkeypatch):
    # Worlds across the pothole's lift-off and landing (Euler float64), two a device (the last
    # device's second a padding copy of the last run), each device's in its own vmap (shard_map),
    # against all of them in one vmap on one device. A vmapped while loop keeps a converged world's
    # carry as it is, so a world's results do not depend on its neighbours: the same to the bit.
    jax = mjx_engine._import()[0]
    ndevices = len(mjx_engine._shards(jax, 2) or ())
    if ndevices < 2:
        pytest.skip("JAX has one CPU device in this process (one core, or JAX started before the engine)")
    run = runner.prepare("ev", scenarios.make("pothole", **POTHOLE))
    runs = [engine.EngineRun(run.built, run.inputs, x0=run.x0, speed=2.0 + 0.05 * k) for k in range(2 * ndevices - 1)]
    meshes, compiled = [], mjx_engine._compiled
    monkeypatch.setattr(mjx_engine, "_compiled",
                        lambda jax, args, layout, mesh=None: meshes.append(mesh) or compiled(jax, args, layout, mesh))
    split = mjx.run_batch(runs, precision="float64")
    monkeypatch.setattr(mjx_engine, "_shards", lambda jax, nbatch: None)
    one = mjx.run_batch(runs, precision="float64")
    assert meshes[0].devices.size == ndevices and meshes[1] is None
    for s, o in zip(split, one):
        for name in s.channels:
            np.testing.assert_array_equal(s.channels[name], o.channels[name])
        for name in ("carriage_x", "contact_force", "in_contact"):
            np.testing.assert_array_equal(getattr(s, name), getattr(o, name))
        assert s.warnings == o.warnings == {}
    assert not one[0].in_contact.all() and _worst(one[0], one[-1]) > 1e-3  # across the hole, distinct worlds
    assert max(_worst(c, x) for c, x in zip(engine.run_batch(runs), split)) < 1e-6


@pytest.fixture(scope="module")
def default_rk4(mjx):
    """The default pothole in RK4 float64 (one compilation): the prepared run, C and MJX."""
    run = runner.prepare("ev", scenarios.make("pothole", duration=DEFAULT_RK4["duration"]),
                         integrator="RK4", timestep=DEFAULT_RK4["timestep"])
    return run, engine.run_batch([run])[0], mjx.run_batch([run], precision="float64")[0]


def _at(run: engine.EngineRun, speed: float, **opt) -> engine.EngineRun:
    """``run`` at another carriage speed on the same compiled model (no new MJX compilation),
    with options changed in a copy of the model."""
    model = copy.deepcopy(run.built.model)
    for name, value in opt.items():
        setattr(model.opt, name, value)
    return engine.EngineRun(dataclasses.replace(run.built, model=model), run.inputs, x0=run.x0, speed=speed)


def test_mjx_float64_rk4_meets_the_issue_target_over_the_default_pothole(default_rk4):
    # Issue 18's target, 1e-8 m, at MuJoCo's default solver tolerance over both edges of the
    # default pothole: measured 7.5e-9 m (the wheel at t = 1.30 s, as it meets the far edge;
    # seat 3.0e-9 m, body 2.7e-9 m), the carriage 1.9e-11 m. The tyre stays on the road.
    run, c, x = default_rk4
    assert run.speed == 0.5 and c.in_contact.all()
    assert _worst(c, x) < 1e-8
    assert np.array_equal(x.in_contact, c.in_contact)
    np.testing.assert_allclose(x.carriage_x, c.carriage_x, rtol=0, atol=1e-9)
    assert x.warnings == {}


def test_mjx_float64_rk4_equals_mujoco_c_across_lift_off(mjx, default_rk4):
    # The same compiled model at 2 m/s (4 m in 2 s, within the road): the tyre leaves the road
    # over the hole and lands. At the default tolerance, 1e-8, the two Newton solvers stop on
    # different iterates: measured 2.8e-8 m at 2 m/s in RK4 1 ms, 3.6e-8 m on issue 18's 5 m/s
    # run in RK4 0.25 ms (this run passes 1e-7 m; its own worst was not recorded).
    run = _at(default_rk4[0], 2.0)
    c, x = engine.run_batch([run])[0], mjx.run_batch([run], precision="float64")[0]
    assert not c.in_contact.all()  # the tyre does leave the road
    assert np.array_equal(x.in_contact, c.in_contact)
    assert _worst(c, x) < 1e-7, _worst(c, x)
    np.testing.assert_allclose(x.carriage_x, c.carriage_x, rtol=0, atol=1e-9)  # 1.2e-10 m measured at 5 m/s
    assert _worst(x, default_rk4[2]) > 1e-3  # another run on the same compiled model
    # Both solvers converged fully (tolerance 1e-13, a copy of the model): the same physics,
    # the same arithmetic up to round-off: measured 7.8e-11 m at 0.5 m/s, 3.3e-10 m at 5 m/s.
    for speed in (0.5, 2.0):
        run = _at(default_rk4[0], speed, tolerance=1e-13)
        ci, xi = engine.run_batch([run], nthread=1)[0], mjx.run_batch([run], precision="float64")[0]
        assert _worst(ci, xi) < 2e-9, (speed, _worst(ci, xi))
        np.testing.assert_allclose(xi.carriage_x, ci.carriage_x, rtol=0, atol=1e-10)
        # MJX's contact force is summed from its constraint forces, C's is its netforce sensor:
        # measured 1.5e-3 N apart at most at 0.5 m/s (2943 N at rest; 3.6e-3 N through the
        # landing's impact at 5 m/s): 1e-2 N allowed.
        np.testing.assert_allclose(xi.contact_force, ci.contact_force, rtol=0, atol=1e-2)
        # The accelerometers, from MJX's qacc (adapt) against C's framelinacc sensors: measured
        # 2.1e-6 m/s^2 at most (body, 2 m/s; 29 m/s^2 peak): 1e-5 allowed.
        assert _worst(ci, xi, [f"{m}_acc" for m in ("seat", "body", "wheel")]) < 1e-5
        assert np.array_equal(xi.in_contact, ci.in_contact)
        assert xi.warnings == {}


def test_mjx_float64_euler_is_graded_as_mujoco_c(mjx):
    sc = scenarios.make("pothole", **STUDY_EULER)  # the pothole's default integrator: Euler 0.25 ms
    run = runner.prepare("ev", sc)
    assert (run.built.integrator, run.built.timestep) == ("Euler", 2.5e-4)
    c, x = engine.run_batch([run])[0], mjx.run_batch([run], precision="float64")[0]
    assert not c.in_contact.all()  # across lift-off and landing
    # Measured 2.7e-7 m on the issue's pothole run: Euler's solver differences are not
    # damped by a higher order; 1e-6 m is the issue's target.
    assert _worst(c, x) < 1e-6
    graded_c, graded_x = (runner.run_prepared("ev", sc, run, eng=e) for e in (c, x))
    assert graded_x.verdict == graded_c.verdict
    for name in DISPLACEMENTS:
        assert graded_x.comparison.channels[name].nrmse == pytest.approx(graded_c.comparison.channels[name].nrmse,
                                                                          rel=1e-4, abs=1e-9)


def test_mjx_float32_rk4_is_within_a_tenth_of_a_millimetre_and_graded(mjx):
    sc = scenarios.make("pothole", **POTHOLE)
    run = runner.prepare("ev", sc, integrator="RK4", timestep=1e-3)
    # Two worlds in one vmap: the run and the same model at another speed.
    runs = [run, _at(run, 1.5)]
    c, x = engine.run_batch(runs), mjx.run_batch(runs, precision="float32")
    # Measured 1.3e-5 m on the body, 1.2e-5 m on the carriage position (float32's 7 digits
    # of a position near 1 m, accumulated over 1000 steps). Euler in float32 is worse (3.7e-3 m
    # at its default step: the tread rings on the flat road; see models/ENGINES.md).
    # The second world, 1.5 m/s, measured 1.7e-4 m: 3e-4 m allowed (the issue's float32 figure
    # over the default pothole: 2.1e-4 m on the body).
    for ci, xi, bound in zip(c, x, (1e-4, 3e-4)):
        assert _worst(ci, xi) < bound, _worst(ci, xi)
        np.testing.assert_allclose(xi.carriage_x, ci.carriage_x, rtol=0, atol=1e-4)
        assert xi.warnings == {}
    assert _worst(x[0], x[1]) > 1e-3  # the second world really is another run
    graded_c, graded_x = (runner.run_prepared("ev", sc, run, eng=e) for e in (c[0], x[0]))
    assert graded_x.verdict == graded_c.verdict  # graded by the same code (measured: both fail at RK4 1 ms)
    assert graded_x.comparison.channels["body_disp"].nrmse == pytest.approx(
        graded_c.comparison.channels["body_disp"].nrmse, rel=0.05)  # measured 0.5909% against C's


def test_mjx_force_step_on_the_kinematic_road(mjx):
    # The other control layout: ctrl, qfrc_applied and the mocap road held over each step.
    sc = scenarios.make("force_step", target="wheel", duration=0.3)
    run = runner.prepare("ev", sc, integrator="RK4", timestep=1e-3)
    c, x = engine.run_batch([run])[0], mjx.run_batch([run], precision="float64")[0]
    assert _worst(c, x) < 1e-9  # no contact, no solver: the same arithmetic up to round-off
    assert runner.run_prepared("ev", sc, run, eng=x).verdict == "pass"
