"""What the paper's terminal summary says, from synthetic Bode data and road rows whose
answers are worked out by hand here; the number formatter; verdict counts."""

import math
from types import SimpleNamespace

import numpy as np

from qc_mujoco.fileio import formatting
from qc_mujoco.analyses.paper import text
from qc_mujoco.analyses.paper.bode import BodeLine, VehicleBode, bode_checks
from qc_mujoco.analyses.paper.conclusion import conclusion_checks
from qc_mujoco.analyses.paper.constants import derived_constants


def test_numbers():
    assert formatting.fmt(math.nan) == formatting.fmt(None) == formatting.fmt(np.float64(math.inf)) == formatting.MISSING
    assert formatting.fmt(0.123456) == "0.123" and formatting.fmt(2, "d") == "2"
    assert formatting.pair(1.0, math.nan, ".1f") == "1.0 / -"
    assert formatting.span([3.0, 1.0, 2.0], ".1f") == "1.0-3.0" and formatting.span([]) == formatting.MISSING
    assert formatting.ratio(1.0, 4.0) == "0.25" and formatting.ratio(1.0, 0.0) == formatting.ratio(math.nan, 1.0) == "-"
    assert formatting.percent(0.02) == "2%" and formatting.percent(0.005, ".1f") == "0.5%"


# Bode data made up for the test, on a grid through the 1-1.5 Hz band in 10 mHz steps: each
# car's seat gain a parabola in log f, peaking on a grid point (ICE 8 dB at 1.20 Hz, EV 12 dB
# at 1.25 Hz); the same phase for both, -90 deg per decade from 0 at 0.1 Hz (-180 deg only at
# 10 Hz, past the band). So in the band the EV exceeds 10 dB, the cars differ by up to 4 dB,
# and the EV's peak is 4.00 dB above the ICE's.
FREQS = np.unique(np.round(np.concatenate([np.geomspace(0.1, 50.0, 400), np.linspace(1.0, 1.5, 51)]), 6))


def _car(peak_db, peak_hz):
    line = BodeLine(peak_db - 30.0 * np.log10(FREQS / peak_hz) ** 2, -90.0 * np.log10(FREQS / 0.1))
    return VehicleBode(FREQS, seat_disp=line, body_disp=line, wheel_disp=line)


def _road(vehicle, road_class, engine, reference, verdict, linear_valid):
    """A road row with the a_w [m/s^2] of MuJoCo (engine) and of the exact reference."""
    return SimpleNamespace(vehicle=vehicle, road_class=road_class, speed=20.0, verdict=verdict,
                           linear_valid=linear_valid, engine=SimpleNamespace(a_w=engine, reaction=()),
                           reference=SimpleNamespace(a_w=reference), linear=SimpleNamespace(a_w=reference))


def test_the_summary_says_what_the_numbers_give():
    checks = bode_checks({"ice": _car(8.0, 1.20), "ev": _car(12.0, 1.25)})
    # Road A: EV / ICE a_w 0.210 / 0.200 = 1.05 for both; road D: MuJoCo 1.05, the
    # reference 1.2 (more than slightly: 1 dB is a ratio of 1.12). ISO 2631-1 Annex C: below
    # 0.315 m/s^2 "not uncomfortable", which the EV is on road A only. One more sweep run.
    roads = [_road("ice", "A", 0.200, 0.200, "pass", True), _road("ev", "A", 0.210, 0.210, "pass", True),
             _road("ice", "D", 1.000, 1.000, "pass", False), _road("ev", "D", 1.050, 1.200, "fail", False)]
    analysis = SimpleNamespace(
        steps={"a": SimpleNamespace(max_nrmse=1e-5), "b": SimpleNamespace(max_nrmse=3e-5)}, claims=[],
        bode_checks=checks, conclusion=conclusion_checks(checks, derived_constants(), roads), roads=roads,
        sweep=SimpleNamespace(new_cases=[_road("ev", "A", 0.3, 0.2, "fail", False)]))
    lines = text.format_summary(analysis).splitlines()
    assert lines[0].endswith("MuJoCo's step runs agree to NRMSE 3.0e-05):")
    # The paper's four Bode claims in its own words: "no -180 degree phase crossover", "less
    # than 10 dB" in the 1-1.5 Hz band, the EV's change "slight" and "only" there (its bands
    # name 1-18 Hz).
    assert lines[lines.index("Bode claims (seat displacement per road displacement):") + 1:][:4] == [
        "  no -180 deg phase crossover in 1-1.5 Hz: holds",
        "  magnitude below 10 dB in 1-1.5 Hz: does not hold",
        "  EV differs only slightly in 1-1.5 Hz: does not hold",
        "  ... and only there (1-18 Hz): does not hold"]
    assert lines[lines.index("Conclusion:") + 1:] == [
        "  EV slightly harsher: Bode peak +4.00 dB (does not hold); ISO 2631-1 a_w EV/ICE exact reference "
        "1.0500-1.2000 (does not hold), MuJoCo 1.0500-1.0500 (holds)",
        "  within the comfortable range: seat resonance 1.20 / 1.25 Hz (comfortable, comfortable; holds); "
        "EV not uncomfortable (ISO 2631-1, MuJoCo) on 1 of 2 roads",
        "ISO roads and sweep, MuJoCo against the exact reference: 5 runs, 3 pass, 2 fail; the linear model holds on "
        "2 of them"]


def test_verdict_counts_take_any_verdict():
    # compare.VERDICTS first, in their order; a verdict it does not list still counts.
    assert text.verdict_counts(["fail", "pass", "pass", "diverged"]) == "2 pass, 1 fail, 1 diverged"
