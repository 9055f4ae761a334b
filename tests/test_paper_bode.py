"""qc_mujoco.analyses.paper's Bode plot: the paper's Bode claims against an independent frequency
response, the -180 degree crossing, MuJoCo's sine runs, the paper's bands, Table 2's
derived constants."""

import dataclasses
import math

import numpy as np
import pytest

from linear_ref import EV, ICE, frequency_response
from qc_mujoco.analyses import paper

DT = 1e-3  # [s] the sine runs' grid


def test_coil_spring_and_the_eq4_misprint():
    k = paper.derived_constants()
    # Eqs 1-3: K = G d^4 / (64 n r^3) with the paper's coil, written out here.
    assert k.coil.k_eqs_1_3 == pytest.approx(79.3e9 * 0.014**4 / (64 * 5 * 0.060**3), rel=1e-12)
    assert round(k.coil.k_eqs_1_3) == 44_074  # paper-notes: "about 44,074 N/m"
    assert k.coil.k_table2 == 44_070.0
    ice = k.damping["ice"]
    assert ice.eq4_printed == pytest.approx(math.sqrt(44_070 * 110) / math.sqrt(2), rel=1e-12)
    assert round(ice.eq4_printed) == 1557  # not Table 2's 2969
    assert ice.sqrt_ks_ms_plus_mds == pytest.approx(2968.8, abs=0.05)  # sqrt(44,070 x 200)
    assert ice.table2 == 2969.0
    assert ice.zeta_table2 == pytest.approx(0.5, abs=1e-4)  # c = sqrt(k m) is zeta = 1/2
    assert k.damping["ev"].sqrt_ks_ms_plus_mds == pytest.approx(3113.8, abs=0.05)
    assert k.seat.k_seat_over_k_susp == 4.0
    assert [m.label for m in k.modes["ice"]] == ["body", "wheel", "seat"]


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
        got = checks.vehicles[name]
        # The module's band grid steps 1 mHz; the magnitude changes < 6 dB/Hz and the phase
        # < 40 deg/Hz there, so sampling differs by < 0.01 dB and < 0.05 deg.
        assert got.magnitude_max_db == pytest.approx(mag.max(), abs=0.01)
        assert got.phase_min_deg == pytest.approx(phase.min(), abs=0.05)
        assert got.crosses_minus_180_in_band == bool(np.any(phase <= -180.0))
    holds = checks.holds
    assert holds.no_minus_180_crossover_in_band and holds.magnitude_below_10db_in_band
    diff_db = np.abs(20 * np.log10(np.abs(gains["ev"]) / np.abs(gains["ice"])))
    assert checks.difference.band_max_abs_db == pytest.approx(diff_db.max(), abs=0.01)  # as above
    assert holds.ev_differs_slightly_in_band == (diff_db.max() <= paper.SLIGHT_DB
                                                    and checks.difference.band_max_abs_deg <= paper.SLIGHT_PHASE_DEG)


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
        assert checks.vehicles[name].minus_180_at_hz == pytest.approx(crossing, abs=0.005)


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


def test_sine_gains_against_the_frequency_response():
    cfg = dataclasses.replace(paper.QUICK, sine_freqs_hz=(1.0, 5.0, 12.0))
    sines = paper.sine_gains(cfg)
    dt = 1e-3  # the sine scenario's timestep
    for name, p in (("ice", ICE), ("ev", EV)):
        s = sines[name]
        f = s.freqs_hz
        h = frequency_response(p, f, input="road_disp")["seat_disp"]
        # Both runs see the road held for a step (zero-order hold): a delay of dt/2, then
        # the continuous response. What remains: the transient after SINE_SETTLE_S (e^-11,
        # 2e-5) and the hold's amplitude droop ((w dt)^2 / 24 = 2.4e-4 at 12 Hz).
        expected = h * np.exp(-1j * 2 * np.pi * f * dt / 2)
        assert np.max(np.abs(s.reference / expected - 1)) < 5e-4, name
        assert np.max(np.abs(s.engine / expected - 1)) < 5e-4, name
        # MuJoCo against its run's reference: the integrator alone.
        assert s.dev_db < 1e-3 and s.dev_deg < 1e-2, name
        assert s.dev_db == pytest.approx(np.max(np.abs(20 * np.log10(np.abs(s.engine / s.reference)))))
