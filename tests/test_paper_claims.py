"""qc_mujoco.analyses.paper's settling-time claims: the settling rule against closed forms, the
criterion search, the paper's change convention, and the real model's step runs."""

import math

import numpy as np
import pytest
from scipy.special import lambertw

from qc_mujoco.analyses import paper

DT = 1e-3  # [s] the step runs' grid
T = np.arange(0.0, 5.0 + DT / 2, DT)  # 5 s, as paper.FULL.step_duration


def _lambert_settling(tau, level):
    """The later root x > 1 of x e^(1 - x) = level, times tau: when a response shaped like
    (t / tau) e^(1 - t / tau) falls back to ``level`` of its peak."""
    return float(-tau * lambertw(-level / math.e, k=-1).real)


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
        runs[("road", vehicle)] = paper.StepRun(amplitude=1.0, t=T,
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


def test_change_tolerance_follows_the_time_tolerance():
    for claim in paper.CLAIMS:
        tol = paper.change_tolerance_pct(claim) - paper.CHANGE_ROUNDING_PCT
        d, ice, ev = paper.TIME_RESOLUTION_S, claim.ice_s, claim.ev_s
        first_order = 100 * d * (1 / ev + ice / ev**2)
        assert first_order < tol < 1.2 * first_order, claim.response  # the exact corner is a little larger
        # Times moved by the tolerance in the worst direction land on the boundary.
        assert abs(paper.change_of_ev(ice + d, ev - d) - paper.change_of_ev(ice, ev)) == pytest.approx(tol)


# --- results of the real model ----------------------------------------------------------


@pytest.fixture(scope="module")
def steps():
    return paper.step_runs(paper.FULL)  # 8 runs of 5 s at 1 ms, ~1 s


def test_step_runs_cover_every_input_on_both_cars(steps):
    assert sorted(steps) == sorted((i, v) for i in paper.STEP_INPUTS for v in ("ice", "ev"))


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
