"""What makes the full validation cheaper without changing what it measures: a ladder that stops
at round-off fits the order its full ladder fits, the shortened convergence scenarios give the
errors of the long ones, and the tasks' errors land on their rungs."""

import warnings

import numpy as np
import pytest

from qc_mujoco.analyses.validation.config import INTEGRATORS, QUICK, RunLog
from qc_mujoco.analyses.validation.convergence import (ROUNDOFF_FLOOR, convergence_errors, convergence_points,
                                                       fit_convergence, fit_order)

LADDER = tuple(2e-3 / 2**k for k in range(6))  # 2 ms .. 62.5 us


def _errors(*args, **kw) -> np.ndarray:
    return np.asarray(convergence_errors(*args, log=RunLog(), **kw))


def test_a_ladder_stops_after_round_off_and_fits_the_full_ladders_order():
    # EV road step: RK4's 3.4e-12 at 125 us is under the floor, so RK4 alone is not run at 62.5 us.
    ladder = _errors("ev", "road_step", LADDER, 1.0)
    rungs = np.array([_errors("ev", "road_step", (dt,), 1.0)[0] for dt in LADDER])  # each rung alone
    rk4 = INTEGRATORS.index("RK4")
    assert rungs[-2, rk4] <= ROUNDOFF_FLOOR < rungs[-3, rk4] and np.all(rungs[:, :rk4] > ROUNDOFF_FLOOR)
    assert np.isnan(ladder[-1, rk4]) and np.array_equal(np.delete(ladder, rk4, 1), np.delete(rungs, rk4, 1))
    assert np.array_equal(ladder[:-1, rk4], rungs[:-1, rk4])
    full, stopped = fit_order(LADDER, rungs[:, rk4]), fit_order(LADDER, ladder[:, rk4])
    assert stopped.order == full.order and np.array_equal(stopped.used, full.used)
    assert stopped.order == pytest.approx(4.0, abs=0.05)


def test_the_road_step_over_one_second_errs_as_over_its_own_three():
    dts = (2e-3, 1e-3)
    short, long = _errors("ice", "road_step", dts, 1.0), _errors("ice", "road_step", dts)
    # The largest errors and the peaks come before 0.2 s; only the reference's rounding differs.
    np.testing.assert_allclose(short, long, rtol=1e-6)
    assert not np.array_equal(short, long)  # two runs, not one twice


def test_the_five_second_chirp_errs_within_six_percent_of_the_twenty_second_one():
    dts = (2e-3, 1e-3)
    short, long = _errors("ev", "chirp", dts, 5.0), _errors("ev", "chirp", dts, 20.0)
    np.testing.assert_allclose(short, long, rtol=0.06)
    assert not np.array_equal(short, long)
    order = np.log(short[0] / short[1]) / np.log(2), np.log(long[0] / long[1]) / np.log(2)
    np.testing.assert_allclose(*order, atol=0.02)


def test_the_ladders_errors_land_on_their_rungs_and_a_rung_nobody_ran_stays_nan():
    config = QUICK.replace(vehicles=("ice", "ev"), convergence_scenarios=("road_step",),
                           convergence_timesteps=(2e-3, 1e-3, 5e-4))
    points = convergence_points(config)
    assert points == [(v, "road_step", (2e-3, 1e-3, 5e-4), 1.0) for v in ("ice", "ev")]
    # Made-up errors: integrator k at rung r on car c is (k + 1) * 10**-(r + 3 c); RK4's last not run.
    made = [np.array([[(k + 1) * 10.0 ** -(r + 3 * c) for k in range(len(INTEGRATORS))] for r in range(3)])
            for c in range(2)]
    for m in made:
        m[-1, INTEGRATORS.index("RK4")] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no all-nan warning for the rung nobody ran
        conv = fit_convergence(config, made)
    rk4 = next(o for o in conv.orders if o.integrator == "RK4")
    np.testing.assert_array_equal(rk4.worst_error, [4.0, 0.4, np.nan])
    euler = next(c for c in conv.cases if (c.integrator, c.vehicle) == ("Euler", "ev"))
    np.testing.assert_allclose(euler.errors, [1e-3, 1e-4, 1e-5])
