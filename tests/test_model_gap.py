"""The linear model against the exact contact reference (compare.model_gap): where the tyre never
leaves the road and no stop engages they are one model, computed by two recurrences whose rounding
differs (about 4e-28 of the span); that is shown as no gap, while a real gap (a flight) is kept."""

import numpy as np

import qc_mujoco as qc
from qc_mujoco.grading import compare


def test_rounding_alone_is_no_gap_and_a_real_gap_is_kept():
    span = 1.0
    a = np.linspace(0.0, span, 101)
    assert compare.nrmse(a + 1e-15, a, span) > 0.0  # the raw NRMSE sees the rounding
    assert compare.model_gap(a + 1e-15, a, span) == 0.0
    assert compare.model_gap(a + 1e-6, a, span) == compare.nrmse(a + 1e-6, a, span)


def test_a_run_without_flight_reports_no_linearisation_error_and_one_with_a_flight_does():
    calm = qc.run("ev", "pothole", duration=2.0, cache=False, advice=False)
    assert not calm.reference.flights
    c = calm.comparison
    assert all(c.linear_model.channels[n] == 0.0 for n in compare.DISPLACEMENTS)
    assert all(c.budget[n].linearisation == 0.0 for n in compare.DISPLACEMENTS)
    flying = qc.run("ev", "pothole", speed=10.0, cache=False, advice=False)
    assert flying.reference.flights
    assert max(flying.comparison.linear_model.channels[n] for n in compare.DISPLACEMENTS) > 1e-6
