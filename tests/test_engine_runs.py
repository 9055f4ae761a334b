"""Engines through `qc-mujoco run`, qc.run, sweeps and the run cache (issue 18): bad engine and
precision names and missing extras are one-line errors (exit 2) wherever jax and warp are
absent or present; with MJX installed, the same run through every entry point.

The MJX tests skip without jax and mujoco-mjx. They share one run, the default pothole (0.5 m/s)
in RK4 at 0.25 ms for 2 s (across both edges of the hole), with test_engines.py, so MJX compiles
it once per process (30-60 s on 2 CPU cores). The CLI runs in this process (cli.main) to share it.
"""

import dataclasses
import importlib.metadata
import json

import numpy as np
import pytest

import qc_mujoco as qc
from qc_mujoco import cli
from qc_mujoco.errors import QcError
from qc_mujoco.grading.compare import DISPLACEMENTS
from qc_mujoco.pipeline import cache, runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim import engines
from qc_mujoco.analyses.sweep import driver
from qc_mujoco.analyses.sweep.spec import parse_spec
from qc_mujoco.analyses.sweep.store import ResultStore

RUN = dict(duration=2.0, integrator="RK4", timestep=2.5e-4)  # test_engines.DEFAULT_RK4
CLI_RUN = ["run", "--scenario", "pothole", "--duration", "2", "--integrator", "RK4",
           "--timestep", "0.00025", "--no-recording", "--no-advice", "--no-cache"]


def _error_line(capsys, argv) -> str:
    assert cli.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


@pytest.mark.parametrize("options, message", [
    (["--engine", "warpx"], "unknown engine 'warpx'; available: mujoco, mjx, warp"),
    (["--precision", "float16"], "unknown precision 'float16'; available: float64, float32"),
    (["--precision", "float32"], "unknown precision for engine 'mujoco' 'float32'; available: float64"),
])
def test_cli_bad_engine_or_precision_is_one_line_exit_2(capsys, options, message):
    assert message in _error_line(capsys, CLI_RUN + options)


def test_cli_missing_extra_is_one_line_exit_2(capsys, monkeypatch):
    monkeypatch.setattr(type(engines.ENGINES["mjx"]), "available", lambda self: False)
    assert "engine 'mjx' needs jax and mujoco-mjx: install with pip install -e '.[mjx]'" in _error_line(
        capsys, CLI_RUN + ["--engine", "mjx"])


def test_api_checks_engine_before_any_work(monkeypatch):
    monkeypatch.setattr(runner, "prepare", lambda *a, **k: pytest.fail("prepared a run"))
    with pytest.raises(QcError, match="^unknown engine 'nope'; available: mujoco, mjx, warp$"):
        qc.run("ev", "pothole", engine="nope")
    with pytest.raises(QcError, match="^unknown precision for engine 'mujoco' 'float32'"):
        qc.run("ev", "pothole", precision="float32")
    monkeypatch.setattr(type(engines.ENGINES["warp"]), "available", lambda self: False)
    with pytest.raises(QcError, match="^engine 'warp' needs mujoco-warp and warp-lang"):
        qc.run("ev", "pothole", engine="warp")


def test_sweep_spec_naming_an_uninstalled_engine_fails_before_any_run(tmp_path, monkeypatch):
    monkeypatch.setattr(type(engines.ENGINES["mjx"]), "available", lambda self: False)
    spec = parse_spec('scenario = "pothole"\n[grid]\nengine = ["mujoco", "mjx"]\n')
    with pytest.raises(QcError, match=r"run 1 \(engine=mjx\): engine 'mjx' needs jax and mujoco-mjx"):
        driver.check(spec, tmp_path / "sweep", create=False)
    assert not (tmp_path / "sweep").exists()
    with pytest.raises(QcError, match="grid.engine: unknown engine 'pyx'; available: mujoco, mjx, warp"):
        parse_spec('scenario = "pothole"\n[grid]\nengine = ["mujoco", "pyx"]\n')
    with pytest.raises(QcError, match="fixed.precision: unknown precision 'half'"):
        parse_spec('scenario = "pothole"\n[fixed]\nprecision = "half"\n')


@dataclasses.dataclass(frozen=True)
class _Stub:
    """An engine that is always installed, for keys only (it simulates nothing)."""
    name: str = "stub"
    precisions: tuple = ("float64", "float32")
    requires: str = "nothing"

    def version(self):
        return "1.0"

    def device(self):
        return "cpu"

    def available(self):
        return True


def test_run_key_covers_engine_and_precision(monkeypatch):
    monkeypatch.setitem(engines.ENGINES, "stub", _Stub())
    sc = scenarios.make("road_step", duration=0.05)
    prepared = runner.prepare("ev", sc)
    c = cache.run_key("ev", sc, prepared)
    assert c == cache.run_key("ev", sc, prepared, engine="mujoco", precision="float64")  # the defaults
    stub = cache.run_key("ev", sc, prepared, engine="stub")
    assert len({c, stub, cache.run_key("ev", sc, prepared, engine="stub", precision="float32")}) == 3
    monkeypatch.setattr(_Stub, "version", lambda self: "2.0")
    assert cache.run_key("ev", sc, prepared, engine="stub") != stub  # another version of the engine


def test_c_provenance_names_the_engine():
    r = qc.run("ev", "road_step", duration=0.05)
    assert {k: r.provenance[k] for k in ("engine", "engine_version", "device", "precision")} == {
        "engine": "mujoco", "engine_version": r.provenance["mujoco"], "device": "cpu", "precision": "float64"}


@pytest.fixture(scope="module")
def mjx():
    pytest.importorskip("jax")
    pytest.importorskip("mujoco.mjx")
    return engines.get("mjx")


def test_cli_run_mjx_prints_a_verdict_and_its_provenance(mjx, capsys):
    status = cli.main(CLI_RUN + ["--engine", "mjx", "--precision", "float64", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["verdict"] in ("pass", "fail") and status == (0 if out["verdict"] == "pass" else 1)
    prov = out["provenance"]
    assert prov["engine"] == "mjx" and prov["precision"] == "float64"
    assert prov["engine_version"] == importlib.metadata.version("mujoco-mjx")
    assert prov["device"].startswith("cpu")
    assert prov["error_budget_twin"] in ("exact", "mjx")


def test_qc_run_mjx_equals_c_and_is_graded_alike(mjx):
    c, x = qc.run("ev", "pothole", **RUN), qc.run("ev", "pothole", engine="mjx", **RUN)
    # Issue 18's target: measured 7.5e-9 m (the wheel at the far edge; see test_engines.py).
    worst = max(float(np.max(np.abs(x.engine.channels[n] - c.engine.channels[n]))) for n in DISPLACEMENTS)
    assert worst < 1e-8
    assert x.verdict == c.verdict
    for name in DISPLACEMENTS:
        assert x.comparison.channels[name].nrmse == pytest.approx(c.comparison.channels[name].nrmse, rel=1e-4)
    assert (x.provenance["engine"], c.provenance["engine"]) == ("mjx", "mujoco")


def test_sweep_with_an_engine_axis_writes_a_row_per_engine(mjx, tmp_path):
    spec = parse_spec('scenario = "pothole"\n[grid]\nengine = ["mujoco", "mjx"]\n[fixed]\n'
                      + "".join(f"{k} = {v!r}\n".replace("'", '"') for k, v in RUN.items()))
    # workers=1: in this process; JAX, already running here, must not be forked (it is multithreaded).
    driver.run_sweep(spec, tmp_path / "sweep", workers=1, progress=False)
    rows = {r["engine"]: r for r in ResultStore(tmp_path / "sweep").read().to_pylist()}
    assert set(rows) == {"mujoco", "mjx"}
    assert all(r["status"] == "ok" for r in rows.values()), [r["error"] for r in rows.values()]
    assert rows["mjx"]["body_disp_nrmse"] == pytest.approx(rows["mujoco"]["body_disp_nrmse"], rel=1e-4)


def test_text_report_names_an_engine_other_than_mujoco_c():
    from qc_mujoco.fileio.summary import format_run

    result = qc.run("ev", "pothole", duration=0.2)
    assert format_run(result).splitlines()[0].endswith("Euler at 0.00025 s")  # C: the header as ever
    mjx = {**result.provenance, "engine": "mjx", "engine_version": "4.1.0", "precision": "float32",
           "device": "cpu (cpu)"}
    header = format_run(dataclasses.replace(result, provenance=mjx)).splitlines()[0]
    assert header.endswith("Euler at 0.00025 s, in mjx 4.1.0 (float32, cpu (cpu))"), header
