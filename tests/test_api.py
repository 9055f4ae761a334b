"""The public Python API (qc_mujoco.run and friends) and the README's Python block."""

import importlib.metadata
import os
import re
import subprocess
import sys
import threading
import tomllib
from pathlib import Path

import numpy as np
import pytest

import qc_mujoco as qc
from linear_ref import ParameterError
from qc_mujoco.sim import engine
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.fileio import summary

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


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
    # The runner's result is plain data; qc.run's renders the same run the same way.
    assert isinstance(result, qc.RunResult) and isinstance(result, runner.RunResult)
    assert result.summary() == summary.format_run(direct)
    assert {k: v for k, v in result.to_dict().items() if k != "timing"} == {
        k: v for k, v in summary.to_dict(direct).items() if k != "timing"}


def test_a_cached_result_has_the_same_methods(tmp_path):
    # A run read back from the run cache is a qc.RunResult too, rendered as the computed one.
    first = qc.run("ice", "road_step", duration=0.5, cache=tmp_path)
    again = qc.run("ice", "road_step", duration=0.5, cache=tmp_path)
    assert (first.cached, again.cached) == (False, True) and isinstance(again, qc.RunResult)
    assert again.summary() == first.summary()
    assert again.to_dict()["timing"]["cached"] is True
    assert again.save_recording(tmp_path / "again.rrd").is_file()


def test_threads_change_the_time_not_the_result(monkeypatch):
    # threads=2 (what the command line asks) rolls the run out on a thread of its own while this one
    # computes the references (runner.execute); every MuJoCo rollout is deterministic and the
    # references depend on the inputs alone, so each channel, the reference and the error budget are
    # bit-identical to the one-thread run's.
    asked = []
    batch = engine.run_batch

    def spy(runs, *, nthread=None):
        asked.append((nthread, threading.current_thread() is threading.main_thread()))
        return batch(runs, nthread=nthread)

    monkeypatch.setattr(engine, "run_batch", spy)
    one = qc.run("ev", "pothole", speed=3.0, duration=1.0)
    two = qc.run("ev", "pothole", speed=3.0, duration=1.0, threads=2)
    assert asked == [(1, True), (1, False)]
    for name, values in one.engine.channels.items():
        np.testing.assert_array_equal(two.engine.channels[name], values, err_msg=name)
    for name in one.reference.output_names:
        np.testing.assert_array_equal(two.reference[name], one.reference[name], err_msg=name)
    assert one.comparison.budget == two.comparison.budget and one.comparison.budget
    assert one.comparison.verdict == two.comparison.verdict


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


def _version_seen(lookup: str) -> list[str]:
    """qc.__version__, the provenance's and the command line's --version line in a fresh
    interpreter (the same qc_mujoco as this one) whose metadata lookup of qc-mujoco is
    ``lookup``, one statement (``return ...`` or ``raise ...``) of ``name``."""
    code = f"""
import contextlib, importlib.metadata, io
real = importlib.metadata.version
def fake(name):
    if name != "qc-mujoco":
        return real(name)
    {lookup}
importlib.metadata.version = fake
import qc_mujoco, qc_mujoco.cli, qc_mujoco.pipeline.runner
out = io.StringIO()
with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
    qc_mujoco.cli.main(["--version"])
print(qc_mujoco.__version__, qc_mujoco.pipeline.runner.provenance("ev")["qc_mujoco"], out.getvalue().strip(), sep="|")
"""
    env = {**os.environ, "PYTHONPATH": str(Path(qc.__file__).resolve().parents[1])}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip().split("|")


def test_the_version_is_the_installed_distributions():
    # __version__ comes from the installed metadata (importlib.metadata), so a release's
    # version is stated once, in pyproject.toml: an installed 9.9.9 reads 9.9.9 everywhere.
    assert qc.__version__ == importlib.metadata.version("qc-mujoco")
    assert _version_seen('return "9.9.9"') == ["9.9.9", "9.9.9", "qc-mujoco 9.9.9"]


def test_a_source_checkout_without_metadata_reads_pyproject():
    # Never installed, only on sys.path: no metadata; the version is pyproject.toml's.
    with open(ROOT / "pyproject.toml", "rb") as f:
        declared = tomllib.load(f)["project"]["version"]
    seen = _version_seen("raise importlib.metadata.PackageNotFoundError(name)")
    assert seen == [declared, declared, f"qc-mujoco {declared}"]


def test_on_result_sees_the_graded_run_before_the_cache_stores_it(tmp_path):
    from qc_mujoco.pipeline import cache as run_cache

    seen = []

    def hand_over(result):  # qc-mujoco run hands it to its recording's writer here
        seen.append((result, run_cache.info(tmp_path).entries))

    result = qc.run("ev", "pothole", duration=0.5, cache=tmp_path, on_result=hand_over)
    assert len(seen) == 1 and seen[0][1] == 0  # not yet stored
    assert run_cache.info(tmp_path).entries == 1 and seen[0][0].comparison == result.comparison
    again = qc.run("ev", "pothole", duration=0.5, cache=tmp_path, on_result=hand_over)
    assert again.cached and seen[1][0].cached  # a run read back is handed over too
