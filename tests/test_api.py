"""The public Python API (qc_mujoco.run and friends) and the README's Python block."""

import re
from pathlib import Path

import numpy as np
import pytest

import qc_mujoco as qc
from linear_ref import ParameterError
from qc_mujoco import engine, runner, scenarios

README = Path(__file__).resolve().parents[1] / "README.md"


def test_all_names_resolve():
    for name in qc.__all__:
        assert hasattr(qc, name), name
    assert {"run", "make_scenario", "RunResult", "Scenario", "QcError", "ICE", "EV",
            "QuarterCarParams"} <= set(qc.__all__)


def test_run_equals_the_runner_on_the_same_point():
    # The API is a thin front: the same scenario through runner.run gives bit-identical channels.
    result = qc.run("ice", "pothole", speed=2.0, duration=2.0)
    direct = runner.run("ice", scenarios.make("pothole", speed=2.0, duration=2.0))
    assert result.vehicle == "ice"
    assert (result.scenario.name, result.scenario.options) == (direct.scenario.name, direct.scenario.options)
    for name, values in direct.engine.channels.items():
        np.testing.assert_array_equal(result.engine.channels[name], values, err_msg=name)
    assert result.verdict == direct.verdict == result.to_dict()["verdict"]
    assert result.summary() == direct.summary()


def test_threads_change_the_time_not_the_result(monkeypatch):
    # threads=2 rolls out the terrain run and its kinematic twin side by side (what the command
    # line does); every MuJoCo rollout is deterministic, so each channel and the error budget
    # are bit-identical to the one-thread run.
    asked = []
    batch = engine.run_batch

    def spy(runs, *, nthread=None):
        asked.append(nthread)
        return batch(runs, nthread=nthread)

    monkeypatch.setattr(engine, "run_batch", spy)
    one = qc.run("ev", "pothole", speed=3.0, duration=1.0)
    two = qc.run("ev", "pothole", speed=3.0, duration=1.0, threads=2)
    assert asked == [1, 2]
    for name, values in one.engine.channels.items():
        np.testing.assert_array_equal(two.engine.channels[name], values, err_msg=name)
    assert one.comparison.budget == two.comparison.budget and one.comparison.budget


def test_params_as_overrides_or_dataclass():
    a = qc.run("ev", "road_step", params={"m_wheel": 60.0}, duration=0.5)
    b = qc.run("ev", "road_step", params=qc.EV.replace(m_wheel=60.0), duration=0.5)
    assert a.params == b.params and a.params.m_wheel == 60.0
    np.testing.assert_array_equal(a.engine.channels["wheel_disp"], b.engine.channels["wheel_disp"])


def test_a_built_scenario_is_accepted_once():
    sc = qc.make_scenario("road_step", height=0.05, duration=0.5)
    assert isinstance(sc, qc.Scenario)
    assert qc.run("ice", sc).scenario is sc
    with pytest.raises(qc.QcError, match="duration apply to a scenario name"):
        qc.run("ice", sc, duration=1.0)


@pytest.mark.parametrize("kwargs, match", [
    (dict(vehicle="tesla"), r"unknown vehicle 'tesla'.*ice, ev"),
    (dict(scenario="pothol"), r"unknown scenario 'pothol'"),
    (dict(params={"m_whel": 1.0}), r"m_whel"),
    (dict(params=[1, 2]), r"params must be a QuarterCarParams or a mapping"),
    (dict(speed=-1.0), r"speed must be"),
    (dict(threads=0), r"threads must be a whole number >= 1 \(int, not bool, float or str\), got 0"),
    (dict(threads=1.5), r"threads must be a whole number >= 1 .*got 1.5"),
])
def test_bad_input_is_a_user_error(kwargs, match):
    # User errors are QcError (a bad parameter field's is also the reference's ParameterError):
    # what the command line turns into one line and exit 2. tests/test_api_arguments.py
    # covers every argument.
    with pytest.raises(qc.QcError, match=match) as exc:
        qc.run(**kwargs)
    if "params" in kwargs and isinstance(kwargs["params"], dict):
        assert isinstance(exc.value, ParameterError)  # still the reference's error, for old except clauses


def test_save_recording(tmp_path):
    result = qc.run("ev", "road_step", duration=0.3)
    path = result.save_recording(tmp_path / "run.rrd")
    assert Path(path).is_file() and Path(path).stat().st_size > 0


def _python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_python_blocks_run_as_written(tmp_path, monkeypatch):
    blocks = _python_blocks(README.read_text())
    assert blocks, "the README has a Python section"
    monkeypatch.chdir(tmp_path)  # the block writes under out/: keep it out of the checkout
    for block in blocks:
        exec(compile(block, str(README), "exec"), {"__name__": "__readme__"})
    assert list(tmp_path.glob("out/recordings/*.rrd"))
