"""``qc-mujoco paper``: the claims logic, the paper's constants, the Bode checks, the road
metrics, and the command writing its report (reduced configuration)."""

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.special import lambertw

from linear_ref import EV, ICE, frequency_response
from qc_mujoco import paper
from qc_mujoco.cli import main

DT = 1e-3  # [s] the step runs' grid
T = np.arange(0.0, 5.0 + DT / 2, DT)  # 5 s, as paper.FULL.step_duration


def _lambert_settling(tau, level):
    """The later root x > 1 of x e^(1 - x) = level, times tau: when a response shaped like
    (t / tau) e^(1 - t / tau) falls back to ``level`` of its peak."""
    return float(-tau * lambertw(-level / math.e, k=-1).real)


# --- settling times and the criterion search ----------------------------------------------


def test_settling_of_a_first_order_step_is_tau_ln_one_over_band():
    tau = 0.3
    y = 1.0 - np.exp(-T / tau)
    for band in paper.BANDS:
        got = paper.settling_time(T, y, band=band, final=1.0)
        # Linear interpolation between 1 ms samples of a smooth exponential: the error is
        # ~dt^2 / (8 tau) = 4e-7 s.
        assert got == pytest.approx(tau * math.log(1.0 / band), abs=1e-6)


def test_settling_relative_to_peak_and_for_a_response_returning_to_zero():
    tau, a = 0.25, 0.5
    x = T / tau
    bump = x * np.exp(1.0 - x)  # 0 at t = 0, peak 1 at t = tau, back to 0
    # Returns to zero (a velocity): the band is relative to the peak, 1.
    assert paper.settling_time(T, bump, band=0.02, final=0.0) == pytest.approx(
        _lambert_settling(tau, 0.02), abs=1e-6)  # interpolation error, as above
    # Settles to 1 with a peak of 1 + a: "final" uses 2% of 1, "peak" 2% of 1.5.
    y = 1.0 + a * bump
    assert paper.settling_time(T, y, band=0.02, final=1.0) == pytest.approx(
        _lambert_settling(tau, 0.02 / a), abs=1e-6)
    assert paper.settling_time(T, y, band=0.02, final=1.0, relative_to="peak") == pytest.approx(
        _lambert_settling(tau, 0.02 * (1 + a) / a), abs=1e-6)
    with pytest.raises(ValueError, match="relative_to must be one of final, peak"):
        paper.settling_time(T, y, band=0.02, final=1.0, relative_to="median")


def _synthetic_runs(taus):
    """Road-step runs whose body displacement is 1 - exp(-t / tau) for each car."""
    runs = {}
    for vehicle, tau in taus.items():
        y = 1.0 - np.exp(-T / tau)
        runs[("road", vehicle)] = paper.StepRun(vehicle=vehicle, input="road", amplitude=1.0, t=T,
                                                engine={"body_disp": y}, reference={"body_disp": y},
                                                finals={"body_disp": 1.0}, verdict="pass", max_nrmse=0.0)
    return runs


def test_criterion_search_finds_the_band_that_gives_the_paper_its_times():
    taus = {"ice": 0.3, "ev": 0.4}
    five = {v: tau * math.log(20.0) for v, tau in taus.items()}  # the 5% settling times
    claim = paper.Claim("sprung mass displacement", "body_disp", "Figs 5-6", five["ice"], five["ev"],
                        25.0, "about", "25%")
    result = paper.check_claim(claim, _synthetic_runs(taus))
    # The primary criterion is the 2% band on the road step: tau ln 50.
    assert result.primary.criterion == paper.Criterion("road", "body_disp", 0.02, "final")
    assert (result.primary.ice_s, result.primary.ev_s) == pytest.approx(
        (0.3 * math.log(50), 0.4 * math.log(50)), abs=1e-6)  # interpolation error, as above
    assert not result.primary.reproduces  # 2% gives 1.17 / 1.56 s, not 0.90 / 1.20 s
    # The closest is the 5% band (relative to the final value or to the peak: for this
    # monotonic response |peak| = 1 - e^(-5/tau), the same to 4e-6 s).
    assert result.closest.criterion.band == 0.05 and result.closest.reproduces
    assert (result.closest.ice_s, result.closest.ev_s) == pytest.approx((five["ice"], five["ev"]), abs=1e-5)
    assert result.closest.error < 1e-5
    assert all(c.criterion.band == 0.05 for c in result.reproduced_by)
    # The change under the 2% criterion, (EV - ICE) / EV: 1 - 0.3 / 0.4 = 25% for any band.
    assert result.change_pct == pytest.approx(25.0, abs=1e-3) and result.change_holds and result.ev_slower


def test_candidates_cover_the_documented_set():
    runs = _synthetic_runs({"ice": 0.3, "ev": 0.4})
    claim = paper.CLAIMS[1]  # sprung mass displacement, body_disp
    found = paper.candidate_criteria(claim, runs)
    assert found[0] == paper.Criterion("road", "body_disp", paper.PRIMARY_BAND, "final")
    # Only the road step with body_disp exists here: every band, relative to final and peak.
    assert set(found) == {paper.Criterion("road", "body_disp", b, r) for b in paper.BANDS for r in paper.RELATIVE_TO}


def test_the_paper_states_its_changes_relative_to_the_ev():
    for claim in paper.CLAIMS:
        implied = paper.change_of_ev(claim.ice_s, claim.ev_s)
        if claim.change_kind == "more than":
            # "more than 16%" from 16.7%, "greater than 20%" from exactly 20%: at least the bound.
            assert implied >= claim.change_pct - 1e-9, claim.response
        else:
            assert implied == pytest.approx(claim.change_pct, abs=0.5), claim.response  # whole percent
    # Relative to the ICE the sprung displacement would be 27%, not the 21% printed.
    assert paper.change_of_ice(1.1, 1.4) == pytest.approx(27.27, abs=0.01)


# --- Table 2 and derived constants -------------------------------------------------------


def test_coil_spring_and_the_eq4_misprint():
    k = paper.derived_constants()
    # Eqs 1-3: K = G d^4 / (64 n r^3) with the paper's coil, written out here.
    assert k["coil"]["k_eqs_1_3"] == pytest.approx(79.3e9 * 0.014**4 / (64 * 5 * 0.060**3), rel=1e-12)
    assert round(k["coil"]["k_eqs_1_3"]) == 44_074  # paper-notes: "about 44,074 N/m"
    assert k["coil"]["k_table2"] == 44_070.0
    ice = k["damping"]["ice"]
    assert ice["eq4_printed"] == pytest.approx(math.sqrt(44_070 * 110) / math.sqrt(2), rel=1e-12)
    assert round(ice["eq4_printed"]) == 1557  # not Table 2's 2969
    assert ice["sqrt_ks_ms_plus_mds"] == pytest.approx(2968.8, abs=0.05)  # sqrt(44,070 x 200)
    assert ice["table2"] == 2969.0
    assert ice["zeta_table2"] == pytest.approx(0.5, abs=1e-4)  # c = sqrt(k m) is zeta = 1/2
    assert k["damping"]["ev"]["sqrt_ks_ms_plus_mds"] == pytest.approx(3113.8, abs=0.05)
    assert k["seat"]["k_seat_over_k_susp"] == 4.0
    assert [m["label"] for m in k["modes"]["ice"]] == ["body", "wheel", "seat"]


# --- the Bode claims --------------------------------------------------------------------


def test_bode_checks_match_an_independent_frequency_response():
    checks = paper.bode_checks(paper.bode())
    band = np.linspace(1.0, 1.5, 2001)  # 0.25 mHz steps, a grid of the test's own
    gains = {name: frequency_response(p, band, input="road_disp")["seat_disp"] for name, p in (("ice", ICE), ("ev", EV))}
    # The phase unwrapped from near DC (0 deg there) up through the band, on the test's own
    # grid (np.angle alone never reaches -180 deg, so it could not test the crossing).
    low = np.geomspace(0.01, 1.0, 2001)[:-1]
    for name, p in (("ice", ICE), ("ev", EV)):
        h = gains[name]
        mag = 20 * np.log10(np.abs(h))
        h_all = frequency_response(p, np.concatenate([low, band]), input="road_disp")["seat_disp"]
        phase = np.degrees(np.unwrap(np.angle(h_all)))[low.size:]
        got = checks["vehicles"][name]
        # The module's band grid steps 1 mHz; the magnitude changes < 6 dB/Hz and the phase
        # < 40 deg/Hz there, so sampling differs by < 0.01 dB and < 0.05 deg.
        assert got["magnitude_max_db"] == pytest.approx(mag.max(), abs=0.01)
        assert got["phase_min_deg"] == pytest.approx(phase.min(), abs=0.05)
        assert got["crosses_minus_180_in_band"] == bool(np.any(phase <= -180.0))
    holds = checks["holds"]
    assert holds["no_minus_180_crossover_in_band"] and holds["magnitude_below_10db_in_band"]
    diff_db = np.abs(20 * np.log10(np.abs(gains["ev"]) / np.abs(gains["ice"])))
    assert checks["difference"]["band_max_abs_db"] == pytest.approx(diff_db.max(), abs=0.01)  # as above
    assert holds["ev_differs_slightly_in_band"] == (diff_db.max() <= paper.SLIGHT_DB
                                                    and checks["difference"]["band_max_abs_deg"] <= paper.SLIGHT_PHASE_DEG)


def test_minus_180_crossing_against_a_fine_grid():
    checks = paper.bode_checks(paper.bode())
    f = np.geomspace(0.01, 50.0, 40001)  # 0.02% steps: the phase is resolved to ~0.01 deg
    for name, p in (("ice", ICE), ("ev", EV)):
        phase = np.degrees(np.unwrap(np.angle(frequency_response(p, f)["seat_disp"])))
        k = np.flatnonzero(phase <= -180.0)[0]
        assert k >= 1  # 0 deg at 0.01 Hz: the crossing lies inside the grid
        # Between samples k - 1 and k, reversed so that the phase increases for np.interp.
        crossing = np.interp(-180.0, phase[k - 1:k + 1][::-1], f[k - 1:k + 1][::-1])
        # The module's grid steps 0.8% (60 mHz at 7 Hz); linear interpolation of the smooth
        # phase between its points is good to well under a tenth of a step.
        assert checks["vehicles"][name]["minus_180_at_hz"] == pytest.approx(crossing, abs=0.005)


def test_fit_sine_recovers_amplitude_and_phase():
    t = np.arange(0.0, 2.0, DT)
    a = 0.3 * np.exp(-1j * 0.7)
    y = (a * np.exp(2j * np.pi * 3.0 * t)).real + 0.05
    assert paper.fit_sine(t, y, 3.0) == pytest.approx(a, abs=1e-12)  # exact model: rounding only


def test_paper_band():
    assert paper.paper_band(1.2) == "comfortable"
    assert paper.paper_band(1.8) == "between bands"
    assert paper.paper_band(2.05) == "harsh"
    assert paper.paper_band(25.0) == "head and neck"
    assert paper.paper_band(0.5) == "below 1 Hz"


# --- road holding and working space -----------------------------------------------------


def test_road_metrics_of_sines_have_their_closed_forms():
    fs, f, periods = 1000.0, 2.0, 20  # 500 samples per period, whole periods
    n = int(periods * fs / f)
    t = np.arange(n) / fs
    static, a_tyre, b_susp = 1000.0, 1500.0, 0.02
    tyre = a_tyre * np.sin(2 * np.pi * f * t)
    susp = b_susp * np.sin(2 * np.pi * f * t)  # the crest falls on a sample (sample 125 of 500)
    m = paper.road_metrics(t, seat_acc=np.zeros(n), tyre_force=tyre, susp_defl=susp, static_load=static)
    # Over whole periods the sampled mean of sin^2 is exactly 1/2: rounding only.
    assert m.dtl_ratio == pytest.approx(a_tyre / math.sqrt(2) / static, rel=1e-12)
    assert m.susp_rms_m == pytest.approx(b_susp / math.sqrt(2), rel=1e-12)
    assert m.susp_peak_m == pytest.approx(b_susp, rel=1e-12)
    # Pulls where a sin < -static: a fraction 1/2 - asin(static / a) / pi of the time; the
    # count misses at most one sample at each of the two crossings per period.
    expected = (0.5 - math.asin(static / a_tyre) / math.pi) * n / fs
    assert m.lift_off_s == pytest.approx(expected, abs=2 * periods / fs)
    given = paper.road_metrics(t, seat_acc=np.zeros(n), tyre_force=tyre, susp_defl=susp, static_load=static,
                               lift_off_s=0.25)
    assert given.lift_off_s == 0.25  # the engine's own airborne time is passed through


def test_road_metrics_window_and_comfort():
    fs, f0 = 1000.0, 5.0
    t = np.arange(int(20 * fs)) / fs
    acc = np.sin(2 * np.pi * f0 * t)
    susp = np.where(t < 10.0, 1.0, 0.01)  # large before the window, small inside it
    m = paper.road_metrics(t, seat_acc=acc, tyre_force=np.zeros_like(t), susp_defl=susp, static_load=1.0,
                           start=10.0)
    assert m.susp_peak_m == pytest.approx(0.01, rel=1e-12)
    # After 10 s the Wk filter's start-up transient (time constant 0.56 s) is gone; the IIR
    # Wk is within 0.01% of the analog one below 8 Hz: a_w = |Wk(5 Hz)| / sqrt 2 to 1e-3.
    from qc_mujoco.standards import iso2631

    assert m.a_w == pytest.approx(float(iso2631.wk_magnitude(f0)) / math.sqrt(2), rel=1e-3)
    assert m.crest_factor == pytest.approx(math.sqrt(2), rel=1e-3) and not m.vdv_needed  # a sine's crest


# --- the command -----------------------------------------------------------------------


def test_command_writes_the_report(tmp_path, capsys):
    out = tmp_path / "paper"
    assert main(["paper", "--quick", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "Settling-time claims" in printed and "report:" in printed
    report = (out / "report.md").read_text()
    for claim in paper.CLAIMS:
        assert claim.response in report
    for heading in ("## Table 2 and derived constants", "## The paper's settling-time claims",
                    "## Bode plot (Figure 11)", "## The paper's conclusion", "### Ride comfort (ISO 2631-1)",
                    "### Road holding", "### Suspension working space", "## Beyond the paper: the unsprung mass swept"):
        assert heading in report
    assert "44074 N/m" in report and "1557 N s/m" in report
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert pngs == sorted(["step_road_body.png", "step_road_wheel.png", "step_road_seat.png", "step_force_body.png",
                           "step_force_wheel.png", "step_force_seat.png", "bode.png", "claims.png", "iso_roads.png",
                           "mass_sweep.png"])
    for png in pngs:
        assert (out / png).stat().st_size > 20_000, png  # a real figure, not an empty canvas
    data = json.loads((out / "data.json").read_text())
    assert len(data["claims"]) == len(paper.CLAIMS)
    assert {c["vehicle"] for c in data["iso_roads"]} == {"ice", "ev"}
    assert data["conclusion"]["bode_peak_diff_db"] > 0


def test_bad_jobs_is_a_one_line_error(tmp_path, capsys):
    assert main(["paper", "--jobs", "0", "--out", str(tmp_path / "x")]) == 2
    assert "--jobs must be at least 1, got 0" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_worker_processes_give_the_same_numbers():
    # MuJoCo and the reference are deterministic: two worker processes must reproduce the
    # serial results exactly. 1 s of road keeps the two spawned interpreters the main cost.
    cases = [dict(vehicle=v, road_class="A", speed=20.0, duration=1.0, seed=0) for v in paper.VEHICLES]
    from qc_mujoco.report import Progress

    serial = paper._map_cases(cases, jobs=1, bar=Progress(2, "t", enabled=False), label=str)
    parallel = paper._map_cases(cases, jobs=2, bar=Progress(2, "t", enabled=False), label=str)
    for a, b in zip(serial, parallel):
        assert (a.vehicle, a.engine, a.reference, a.verdict) == (b.vehicle, b.engine, b.reference, b.verdict)


# --- results of the real model ----------------------------------------------------------


@pytest.fixture(scope="module")
def steps():
    return paper.step_runs(paper.FULL, progress=False)  # 8 runs of 5 s at 1 ms, ~1 s


def test_road_step_settling_times_of_the_real_model(steps):
    # The 2% settling of the sprung-mass velocity after the road step, from the exact
    # reference. The crossing is interpolated between 1 ms samples, good to ~1e-6 s (see
    # above); the values are pinned to the 0.5 ms their three decimals carry.
    c = paper.Criterion("road", "body_vel", 0.02)
    assert paper.evaluate(c, steps) == pytest.approx((0.878, 1.119), abs=5e-4)
    assert paper.evaluate(c, steps, source="engine") == pytest.approx((0.878, 1.119), abs=5e-4)


def test_mujoco_step_runs_equal_the_reference(steps):
    # Kinematic road / applied forces on a linear model under RK4 at 1 ms: the integrator's
    # error is ~(w dt)^4, 1e-9 in NRMSE; 1e-6 leaves room without hiding a modelling error.
    for key, run in steps.items():
        assert run.verdict == "pass" and run.max_nrmse < 1e-6, key
        assert run.timestep == 1e-3, key


def test_sine_gains_against_the_frequency_response():
    cfg = dataclasses.replace(paper.QUICK, sine_freqs_hz=(1.0, 5.0, 12.0))
    sines = paper.sine_gains(cfg, progress=False)
    dt = 1e-3  # the sine scenario's timestep
    for name, p in (("ice", ICE), ("ev", EV)):
        s = sines[name]
        f = s["freqs_hz"]
        h = frequency_response(p, f, input="road_disp")["seat_disp"]
        # Both runs see the road held for a step (zero-order hold): a delay of dt/2, then
        # the continuous response. What remains: the transient after SINE_SETTLE_S (e^-11,
        # 2e-5) and the hold's amplitude droop ((w dt)^2 / 24 = 2.4e-4 at 12 Hz).
        expected = h * np.exp(-1j * 2 * np.pi * f * dt / 2)
        assert np.max(np.abs(s["reference"] / expected - 1)) < 5e-4, name
        assert np.max(np.abs(s["engine"] / expected - 1)) < 5e-4, name
        # MuJoCo against its run's reference: the integrator alone.
        assert s["dev_db"] < 1e-3 and s["dev_deg"] < 1e-2, name
        assert s["dev_db"] == pytest.approx(np.max(np.abs(20 * np.log10(np.abs(s["engine"] / s["reference"])))))


def _case(vehicle, road_class, speed, a_w_engine, a_w_reference, verdict):
    def metrics(a_w):
        from qc_mujoco.standards import iso2631

        return paper.RoadMetrics(a_w=a_w, crest_factor=3.0, vdv=0.0, vdv_needed=False,
                                 reaction=iso2631.comfort_reaction(a_w), dtl_ratio=0.1, lift_off_s=0.0,
                                 susp_peak_m=0.01, susp_rms_m=0.005)
    return paper.RoadCase(vehicle=vehicle, road_class=road_class, speed=speed, m_wheel=40.0, m_body=110.0,
                          engine=metrics(a_w_engine), reference=metrics(a_w_reference), verdict=verdict,
                          max_nrmse=0.0, timestep=2e-4, start_s=0.0, wall_s=0.0)


def test_conclusion_flags():
    checks, constants = paper.bode_checks(paper.bode()), paper.derived_constants()
    # A linear road where the EV is 5% harsher in both, and a road where the tyre leaves it:
    # the reference says 20% harsher (not slightly), MuJoCo 5%.
    roads = [_case("ice", "A", 20.0, 0.200, 0.200, "pass"), _case("ev", "A", 20.0, 0.210, 0.210, "pass"),
             _case("ice", "D", 30.0, 1.000, 1.000, "nonlinear"), _case("ev", "D", 30.0, 1.050, 1.200, "nonlinear")]
    k = paper.conclusion_checks(checks, constants, roads)
    # The seat's Bode peak: EV +0.78 dB over the ICE at 2.04 / 1.97 Hz (the 0.8% grid step
    # is ~16 mHz there): slightly harsher, but outside the paper's comfortable band.
    assert k["bode_peak_diff_db"] == pytest.approx(0.78, abs=0.01) and k["harsher_bode"]
    assert k["bode_peak_hz"] == pytest.approx({"ice": 2.04, "ev": 1.97}, abs=0.02)
    assert k["paper_band_of_peak"] == {"ice": "harsh", "ev": "between bands"}
    assert not k["comfortable_paper_bands"]
    # ISO 2631-1 from MuJoCo on every road; the reference only where both runs are linear.
    assert k["harsher_iso2631"] and k["harsher_iso2631_reference_linear"]
    assert k["linear_roads"] == [("A", 20.0)]
    assert k["a_w_ratio_ev_over_ice"]["engine"] == pytest.approx([1.05, 1.05])
    assert [a_w for _, a_w, _ in k["ev_reactions"]] == [0.210, 1.050]  # MuJoCo's, by road (A, D)
    assert k["ev_roads_not_uncomfortable"] == [("A", 20.0)] and not k["comfortable_iso2631"]


def test_change_tolerance_follows_the_time_tolerance():
    for claim in paper.CLAIMS:
        tol = paper.change_tolerance_pct(claim) - paper.CHANGE_ROUNDING_PCT
        d, ice, ev = paper.TIME_RESOLUTION_S, claim.ice_s, claim.ev_s
        first_order = 100 * d * (1 / ev + ice / ev**2)
        assert first_order < tol < 1.2 * first_order, claim.response  # the exact corner is a little larger
        # Times moved by the tolerance in the worst direction land on the boundary.
        assert abs(paper.change_of_ev(ice + d, ev - d) - paper.change_of_ev(ice, ev)) == pytest.approx(tol)


def test_engine_lift_off_time_counts_real_flights_in_the_window():
    t = np.arange(10) * 0.1
    in_contact = np.array([1, 0, 0, 1, 0, 1, 1, 0, 0, 0], dtype=bool)
    gap = np.array([0, 1e-3, 2e-3, 0, 5e-5, 0, 0, 1e-3, 1e-3, 0])  # flight 2 is chatter (< 0.1 mm)
    assert paper.engine_lift_off_time(t, in_contact, gap) == pytest.approx(0.5)
    assert paper.engine_lift_off_time(t, in_contact, gap, start=0.2) == pytest.approx(0.4)  # from sample 2


def test_road_window_starts_past_the_fade_in():
    t = np.arange(0.0, 2.0, 0.01)
    x = -10.0 + 20.0 * t
    assert paper.road_window_start(t, x, 0.3) == pytest.approx((paper.ROAD_TAPER_M + 0.3 + 10.0) / 20.0, abs=0.01)


def test_sweep_reuses_the_grid_at_the_cars_own_masses():
    cfg = dataclasses.replace(paper.QUICK, road_classes=("C",), speeds=(20.0,), road_duration=1.0,
                              sweep_masses=(40.0, 50.0), sweep_reference_masses=(40.0,), sweep_vehicles=("ice",))
    roads = paper.road_grid(cfg, progress=False)
    sweep = paper.mass_sweep(cfg, progress=False, roads=roads)
    grid_ice = next(c for c in roads if c.vehicle == "ice")
    assert sweep.from_grid == (True, False)
    assert sweep.cases[0] is grid_ice and sweep.new_cases == [sweep.cases[1]]
    assert sweep.cases[1].m_wheel == 50.0
    # The reference line at 40 kg: the same simulation on the same grid and road as the
    # grid's reference, so the same numbers to rounding.
    line = sweep.reference_line["ice"]
    for key in paper.SWEEP_METRICS:
        if key != "lift_off_s":
            assert line[key][0] == pytest.approx(getattr(grid_ice.reference, key), rel=1e-9), key
    assert line["lift_off_s"][0] == grid_ice.reference.lift_off_s
