"""``qc-mujoco study engines``: the reducer on synthetic rows, the quick study with MuJoCo C end to
end, and bad input (one line, exit 2, nothing written)."""

import json
import math

import pytest

from qc_mujoco.analyses.studies import engines as study
from qc_mujoco.cli import study as study_cmd
from qc_mujoco.grading import compare
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim import engines as registry


def _row(engine, precision, dt, case, nrmse, *, cost=0.1, missed=0, carriage=1e-6, status="ok"):
    row = {"engine": engine, "precision": precision, "integrator": "Euler", "timestep_s": dt, "case": case,
           "status": status}
    if status != "ok":
        return {**row, "error": "DivergenceError: boom"}
    return {**row, "worst_displacement_nrmse": nrmse, "flights_missed_flights_count": float(missed),
            "flights_lift_off_time_error_s": 2e-4, "flights_landing_time_error_s": math.nan,
            "carriage_error_m": carriage, "cost_s_per_s": cost}


ROWS = [
    _row("mujoco", "float64", 5e-4, "a", 0.004, cost=0.02),
    _row("mujoco", "float64", 5e-4, "b", 0.03, cost=0.04),
    _row("mujoco", "float64", 2.5e-4, "a", 0.002, cost=0.04),
    _row("mujoco", "float64", 2.5e-4, "b", 0.008, cost=0.08),
    _row("mjx", "float64", 5e-4, "a", 0.004, cost=2.0),
    _row("mjx", "float64", 5e-4, "b", 0.03, cost=2.0),
    _row("mjx", "float64", 2.5e-4, "a", 0.002, cost=4.0),
    _row("mjx", "float64", 2.5e-4, "b", 0.008, cost=4.0),
    _row("mjx", "float32", 5e-4, "a", 0.005, cost=1.0, carriage=8e-4, missed=1),
    _row("mjx", "float32", 5e-4, "b", 0.0, status="failed"),
    _row("mjx", "float32", 2.5e-4, "a", 0.003, cost=2.0, carriage=5e-4),
    _row("mjx", "float32", 2.5e-4, "b", 0.009, cost=3.0, carriage=6e-4),
]
SPEED = [{"engine": "mujoco", "precision": "float64", "device": "cpu", "batch": 64, "world_steps_per_s": 6e4},
         {"engine": "mjx", "precision": "float64", "device": "cpu (cpu)", "batch": 64,
          "world_steps_per_s": 2e4}]


def test_settings_worst_over_cases_mean_cost_and_failures():
    found = {(s.engine, s.precision, s.timestep): s for s in study.settings_of(ROWS)}
    assert len(found) == 6
    c = found["mujoco", "float64", 2.5e-4]
    assert (c.error, c.cost, c.failed) == (0.008, pytest.approx(0.06), 0)
    assert math.isnan(c.landing_error_s) and c.lift_off_error_s == 2e-4  # no landing graded: nan, not 0
    broken = found["mjx", "float32", 5e-4]
    assert (broken.error, broken.failed, broken.flights_missed, broken.cost) == (math.inf, 1, 1, 1.0)


def test_front_drops_dominated_and_failed_settings():
    front = study.fronts(study.settings_of(ROWS))
    assert [s.label() for s in front["mujoco"]] == ["float64 Euler 0.5 ms", "float64 Euler 0.25 ms"]
    # float32 at 0.25 ms (cost 2.5, 0.9%) sits between float64's two; float32 at 0.5 ms, the
    # cheapest, failed a run (error inf) and is off the front.
    assert [s.label() for s in front["mjx"]] == ["float64 Euler 0.5 ms", "float32 Euler 0.25 ms",
                                                 "float64 Euler 0.25 ms"]


def test_findings_state_the_numbers():
    text = study.findings(study.settings_of(ROWS), SPEED, {"warp": "not installed: pip install -e '.[warp]'"})
    assert ("mujoco float64: the largest timestep within 1%: Euler at 0.25 ms (0.8%); the cheapest such "
            "setting float64 Euler 0.25 ms costs 0.06 s per simulated s.") in text
    assert any(t.startswith("mjx float32: the largest timestep within 1%: Euler at 0.25 ms (0.9%)")
               for t in text)
    f32 = next(t for t in text if t.startswith("float32 (mjx"))
    # One pair (0.25 ms) without a failed run: carriage 0.6 mm against 0.001 mm, NRMSE +0.1 points.
    assert "against mjx float64 at the same settings, 1)" in f32 and "up to 0.6 mm" in f32
    assert "(float64: 0.001 mm)" in f32 and "at most +0.1 percentage points" in f32
    assert "1 float32 runs failed" in f32
    assert ("mjx float64, batch of 64: 2e+04 world-steps per s, 0.333x MuJoCo C's (6e+04) on "
            "cpu (cpu).") in text
    assert "warp: skipped, not installed: pip install -e '.[warp]'." in text


def test_default_selection_lists_what_is_not_installed():
    chosen, skipped = study.load(quick=False)
    assert ("mujoco", "float64") in chosen
    for name, impl in registry.ENGINES.items():
        if not impl.available():
            assert skipped[name] == f"not installed: pip install -e '.[{name}]'"
        elif name != "warp":
            assert {p for n, p in chosen if n == name} == set(impl.precisions)


def test_quick_with_mujoco_end_to_end(tmp_path, capsys):
    out = tmp_path / "study"
    argv = ["engines", "--quick", "--engines", "mujoco", "--out", str(out), "--cache",
            str(tmp_path / "cache"), "--workers", "1", "--no-progress"]
    assert study_cmd.main(argv) == 0
    md = (out / "report" / "report.md").read_text()
    assert "## mujoco" in md and "## Batch throughput" in md
    assert (out / "report" / "front_mujoco.png").is_file()
    data = json.loads((out / "report" / "data.json").read_text())
    n = len(study.INTEGRATORS[True]) * len(study.TIMESTEPS[True]) * len(study.CASES[True])
    assert len(data["rows"]) == n and {r["status"] for r in data["rows"]} == {"ok"}
    assert [r["batch"] for r in data["throughput"]] == list(study.BATCHES[True])
    # A row is the runner's grading of that run, not a number of its own.
    dt = study.TIMESTEPS[True][0]
    row = next(r for r in data["rows"] if r["case"] == "pothole-5-100" and r["timestep_s"] == dt)
    scenario, opts = study.CASES[True]["pothole-5-100"]
    direct = runner.run(study.VEHICLE, scenarios.make(scenario, **opts), integrator="Euler", timestep=dt)
    assert row["worst_displacement_nrmse"] == pytest.approx(
        max(direct.comparison.channels[n].nrmse for n in compare.DISPLACEMENTS), rel=1e-12)


def test_mjx_float64_row_matches_mujoco_c():
    pytest.importorskip("jax")
    pytest.importorskip("mujoco.mjx")
    args = ("Euler", 2.5e-4, "short", "pothole", (("depth", 0.1), ("duration", 0.8), ("speed", 5.0)))
    c, mjx = (study.grade(e, registry.ENGINES[e].version(), "float64", *args) for e in ("mujoco", "mjx"))
    assert c["status"] == mjx["status"] == "ok" and mjx["device"].startswith(("cpu", "gpu"))
    # MJX float64 is C to ~1e-8 m where the tread lands (models/ENGINES.md); the study's quick
    # pothole measured NRMSEs 6e-7 apart. 1e-5 (0.001 points) is a thousandth of the 1% target.
    assert mjx["worst_displacement_nrmse"] == pytest.approx(c["worst_displacement_nrmse"], abs=1e-5)
    assert mjx["flights_missed_flights_count"] == c["flights_missed_flights_count"]


@pytest.mark.parametrize("argv, words", [
    (["engines", "--engines", "mujoco,mjxx"], ["mjxx", "mujoco"]),
    (["engines", "--engines", "mujoco,mujoco"], ["named twice"]),
    (["settings", "--engines", "mujoco"], ["--engines applies to study engines"]),
])
def test_bad_engines_is_one_line(tmp_path, capsys, argv, words):
    out = tmp_path / "new"
    assert study_cmd.main([*argv, "--out", str(out), "--no-cache"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and all(w in err for w in words) and not out.exists()


def test_existing_out_is_refused(tmp_path, capsys):
    (tmp_path / "mine.txt").write_text("keep")
    argv = ["engines", "--quick", "--engines", "mujoco", "--out", str(tmp_path), "--no-cache"]
    assert study_cmd.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not an empty folder" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine.txt"]


def test_named_engine_not_installed_is_one_line(tmp_path, capsys):
    missing = [name for name, impl in registry.ENGINES.items() if not impl.available()]
    if not missing:
        pytest.skip("every engine is installed")
    out = tmp_path / "new"
    assert study_cmd.main(["engines", "--engines", missing[0], "--out", str(out), "--no-cache"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"pip install -e '.[{missing[0]}]'" in err and not out.exists()
