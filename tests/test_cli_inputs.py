"""Inputs that would give a wrong diagnosis or exhaust the machine are refused up front:
the tyre compressed through the wheel, signals below the round-off floor, runs needing more
memory than allowed; messages name only options that exist; the divergence hint works."""

import re

import pytest

from linear_ref import EV
from qc_mujoco.sim import engine
from qc_mujoco.fileio import resources
from qc_mujoco.scenario import scenarios
from qc_mujoco.cli import build_parser, main
from qc_mujoco.errors import QcError

STATIC_TYRE = EV.static_deflections["tyre"]  # m, 0.0236 for the EV


@pytest.fixture
def no_simulation(monkeypatch):
    monkeypatch.setattr(engine, "run_batch", lambda *a, **k: pytest.fail("simulated an input that is refused"))


def test_force_through_the_tyre_is_refused_before_the_run(capsys, no_simulation):
    assert main(["run", "--scenario", "force_step", "--target", "wheel", "--force=-4e4", "--no-recording"]) == 2
    err = capsys.readouterr().err
    assert "the tyre would be compressed by" in err and "beyond the wheel radius 0.31 m" in err
    assert err.count("\n") == 1


@pytest.mark.parametrize("target", ["seat", "body", "wheel"])
def test_tyre_limit_against_the_static_closed_form(target):
    # At rest under a steady force F the tyre carries |F| more: its compression settles at
    # static + |F| / k_tyre whatever mass F acts on, so a force taking that past the radius
    # must be refused, whatever the overshoot on the way.
    through = -1.01 * (EV.wheel_radius - STATIC_TYRE) * EV.k_tyre
    with pytest.raises(QcError, match="the tyre would be compressed"):
        scenarios.check_tyre(scenarios.make("force_step", target=target, force=through), EV)
    # A quarter of that (a peak below twice the settled value leaves a margin of 2) is fine.
    scenarios.check_tyre(scenarios.make("force_step", target=target, force=through / 4), EV)


@pytest.mark.parametrize("args, message", [
    (["--scenario", "road_step", "--height", "1e-300"], "height must be at least 1e-06 m in magnitude, got 1e-300"),
    (["--scenario", "sine", "--height", "5e-7"], "height (amplitude) must be at least 1e-06 m"),
    (["--scenario", "force_step", "--force", "-1e-4"], "force must be at least 0.001 N in magnitude"),
    (["--scenario", "pothole", "--depth", "1e-9"], "depth must be at least 1e-06 m"),
    (["--scenario", "bump", "--height", "1e-8"], "height must be at least 1e-06 m"),
])
def test_signals_below_the_round_off_floor_are_refused(args, message, capsys, no_simulation):
    assert main(["run", "--no-recording", *args]) == 2
    assert message in capsys.readouterr().err


def test_floor_values_themselves_are_accepted():
    assert scenarios.make("road_step", height=scenarios.SIGNAL_FLOOR_M).options["height"] == 1e-6
    assert scenarios.make("force_step", force=-scenarios.SIGNAL_FLOOR_N).options["force"] == -1e-3


def _run_options() -> set:
    sub = next(a for a in build_parser()._actions if hasattr(a, "choices") and isinstance(a.choices, dict))
    return set(sub.choices["run"]._option_string_actions)


@pytest.mark.parametrize("name", sorted(scenarios.SCENARIOS))
def test_option_messages_name_only_options_that_exist(name):
    # Give every option the scenario does not take: the message lists them and what it takes.
    everything = {"speed": 1.0, "depth": 0.1, "length": 1.0, "height": 0.01, "target": "body", "force": -1.0,
                  "frequency": 1.0, "ramp": 0.0, "representation": "boxes", "road_class": "C", "seed": 0,
                  "road": "r.csv", "road_offset": 0.0}
    unused = {k: v for k, v in everything.items() if k not in scenarios.SCENARIOS[name]}
    with pytest.raises(QcError) as exc:
        scenarios.make(name, **unused)
    flags = set(re.findall(r"--[a-z][a-z-]*", str(exc.value)))
    assert flags and flags <= _run_options(), flags - _run_options()
    assert "--representation" not in str(exc.value) and "--road_class" not in str(exc.value)


def test_divergence_hint_names_a_timestep_that_runs(capsys):
    assert main(["run", "--scenario", "road_step", "--integrator", "Euler", "--timestep", "0.05",
                 "--no-recording"]) == 2
    err = capsys.readouterr().err
    hint = re.search(r"--timestep (\S+) runs without diverging", err)
    assert "diverged" in err and hint, err
    assert main(["run", "--scenario", "road_step", "--integrator", "Euler", "--timestep", hint.group(1),
                 "--no-recording"]) in (0, 1)  # it runs: a verdict, not an error


def test_a_run_needing_too_much_memory_is_refused_naming_the_option(capsys, no_simulation):
    # The case: 3,000,000 steps at 0.2 ms, measured at a 5.3 GB peak with a 1.1 GB recording.
    assert main(["run", "--scenario", "iso_road", "--duration", "600", "--speed", "8", "--timestep", "0.0002",
                 "--rrd", "/tmp/x.rrd"]) == 2
    err = capsys.readouterr().err
    assert "--max-memory GB" in err and "3,000,000 steps" in err and err.count("\n") == 1
    # Against the float64 recording as measured (resources' docstring): iso_road --speed 8
    # --duration 100, 500,000 steps, peak 1509 MB, file 273.9 MB.
    est = resources.estimate(scenarios.make("iso_road", duration=100, speed=8), 2e-4)
    assert 1.509e9 <= est.peak_bytes <= 1.3 * 1.509e9  # errs high, not by much
    assert 273.9e6 <= est.recording_bytes <= 2 * 273.9e6  # bounded by the budget, 10 MB per 10,000 samples
    # ... and without a recording: 200,000 and 500,000 steps peaked at 739 MB and 969 MB.
    for duration, measured in ((40, 739e6), (100, 969e6)):
        plain = resources.estimate(scenarios.make("iso_road", duration=duration, speed=8), 2e-4, recording=False)
        assert measured <= plain.peak_bytes <= 1.3 * measured
    resources.check(resources.estimate(scenarios.make("iso_road", duration=600, speed=8), 2e-4), limit_gb=100)


def test_default_runs_are_well_inside_the_memory_limit():
    for name in scenarios.SCENARIOS:
        if name == "road":
            continue  # needs a file
        sc = scenarios.make(name)
        resources.check(resources.estimate(sc, sc.timestep), limit_gb=resources.DEFAULT_LIMIT_GB / 2)


def test_road_height_through_a_soft_tyre_is_refused(capsys, no_simulation):
    # A soft tyre sinks 0.245 m under the EV's 2943 N (k_tyre 12 kN/m). The road step is
    # there at t = 0 (zero-order hold) before the wheel has moved: the compression is then
    # exactly static + 0.1 m = 0.345 m, past the 0.31 m radius.
    soft = EV.replace(k_tyre=12_000.0)
    assert soft.static_deflections["tyre"] + 0.1 > soft.wheel_radius
    with pytest.raises(QcError, match=r"compressed by 0\.345 m at t = 0 s"):
        scenarios.check_tyre(scenarios.make("road_step", height=0.1), soft)
    assert main(["run", "--scenario", "road_step", "--set", "k_tyre=12000", "--no-recording"]) == 2
    assert "beyond the wheel radius" in capsys.readouterr().err
