"""Ride metrics, one definition (qc_mujoco.grading.ride): the metrics of sines against their closed
forms, the sweep rows' ``ride`` columns over the window where the wheel meets only the full
roughness (against closed forms on a synthetic run), and the same ISO road measured alike by
the paper and by a sweep row (the path the studies read)."""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from qc_mujoco.analyses import paper
from qc_mujoco.grading import ride
from qc_mujoco.errors import QcError
from qc_mujoco.scenario.scenarios import ISO_ROAD_TAPER_M
from qc_mujoco.standards import iso2631
from qc_mujoco.analyses.sweep import driver, points
from qc_mujoco.analyses.sweep.spec import EXTRAS, parse_spec


def test_ride_metrics_of_sines_have_their_closed_forms():
    fs, f, periods = 1000.0, 2.0, 20  # 500 samples per period, whole periods
    n = int(periods * fs / f)
    t = np.arange(n) / fs
    static, a_tyre, b_susp = 1000.0, 1500.0, 0.02
    tyre = a_tyre * np.sin(2 * np.pi * f * t)
    susp = b_susp * np.sin(2 * np.pi * f * t)  # the crest falls on a sample (sample 125 of 500)
    m = ride.ride_metrics(t, dict(seat_acc=np.zeros(n), tyre_force=tyre, susp_defl=susp), static_load=static)
    # Over whole periods the sampled mean of sin^2 is exactly 1/2: rounding only.
    assert m.dtl_ratio == pytest.approx(a_tyre / math.sqrt(2) / static, rel=1e-12)
    assert m.susp_rms_m == pytest.approx(b_susp / math.sqrt(2), rel=1e-12)
    assert m.susp_peak_m == pytest.approx(b_susp, rel=1e-12)
    # Pulls where a sin < -static: a fraction 1/2 - asin(static / a) / pi of the time; the
    # count misses at most one sample at each of the two crossings per period.
    expected = (0.5 - math.asin(static / a_tyre) / math.pi) * n / fs
    assert m.lift_off_s == pytest.approx(expected, abs=2 * periods / fs)
    given = ride.ride_metrics(t, dict(seat_acc=np.zeros(n), tyre_force=tyre, susp_defl=susp), static_load=static,
                              lift_off_s=0.25)
    assert given.lift_off_s == 0.25  # the engine's own airborne time is passed through


def test_ride_metrics_window_and_comfort():
    fs, f0 = 1000.0, 5.0
    t = np.arange(int(20 * fs)) / fs
    acc = np.sin(2 * np.pi * f0 * t)
    susp = np.where(t < 10.0, 1.0, 0.01)  # large before the window, small inside it
    m = ride.ride_metrics(t, dict(seat_acc=acc, tyre_force=np.zeros_like(t), susp_defl=susp), static_load=1.0,
                          start=10.0)
    assert m.susp_peak_m == pytest.approx(0.01, rel=1e-12)
    # After 10 s the Wk filter's start-up transient (time constant 0.56 s) is gone; the IIR
    # Wk is within 0.01% of the analog one below 8 Hz: a_w = |Wk(5 Hz)| / sqrt 2 to 1e-3.
    assert m.a_w == pytest.approx(float(iso2631.wk_magnitude(f0)) / math.sqrt(2), rel=1e-3)
    assert m.crest_factor == pytest.approx(math.sqrt(2), rel=1e-3) and not m.vdv_needed  # a sine's crest


FS, SPEED, RADIUS, X0 = 1000.0, 20.0, 0.31, -10.0  # Hz, m/s, m (the EV's), m (start_x at 20 m/s)
LOAD, TYRE, SUSP, F_SEAT = 3000.0, 150.0, 0.01, 5.0  # N, N, m, Hz


def _synthetic_run(scenario="iso_road", duration=60.0):
    """A RunResult-like run whose ride metrics are known in closed form: the tread centre at
    x = X0 + SPEED t; a 5 Hz unit sine at the seat throughout; in the window (x >= taper +
    radius, first at t = 15.31 / 20 = 0.7655 s, so sample 766) a tyre force and a deflection
    alternating +-TYRE and +-SUSP from sample to sample, whose RMS and peak are exactly those;
    before it both are 50x larger. The reference is the engine doubled."""
    t = np.arange(int(duration * FS) + 1) / FS
    x = X0 + SPEED * t
    sign = np.where(np.arange(t.size) % 2 == 0, 1.0, -1.0)
    inside = x >= ISO_ROAD_TAPER_M + RADIUS
    engine = {"seat_acc": np.sin(2 * np.pi * F_SEAT * t), "tyre_force": np.where(inside, 1.0, 50.0) * TYRE * sign,
              "susp_defl": np.where(inside, 1.0, 50.0) * SUSP * sign}
    return SimpleNamespace(
        t=t, x=x, params=SimpleNamespace(wheel_radius=RADIUS, static_tyre_load=LOAD),
        scenario=SimpleNamespace(name=scenario, speed=SPEED, start_x=lambda radius: X0),
        engine=SimpleNamespace(channels=engine), reference={k: 2.0 * v for k, v in engine.items()})


def test_ride_columns_are_measured_where_the_wheel_meets_only_full_roughness():
    cols = EXTRAS["ride"](_synthetic_run())
    for prefix, scale in (("", 1.0), ("ref_", 2.0)):
        # Exact: the window holds only the alternating samples (rounding only); a window
        # that started at x >= taper (0.75 s) would hold 16 samples 50x larger.
        assert cols[prefix + "ride_dlc"] == pytest.approx(scale * TYRE / LOAD, rel=1e-12)
        assert cols[prefix + "ride_sws_rms"] == pytest.approx(scale * SUSP, rel=1e-12)
        assert cols[prefix + "ride_sws_peak"] == pytest.approx(scale * SUSP, rel=1e-12)
        # The IIR Wk is within 0.01% of the analog one below 8 Hz; the Wk filter's start-up
        # transient (time constant 0.56 s) adds well under 1e-3 to an RMS over 59 s.
        assert cols[prefix + "ride_a_w"] == pytest.approx(scale * float(iso2631.wk_magnitude(F_SEAT)) / math.sqrt(2),
                                                          rel=1e-3)


def test_other_scenarios_are_measured_over_the_whole_record():
    cols = EXTRAS["ride"](_synthetic_run("pothole", duration=2.0))
    n = 2001  # samples; 766 of them (0 to 765) before x reaches taper + radius
    assert cols["ride_sws_peak"] == pytest.approx(50 * SUSP, rel=1e-12)
    assert cols["ride_sws_rms"] == pytest.approx(SUSP * math.sqrt((766 * 50**2 + (n - 766)) / n), rel=1e-12)


def test_a_road_too_short_for_the_window_is_refused_in_one_line():
    # x reaches 0 m of the 5.31 m needed; in a sweep the run becomes a failed row with this error.
    with pytest.raises(QcError, match=r"ends at x = 0 m, before the wheel is past the roughness' fade-in .*longer"):
        EXTRAS["ride"](_synthetic_run(duration=0.5))


def test_the_paper_and_a_sweep_row_measure_the_same_run_alike():
    # One EV run on class C at 20 m/s, 1.5 s (the window from 0.77 s), through the paper
    # (run_road_case) and through a sweep row with extras = ["ride"], as a worker computes it
    # (and as the ev-retune study reads it). Exactly equal: MuJoCo is deterministic, a sweep
    # row equals a single run, and both measure over one window with one definition.
    spec = parse_spec('scenario = "iso_road"\nextras = ["ride"]\n[fixed]\nvehicle = "ev"\nroad_class = "C"\n'
                      'speed = 20.0\nseed = 0\nduration = 1.5\n')
    (config,) = points.expand(spec)
    (record,) = driver.run_chunk((config,))
    row = record.to_row(config)
    assert row["status"] == "ok", row["error"]
    case = paper.run_road_case(paper.RoadCaseSpec("ev", "C", 20.0, 1.5, 0))
    for prefix, metrics in (("", case.engine), ("ref_", case.reference)):
        for column, field in (("ride_a_w", "a_w"), ("ride_dlc", "dtl_ratio"), ("ride_sws_rms", "susp_rms_m"),
                              ("ride_sws_peak", "susp_peak_m")):
            assert row[prefix + column] == getattr(metrics, field), prefix + column
