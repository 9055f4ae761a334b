"""A bump that throws the tyre off the road gets its default step from flight times (issue 17):
at the NRMSE rule's 250 us the EV's landing after a 67 mm x 0.32 m bump at 7 m/s (on its default
boxes) comes 2.63 ms late (allowed 1.16 ms), at 125 us 0.76 ms (0.66), while its default 51 us and
31.25 us land on time; the default must give the verdict a finer run gives
(benchmarks/bump_flights.py measured the cap)."""

import math

import pytest

import qc_mujoco as qc
from qc_mujoco.scenario import defaults

LAUNCHER = dict(speed=6.97720296920615, height=0.06718917313462706, length=0.31924413072327185)


def test_a_launching_bump_gets_the_flight_cap_and_a_low_one_does_not(monkeypatch):
    launcher = qc.make_scenario("bump", **LAUNCHER)
    low = dict(speed=20.9, height=0.014, length=0.77)  # crest 204 m/s^2 but under the tyre's deflection
    t, v = LAUNCHER["length"] / LAUNCHER["speed"], LAUNCHER["speed"]
    k, b, c, _ = defaults.FLIGHT_RULE
    assert launcher.timestep == pytest.approx(k * (t / 0.01) ** b * (v / 10) ** -c, rel=5e-3)  # 3 digits
    low_step = qc.make_scenario("bump", **low).timestep
    assert low_step == pytest.approx(defaults.STEP_RULES["bump"][0] * 1.4 ** 0.40 * 2.09 ** -0.50, rel=5e-3)
    monkeypatch.setattr(defaults, "LAUNCH_HEIGHT", math.inf)  # no bump launches
    assert qc.make_scenario("bump", **LAUNCHER).timestep == 2.5e-4  # the NRMSE rule's cap
    assert qc.make_scenario("bump", **low).timestep == low_step  # the low bump never had the cap


def test_the_default_lands_on_time_as_a_finer_step_does():
    sc = qc.make_scenario("bump", **LAUNCHER)
    assert sc.representation == "boxes"
    uncapped = qc.run("ev", sc, integrator="Euler", timestep=2.5e-4)  # the NRMSE rule's step: lands late
    assert [what for what, *_ in uncapped.comparison.flights.late_events] == ["landing"]
    default = qc.run("ev", sc)
    finer = qc.run("ev", sc, integrator="Euler", timestep=3.125e-5)
    for r in (default, finer):
        flights = r.comparison.flights
        assert flights.graded_flights == 1 and flights.agree, flights.late_events
        assert r.verdict == "pass"
