"""Every bad argument of the Python API (qc.run, qc.make_scenario) is a one-line qc.QcError
naming the argument and what it allows, raised before any simulation; types follow one
rule (numbers are int, float or numpy reals, never bool or str; names and paths are str)."""

import numpy as np
import pytest

import linear_ref
import qc_mujoco as qc
from qc_mujoco.sim import engine

NUMBER = r"must be a number.*\(int or float, not bool or str\), got "


@pytest.fixture
def no_simulation(monkeypatch):
    monkeypatch.setattr(engine, "run_batch", lambda *a, **k: pytest.fail("simulated an argument that is refused"))


# (keyword arguments of qc.run, regex the message must match): every argument, then every
# scenario option (with a scenario that takes it), each with a wrong type and a wrong value.
RUN_CASES = [
    (dict(vehicle="tesla"), r"unknown vehicle 'tesla'; available: ice, ev"),
    (dict(vehicle=1), r"unknown vehicle 1; available: ice, ev"),
    (dict(vehicle=["ev"]), r"unknown vehicle \['ev'\]; available: ice, ev"),
    (dict(scenario="pothol"), r"unknown scenario 'pothol'; available: road_step, .*pothole"),
    (dict(scenario=3), r"scenario must be a scenario name \(road_step, .*\) or a Scenario"),
    (dict(scenario={"name": "pothole"}), r"scenario must be a scenario name"),
    (dict(params=[1, 2]), r"params must be a QuarterCarParams or a mapping of field -> value, got list"),
    (dict(params="ev"), r"params must be a QuarterCarParams or a mapping"),
    (dict(params={"m_wheeel": 60}), r"unknown parameter 'm_wheeel'; available: m_seat, m_body, m_wheel"),
    (dict(params={1: 60}), r"unknown parameter 1; available: m_seat, m_body, m_wheel"),
    (dict(params={"m_wheel": "heavy"}), r"m_wheel must be a finite number > 0 kg, got 'heavy'"),
    (dict(params={"m_wheel": "60"}), r"m_wheel must be a finite number > 0 kg, got '60'"),
    (dict(params={"m_wheel": True}), r"m_wheel must be a finite number > 0 kg, got True"),
    (dict(params={"k_tyre": -1.0}), r"k_tyre must be a finite number > 0 N/m, got -1.0"),
    (dict(integrator="rk4"), r"unknown integrator 'rk4'; available: Euler, .*RK4"),
    (dict(integrator=4), r"unknown integrator 4; available"),
    (dict(timestep="0.001"), r"timestep " + NUMBER + r"'0.001' \(str\)"),
    (dict(timestep=True), r"timestep " + NUMBER + r"True \(bool\)"),
    (dict(timestep=0.2), r"timestep must be a finite number in \(0, 0.1\] s, got 0.2"),
    (dict(timestep=float("nan")), r"timestep must be a finite number in \(0, 0.1\] s, got nan"),
    (dict(duration="2"), r"duration " + NUMBER + r"'2' \(str\)"),
    (dict(duration=True), r"duration " + NUMBER + r"True \(bool\)"),
    (dict(duration=-1.0), r"duration must be a finite number > 0 and <= 600 s, got -1"),
    (dict(tolerance="0.1"), r"tolerance " + NUMBER + r"'0.1' \(str\)"),
    (dict(tolerance=2.0), r"tolerance must be a finite number > 0 and <= 1"),
    (dict(threads="2"), r"threads must be a whole number >= 1 \(int, not bool, float or str\), got '2' \(str\)"),
    (dict(threads=True), r"threads must be a whole number >= 1 .*got True \(bool\)"),
    (dict(threads=1.5), r"threads must be a whole number >= 1 .*got 1.5"),
    (dict(threads=0), r"threads must be a whole number >= 1 .*got 0"),
    (dict(speed="2.0"), r"speed " + NUMBER + r"'2.0' \(str\)"),
    (dict(speed=True), r"speed " + NUMBER + r"True \(bool\)"),
    (dict(speed=np.bool_(True)), r"speed " + NUMBER),
    (dict(speed=-1.0), r"speed must be a finite number > 0 and <= 60 m/s, got -1"),
    (dict(depth="0.1"), r"depth " + NUMBER),
    (dict(length=[0.6]), r"length " + NUMBER + r"\[0.6\] \(list\)"),
    (dict(ramp="0"), r"ramp " + NUMBER),
    (dict(scenario="bump", height="0.08"), r"height " + NUMBER),
    (dict(scenario="road_step", height=False), r"height " + NUMBER + r"False \(bool\)"),
    (dict(scenario="sine", frequency="1.5"), r"frequency " + NUMBER),
    (dict(scenario="force_step", force="-1000"), r"force " + NUMBER),
    (dict(scenario="force_step", target=1), r"unknown target 1; available: seat, body, wheel"),
    (dict(scenario="force_step", target="roof"), r"unknown target 'roof'; available: seat, body, wheel"),
    (dict(representation=1), r"unknown terrain 1; available: boxes, heightfield"),
    (dict(representation="mesh"), r"unknown terrain 'mesh'; available: boxes, heightfield"),
    (dict(scenario="iso_road", road_class=3), r"unknown road class 3; available: A, B, C"),
    (dict(scenario="iso_road", road_class="Z"), r"unknown road class 'Z'; available: A, B, C"),
    (dict(scenario="iso_road", seed=1.0), r"seed must be a whole number >= 0 \(int, not bool, float or str\), got 1.0"),
    (dict(scenario="iso_road", seed="1"), r"seed must be a whole number >= 0 .*got '1' \(str\)"),
    (dict(scenario="iso_road", seed=True), r"seed must be a whole number >= 0 .*got True \(bool\)"),
    (dict(scenario="iso_road", seed=-1), r"seed must be a whole number >= 0 .*got -1"),
    (dict(scenario="road", road=3), r"road must be a file path \(str or os.PathLike\), got 3"),
    (dict(scenario="road", road="r.csv", road_offset="1"), r"road_offset " + NUMBER),
    (dict(sped=2.0), r"unknown option 'sped' \(did you mean 'speed'\?\); qc.run takes vehicle, scenario, params, "
                     r"integrator, timestep, duration, tolerance, threads, cache, advice, engine, "
                     r"precision, on_result and the scenario options: speed, depth"),
    (dict(on_result=True), r"^on_result must be None or a function of the RunResult, got True \(bool\)$"),
    (dict(engine="mjxx"), r"^unknown engine 'mjxx'; available: mujoco, mjx, warp$"),
    (dict(engine="mujoco", precision=32), r"^unknown precision 32; available: float64, float32$"),
    (dict(thread=2), r"unknown option 'thread' \(did you mean 'threads'\?\)"),
]


def _id(case):
    kwargs, _ = case
    return "-".join(f"{k}={v!r}" for k, v in kwargs.items())


@pytest.mark.parametrize("kwargs, match", RUN_CASES, ids=[_id(c) for c in RUN_CASES])
def test_every_bad_argument_of_run_is_a_qc_error(kwargs, match, no_simulation):
    with pytest.raises(qc.QcError, match=match) as exc:
        qc.run(**kwargs)
    assert "\n" not in str(exc.value)


# qc.make_scenario: the scenario options, duration and tolerance (qc.run's own arguments
# other than those are not its options).
SCENARIO_CASES = [(kwargs, match) for kwargs, match in RUN_CASES
                  if not set(kwargs) & {"vehicle", "params", "integrator", "timestep", "threads", "sped",
                                        "thread", "engine", "precision", "on_result"}
                  and not isinstance(kwargs.get("scenario", ""), (int, dict))]
SCENARIO_CASES += [
    (dict(scenario=3), r"unknown scenario 3; available: road_step, "),
    (dict(scenario=["pothole"]), r"unknown scenario \['pothole'\]; available: road_step, "),
    (dict(sped=2.0), r"unknown option 'sped' \(did you mean 'speed'\?\); qc.make_scenario takes the options: speed, "
                     r"depth, length, height, target, force, frequency, duration, ramp, tolerance"),
    (dict(threads=2), r"unknown option 'threads'; qc.make_scenario takes the options: speed"),
    (dict(speed=1.0, depth=0.1, road_class="C"), r"option\(s\) --road-class do not apply to scenario 'pothole'"),
]


@pytest.mark.parametrize("kwargs, match", SCENARIO_CASES, ids=[_id(c) for c in SCENARIO_CASES])
def test_every_bad_argument_of_make_scenario_is_a_qc_error(kwargs, match):
    kwargs = dict(kwargs)
    name = kwargs.pop("scenario", "pothole")
    with pytest.raises(qc.QcError, match=match) as exc:
        qc.make_scenario(name, **kwargs)
    assert "\n" not in str(exc.value)


def test_the_reference_errors_are_wrapped_yet_old_except_clauses_still_catch_them(no_simulation):
    # A bad field is a qc.QcError now, and still the linear reference's own error (a
    # ValueError; an unknown name also a KeyError), so code written against those still works.
    with pytest.raises(qc.QcError) as bad_value:
        qc.run(params={"m_wheel": "heavy"})
    assert isinstance(bad_value.value, linear_ref.ParameterError) and isinstance(bad_value.value, ValueError)
    with pytest.raises(qc.QcError) as bad_name:
        qc.run(params={"m_wheeel": 60})
    assert isinstance(bad_name.value, linear_ref.UnknownNameError) and isinstance(bad_name.value, KeyError)


def test_numbers_of_every_real_type_build_the_same_scenario():
    # int, float and numpy reals are the same number: the same scenario, field by field.
    ref = qc.make_scenario("pothole", speed=2.0, depth=0.05, duration=3.0)
    for speed, depth, duration in ((2, 0.05, 3), (np.float64(2.0), np.float64(0.05), np.int64(3)),
                                   (np.int32(2), 0.05, 3.0)):
        sc = qc.make_scenario("pothole", speed=speed, depth=depth, duration=duration)
        assert (sc.options, sc.duration, sc.speed) == (ref.options, ref.duration, ref.speed)
        assert all(type(v) is float for v in sc.options.values())
        np.testing.assert_array_equal(sc.profile.x, ref.profile.x)
        np.testing.assert_array_equal(sc.profile.z, ref.profile.z)
    assert qc.make_scenario("iso_road", seed=np.int64(3), duration=1.0).options["seed"] == 3
    assert qc.make_scenario("iso_road", road_class="b", duration=1.0).options["road_class"] == "B"  # case only


def test_valid_arguments_of_numpy_types_run_bit_identically():
    # What the command line passes (floats, ints) and numpy's types give the same run.
    a = qc.run("ev", "road_step", params={"m_wheel": 60.0}, height=0.05, duration=0.3, timestep=1e-3, threads=1)
    b = qc.run("ev", "road_step", params={"m_wheel": np.float64(60)}, height=np.float64(0.05), duration=np.float64(0.3),
               timestep=np.float64(1e-3), threads=np.int64(1))
    assert a.params == b.params
    for name, values in a.engine.channels.items():
        np.testing.assert_array_equal(b.engine.channels[name], values, err_msg=name)
