"""qc_mujoco.paper's words: the number formatter and the labels, from the constants they name."""

import math

import numpy as np

from qc_mujoco import numbers
from qc_mujoco.paper import text
from qc_mujoco.paper.bode import MAGNITUDE_LIMIT_DB, PHASE_CROSSOVER_DEG


def test_numbers():
    assert numbers.fmt(math.nan) == numbers.fmt(None) == numbers.fmt(np.float64(math.inf)) == numbers.MISSING
    assert numbers.fmt(0.123456) == "0.123" and numbers.fmt(2, "d") == "2"
    assert numbers.pair(1.0, math.nan, ".1f") == "1.0 / -"
    assert numbers.span([3.0, 1.0, 2.0], ".1f") == "1.0-3.0" and numbers.span([]) == numbers.MISSING
    assert numbers.ratio(1.0, 4.0) == "0.25" and numbers.ratio(1.0, 0.0) == numbers.ratio(math.nan, 1.0) == "-"
    assert numbers.percent(0.02) == "2%" and numbers.percent(0.005, ".1f") == "0.5%"


def test_labels_name_the_constants():
    labels = text.bode_claim_labels()
    assert labels["magnitude_below_10db_in_band"] == f"magnitude below {MAGNITUDE_LIMIT_DB:g} dB in 1-1.5 Hz"
    assert labels["no_minus_180_crossover_in_band"].startswith(f"no {PHASE_CROSSOVER_DEG:g} deg")
    assert labels["ev_differs_only_in_band"] == "... and only there (1-18 Hz)"  # the paper's named bands


def test_verdict_counts_take_any_verdict():
    # compare.VERDICTS first, in their order; a verdict it does not list still counts.
    assert text.verdict_counts(["fail", "pass", "pass", "diverged"]) == "2 pass, 1 fail, 1 diverged"
