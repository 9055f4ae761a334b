"""qc_mujoco.analyses.paper beyond the paper (its ride metrics and their window: test_ride.py):
lift-off times (the engine's, the exact reference's flights, the linear tyre's pull), a road
run graded against the exact contact reference, worker processes, the mass sweep's reuse of
the grid, and the conclusion."""

import dataclasses

import numpy as np
import pytest

import linear_ref
from linear_ref import PRESETS
from linear_ref.contact import Flight
from qc_mujoco.analyses import paper
from qc_mujoco.grading.ride import RideMetrics
from qc_mujoco.scenario import scenarios
from qc_mujoco.sim.model import VEHICLES
from qc_mujoco.standards import iso2631


def test_engine_lift_off_time_counts_real_flights_in_the_window():
    t = np.arange(10) * 0.1
    in_contact = np.array([1, 0, 0, 1, 0, 1, 1, 0, 0, 0], dtype=bool)
    gap = np.array([0, 1e-3, 2e-3, 0, 5e-5, 0, 0, 1e-3, 1e-3, 0])  # flight 2 is chatter (< 0.1 mm)
    assert paper.engine_lift_off_time(t, in_contact, gap) == pytest.approx(0.5)
    assert paper.engine_lift_off_time(t, in_contact, gap, start=0.2) == pytest.approx(0.4)  # from sample 2


def test_reference_lift_off_time_clips_the_flights_to_the_window():
    flights = (Flight(0.1, 0.3, 1e-3), Flight(0.5, 0.6, 1e-3), Flight(0.9, None, 1e-3))  # the last never lands
    got = paper.reference_lift_off_time(flights, start=0.2, end=1.0)
    # Independently: count a fine grid's samples that lie in a flight and in the window;
    # the count is off by at most one sample at each of the flights' 5 edges in the window.
    dt = 1e-6
    t = np.arange(0.0, 1.0, dt) + dt / 2
    airborne = np.zeros(t.size, dtype=bool)
    for f in flights:
        airborne |= (t >= f.lift_off_s) & (t < (1.0 if f.landing_s is None else f.landing_s))
    assert got == pytest.approx(np.count_nonzero(airborne & (t >= 0.2)) * dt, abs=5 * dt)
    assert paper.reference_lift_off_time((), start=0.0, end=1.0) == 0.0
    assert paper.reference_lift_off_time(flights[:1], start=0.35, end=1.0) == 0.0  # the flight is before it


def test_a_flying_road_is_graded_against_the_exact_reference():
    # Class D at 30 m/s: the exact reference's tyre leaves the road within 1.5 s of seed 0
    # (3 flights, measured). The run is graded (pass or fail, never 'nonlinear') against
    # the contact reference, and its lift-off time is the exact reference's own flights.
    spec = paper.RoadCaseSpec("ev", "D", 30.0, 1.5, 0)
    case = paper.run_road_case(spec)
    assert case.verdict in ("pass", "fail") and case.reference_model == "contact"
    assert case.reference_flights > 0 and case.verdict_reason
    # Independently of the flights' root finding: the exact reference's in_contact on the
    # run's grid, counted from the window's start; each flight edge is located within its
    # sample interval, so the two agree to one sample per edge.
    scenario = scenarios.make("iso_road", road_class="D", speed=30.0, seed=0, duration=1.5)
    t = scenario.time_grid(case.timestep)
    ref = linear_ref.simulate_contact(PRESETS["ev"], t, road=scenario.inputs(t, PRESETS["ev"].wheel_radius).road)
    off = np.count_nonzero(~ref.in_contact & (t >= case.start_s)) * case.timestep
    assert case.reference.lift_off_s > 0.0
    assert case.reference.lift_off_s == pytest.approx(off, abs=2 * len(ref.flights) * case.timestep)
    # The linear model follows the exact reference until the first lift-off, when its tyre
    # force passes minus the static load: where the exact reference flies, it pulls.
    assert case.linear is not None and case.linear.lift_off_s > 0.0
    assert 0.0 <= case.linear_max_nrmse < 1.0


def test_worker_processes_give_the_same_numbers():
    # MuJoCo and the reference are deterministic: two worker processes must reproduce the
    # serial results exactly. 1 s of road keeps the two spawned interpreters the main cost.
    from qc_mujoco.pipeline.executor import CLUSTER_START_S, Task, run_tasks

    specs = [paper.RoadCaseSpec(vehicle=v, road_class="A", speed=20.0, duration=1.0, seed=0) for v in VEHICLES]
    tasks = [Task("qc_mujoco.analyses.paper.roads:run_road_case", (s,), s.vehicle, CLUSTER_START_S) for s in specs]
    serial = run_tasks(tasks, workers=1, cache=False, progress=False).results
    parallel = run_tasks(tasks, workers=2, cache=False, progress=False).results
    for a, b in zip(serial, parallel):
        assert (a.vehicle, a.engine, a.reference, a.verdict) == (b.vehicle, b.engine, b.reference, b.verdict)
        assert (a.linear, a.linear_max_nrmse, a.linear_valid) == (b.linear, b.linear_max_nrmse, b.linear_valid)


def test_sweep_reuses_the_grid_at_the_cars_own_masses():
    cfg = dataclasses.replace(paper.QUICK, road_classes=("C",), speeds=(20.0,), road_duration=1.0,
                              sweep_masses=(40.0, 50.0), sweep_reference_masses=(40.0,), sweep_vehicles=("ice",))
    a = paper.analyse(cfg, workers=1)
    roads, sweep = a.roads, a.sweep
    grid_ice = next(c for c in roads if c.vehicle == "ice")
    assert sweep.from_grid == (True, False)
    assert sweep.cases[0] is grid_ice and sweep.new_cases == [sweep.cases[1]]
    assert sweep.cases[1].m_wheel == 50.0
    # The reference line at 40 kg: the same simulation on the same grid and road as the
    # grid's reference, so the same numbers to rounding.
    line = sweep.reference_line["ice"]
    for key in paper.SWEEP_METRICS:
        if key != "lift_off_s":
            assert getattr(line, key)[0] == pytest.approx(getattr(grid_ice.reference, key), rel=1e-9), key
    assert line.lift_off_s[0] == grid_ice.reference.lift_off_s
    # Every sweep run is graded against the exact contact reference (no 'nonlinear').
    assert all(c.verdict in ("pass", "fail") and c.reference_model == "contact" for c in sweep.cases)


def _case(vehicle, road_class, speed, a_w_engine, a_w_reference, verdict, *, linear_valid=True, a_w_linear=None):
    def metrics(a_w):
        return RideMetrics(a_w=a_w, crest_factor=3.0, vdv=0.0, vdv_needed=False,
                                 reaction=iso2631.comfort_reaction(a_w), dtl_ratio=0.1, lift_off_s=0.0,
                                 susp_peak_m=0.01, susp_rms_m=0.005)
    return paper.RoadCase(vehicle=vehicle, road_class=road_class, speed=speed, m_wheel=40.0, m_body=110.0,
                          engine=metrics(a_w_engine), reference=metrics(a_w_reference), verdict=verdict,
                          max_nrmse=0.0, timestep=2e-4, start_s=0.0, wall_s=0.0, linear_valid=linear_valid,
                          linear=metrics(a_w_reference if a_w_linear is None else a_w_linear))


def test_conclusion_flags():
    checks, constants = paper.bode_checks(paper.bode()), paper.derived_constants()
    # A linear road where the EV is 5% harsher in both, and a road where the tyre leaves it:
    # the exact reference says 20% harsher (not slightly), MuJoCo 5%. Every run is graded
    # now: on road D the runs were 'nonlinear' (graded nothing); MuJoCo's EV 13% off the
    # exact reference there is a 'fail', and the linear model does not hold (its tyre pulls).
    roads = [_case("ice", "A", 20.0, 0.200, 0.200, "pass"), _case("ev", "A", 20.0, 0.210, 0.210, "pass"),
             _case("ice", "D", 30.0, 1.000, 1.000, "pass", linear_valid=False, a_w_linear=0.9),
             _case("ev", "D", 30.0, 1.050, 1.200, "fail", linear_valid=False, a_w_linear=1.08)]
    k = paper.conclusion_checks(checks, constants, roads)
    # The seat's Bode peak: EV +0.78 dB over the ICE at 2.04 / 1.97 Hz (the 0.8% grid step
    # is ~16 mHz there): slightly harsher, but outside the paper's comfortable band.
    assert k.bode_peak_diff_db == pytest.approx(0.78, abs=0.01) and k.harsher_bode
    assert k.bode_peak_hz == pytest.approx({"ice": 2.04, "ev": 1.97}, abs=0.02)
    assert k.paper_band_of_peak == {"ice": "harsh", "ev": "between bands"}
    assert not k.comfortable_paper_bands
    # ISO 2631-1 from MuJoCo on every road; the reference only where both runs are linear.
    assert k.harsher_iso2631 and k.harsher_iso2631_reference_linear
    assert list(k.linear_roads) == [("A", 20.0)]
    assert k.a_w_ratio_ev_over_ice.engine == pytest.approx([1.05, 1.05])
    # The exact reference on every road: 1.05 and 1.2, the second more than slightly; the
    # linear model's own ratios beside it; both cars pass only on road A.
    assert k.a_w_ratio_ev_over_ice.reference == pytest.approx([1.05, 1.2]) and not k.harsher_iso2631_reference
    assert k.a_w_ratio_ev_over_ice.linear == pytest.approx([1.05, 1.2])
    assert list(k.passing_roads) == [("A", 20.0)]
    assert [a_w for _, a_w, _ in k.ev_reactions] == [0.210, 1.050]  # MuJoCo's, by road (A, D)
    assert list(k.ev_roads_not_uncomfortable) == [("A", 20.0)] and not k.comfortable_iso2631


def test_the_agreement_sentence_follows_the_numbers():
    from types import SimpleNamespace

    from qc_mujoco.analyses.paper.text import engine_agreement, linear_agreement

    # MuJoCo 2% above the reference on the linear road; the road where the linear model
    # does not hold does not count. (Those runs were 'nonlinear'; now graded: MuJoCo 100%
    # off the exact reference fails.) The linear model's own a_w: 1% off where it holds.
    roads = [_case("ice", "A", 20.0, 0.204, 0.200, "pass", a_w_linear=0.202), _case("ev", "A", 20.0, 0.210, 0.210, "pass"),
             _case("ice", "D", 30.0, 2.000, 1.000, "fail", linear_valid=False),
             _case("ev", "D", 30.0, 1.050, 1.200, "fail", linear_valid=False)]
    assert linear_agreement(SimpleNamespace(roads=roads)) == (
        "on the 1 road where it holds, MuJoCo's a_w is within 2.00% of the reference's and the linear model's "
        "within 1.00%")
    assert linear_agreement(SimpleNamespace(roads=roads[2:])) == "the linear model holds on none of these roads"
    # MuJoCo against the exact reference on every road, with the runs' grades: the worst is
    # road D's ICE, 100% off.
    assert engine_agreement(SimpleNamespace(roads=roads)) == (
        "against the exact contact reference (its tyre can leave the road), MuJoCo's a_w is within 100.00% of it on "
        "all 2 roads (its runs graded against it: 2 pass, 2 fail)")
