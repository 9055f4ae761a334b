"""A spring too stiff for the integrator at the run's timestep is refused at once, in one
line naming the spring, its natural period and the timestep it needs (``--set
k_tyre=1e300`` took 20-30 s to end in "MuJoCo diverged"); nothing the testbed ships or its
tests run is refused; and what is refused does diverge in MuJoCo."""

import math
import re

import numpy as np
import pytest

import qc_mujoco as qc
from linear_ref import EV, ICE, PRESETS
from qc_mujoco.sim import engine, model
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.cli import main
from qc_mujoco.errors import DivergenceError

TREAD = 0.1  # kg, the engine's tread (model.TREAD_MASS), under the tyre spring on terrain


@pytest.fixture
def no_simulation(monkeypatch):
    monkeypatch.setattr(engine, "run_batch", lambda *a, **k: pytest.fail("simulated a run that is refused"))


def test_the_issues_tyre_is_refused_in_one_line_before_any_simulation(capsys, no_simulation):
    assert main(["run", "--set", "k_tyre=1e300", "--no-recording"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    # The period it states is the tread's on the tyre spring, 2 pi sqrt(m / k), worked out here.
    period = 2 * math.pi * math.sqrt(TREAD / 1e300)
    stated = re.search(r"k_tyre = 1e\+300 N/m on the tread \(0.1 kg\) has a natural period of (\S+) s", err)
    assert stated, err
    assert float(stated.group(1)) == pytest.approx(period, rel=1e-2)  # printed to 3 digits
    # The default pothole: RK4 at 0.25 ms, 6.7 s; no timestep the testbed allows (1e7 steps) runs it.
    assert "Euler cannot be stable at timestep 0.00025 s" in err  # the default pothole's setting
    assert "smaller than the testbed allows for 6.7 s (at most 1e+07 steps): use a softer k_tyre" in err


def test_the_api_refuses_it_too_naming_the_timestep_that_would_do(no_simulation):
    # 1e9 N/m on the 0.1 kg tread: omega = 1e5 rad/s; RK4 needs dt omega <= 2.96, dt < 2.96e-5 s;
    # the pothole's default, semi-implicit Euler, dt omega < 2: dt < 2e-5 s.
    with pytest.raises(qc.QcError, match=r"k_tyre = 1e\+09 N/m on the tread .* needs a timestep below 2.96e-05 s "
                                         r"\(--timestep\)$"):
        qc.run("ev", "pothole", params={"k_tyre": 1e9}, integrator="RK4")
    with pytest.raises(qc.QcError, match=r"Euler cannot be stable .* needs a timestep below 2e-05 s \(--timestep\)$"):
        qc.run("ev", "pothole", params={"k_tyre": 1e9})
    # A light seat is as stiff: k_seat on m_seat = 1e-12 kg.
    with pytest.raises(qc.QcError, match=r"k_seat = 176280 N/m on m_seat \(1e-12 kg\).*or a heavier m_seat$"):
        qc.run("ev", "road_step", params={"m_seat": 1e-12})


def test_rk4_limit_is_the_edge_of_its_stability_region():
    # The region |R(z)| <= 1 of R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, on a grid: it reaches
    # 2 sqrt 2 on the imaginary axis and no further than RK4_LIMIT anywhere (grid step 2e-3).
    from qc_mujoco.sim.stiffness import RK4_LIMIT

    x, y = np.meshgrid(np.linspace(-3.2, 0.2, 1701), np.linspace(0.0, 3.2, 1601))
    z = x + 1j * y
    inside = np.abs(1 + z + z**2 / 2 + z**3 / 6 + z**4 / 24) <= 1
    assert np.abs(z[inside]).max() == pytest.approx(RK4_LIMIT, abs=5e-3)
    assert np.abs(z[inside & (np.abs(x) < 1e-9)]).max() == pytest.approx(2 * math.sqrt(2), abs=2e-3)


@pytest.mark.parametrize("c_over_m", [0.0, 50.0, 5000.0])
def test_semi_implicit_limit_against_the_step_map(c_over_m):
    # The semi-implicit step (velocity with the damping implicit, then the position from it)
    # of m x'' + c x' + k x = 0 is a 2x2 map; its spectral radius crosses 1 at the timestep
    # largest_timestep gives.
    from qc_mujoco.sim.stiffness import SpringMass, largest_timestep

    pair = SpringMass("k", 1e6, "m", 1.0, c_over_m)  # omega = 1000 rad/s
    limit = largest_timestep(pair, "implicitfast")

    def radius(dt):
        a, b = dt * dt * pair.k / pair.m, dt * pair.c / pair.m
        step = np.array([[1 - a / (1 + b), 1 / (1 + b)], [-a / (1 + b), 1 / (1 + b)]])  # (x, dt v) -> next
        return np.abs(np.linalg.eigvals(step)).max()

    assert radius(0.999 * limit) <= 1 + 1e-12 < radius(1.001 * limit)
    assert largest_timestep(pair, "discrete") == math.inf  # the discrete integrator has none


def _all_settings():
    """(vehicle, scenario, integrator, timestep) of the testbed's runs at their largest steps:
    each scenario's default, validate's kinematic ladder (2 ms) and contact ladder (1 ms),
    the settings study (1 ms, RK4 / implicitfast / Euler) and the divergence tests (Euler, 50 ms)."""
    for vehicle in PRESETS:
        for name in scenarios.SCENARIOS:
            if name == "road":
                continue
            sc = scenarios.make(name, duration=1.0)
            for integrator in model.INTEGRATORS:
                steps = {sc.timestep, 1e-3} | ({2e-3} if sc.kinematic else set())
                for dt in steps:
                    yield vehicle, sc, integrator, dt
        yield vehicle, scenarios.make("road_step"), "Euler", 0.05


def test_nothing_the_testbed_ships_or_its_tests_run_is_refused():
    from qc_mujoco.sim.stiffness import check_stiffness

    variants = [None, {"k_tyre": 12_000.0}, {"bump_clearance": 0.02, "rebound_clearance": 0.03, "k_stop": 2e5},
                {"m_wheel": 60.0, "k_susp": 51234.0, "c_tyre": 120.0}, {"k_susp": 3e4}, {"k_susp": 6e4}]
    checked = 0
    for vehicle, sc, integrator, dt in _all_settings():
        for overrides in variants if dt < 0.05 else [None]:  # the divergence tests run the presets
            params = runner.resolve_params(vehicle, overrides)
            check_stiffness(params, integrator=integrator, timestep=dt, kinematic=sc.kinematic, duration=sc.duration)
            checked += 1
    assert checked > 500


@pytest.mark.parametrize("integrator, kinematic", [("RK4", True), ("RK4", False), ("Euler", True),
                                                   ("implicitfast", False)])
def test_what_is_refused_does_diverge_in_mujoco(integrator, kinematic, monkeypatch):
    # 20% past the limit on the stiffest pair (k_tyre on the wheel on the kinematic road, on the
    # tread on terrain), the check switched off: MuJoCo diverges within the run. The runs
    # measured diverge from 1.04x (kinematic, RK4, 0.5 s) and 0.99x (terrain, RK4, 0.8 s).
    from qc_mujoco.sim import stiffness

    dt = 1e-3 if kinematic else 2.5e-4
    sc = scenarios.make("road_step", duration=0.5) if kinematic else scenarios.make("pothole", speed=5.0, duration=0.8)
    mass = EV.m_wheel if kinematic else TREAD
    damping = EV.c_susp + EV.c_tyre if kinematic else EV.c_tyre  # on that mass
    limit = stiffness.RK4_LIMIT if integrator == "RK4" else 2 * math.sqrt(1 + dt * damping / (2 * mass))
    params = EV.replace(k_tyre=(1.2 * limit / dt) ** 2 * mass)  # dt omega = 1.2x the limit
    with pytest.raises(qc.QcError, match="cannot be stable"):
        runner.prepare("ev", sc, params=params, integrator=integrator, timestep=dt)
    monkeypatch.setattr(runner, "check_stiffness", lambda *a, **k: None)
    with pytest.raises(DivergenceError):
        engine.run_batch([runner.prepare("ev", sc, params=params, integrator=integrator, timestep=dt)], nthread=1)


def test_just_inside_the_limit_is_not_refused():
    # The ICE's tyre at 0.9x the RK4 limit on the kinematic road: checked, not refused.
    from qc_mujoco.sim.stiffness import RK4_LIMIT, check_stiffness

    k = (0.9 * RK4_LIMIT / 1e-3) ** 2 * ICE.m_wheel
    check_stiffness(ICE.replace(k_tyre=k), integrator="RK4", timestep=1e-3, kinematic=True)
    with pytest.raises(qc.QcError):
        check_stiffness(ICE.replace(k_tyre=k / 0.81 * 1.01), integrator="RK4", timestep=1e-3, kinematic=True)
