"""``qc-mujoco validate``: its pieces on small inputs, and the command on a tiny matrix."""

import json

import mujoco
import numpy as np
import pytest
from scipy import signal

import linear_ref
from qc_mujoco import model, validate
from qc_mujoco.cli import main

GRADED = [i for i in model.INTEGRATORS if i != "RK4"]  # what mjd_transitionFD linearises

# A matrix small enough for a test (~10 s with the figures): one car, three timesteps of
# the road step, one pothole cell, a 5 s multisine period.
TINY = validate.QUICK.replace(
    name="tiny", vehicles=("ice",), convergence_scenarios=("road_step",),
    convergence_timesteps=(2e-3, 1e-3, 5e-4), mode_timesteps=(1e-3, 1e-4, 1e-5),
    map_speeds=(1.0,), map_depths=(0.03,), map_lengths=(0.6,), fr_period_s=5.0, fr_periods=1)


@pytest.mark.parametrize("order", [1.0, 2.0, 4.0])
def test_order_fit_recovers_a_known_slope_and_skips_the_floor(order):
    dt = 2e-3 / 2.0 ** np.arange(8)
    errors = 0.3 * (dt / 1e-3) ** order
    floor = errors < 1e-11
    # Below round-off the error stops falling and scatters: those points must not count.
    errors[floor] = 3e-13 * (1 + np.arange(floor.sum()) % 3)
    fit = validate.fit_order(dt, errors)
    assert fit.order == pytest.approx(order, rel=1e-9)  # exact power law on the points used
    np.testing.assert_array_equal(fit.used, ~floor)


def test_order_fit_needs_three_points_above_the_floor():
    fit = validate.fit_order([2e-3, 1e-3, 5e-4], [1e-10, 1e-12, 1e-13])
    assert np.isnan(fit.order) and fit.used.sum() == 1


def test_mjd_transition_fd_refuses_rk4():
    built = model.build("ice", kinematic=True, integrator="RK4", timestep=1e-3)
    with pytest.raises(mujoco.FatalError, match="RK4"):
        validate.transition_fd(built)


def test_step_differences_reproduce_mjd_transition_fd():
    # The plain implementation (differences of mj_step) against MuJoCo's own.
    built = model.build("ev", kinematic=True, integrator="Euler", timestep=1e-3)
    np.testing.assert_allclose(validate.transition_by_steps(built), validate.transition_fd(built),
                               atol=1e-8)  # both centred, eps 1e-6: exact for this linear model up to round-off


@pytest.mark.parametrize("integrator", GRADED)
@pytest.mark.parametrize("vehicle", ["ice", "ev"])
def test_modes_from_mjd_transition_fd_at_10us_match_the_reference(vehicle, integrator):
    built = model.build(vehicle, kinematic=True, integrator=integrator, timestep=1e-5)
    found, method, _ = validate.linearised_modes(built)
    ref = linear_ref.modes(linear_ref.PRESETS[vehicle])
    assert method == "mjd_transitionFD"
    assert sorted(found.labels) == sorted(ref.labels)
    order = [found.labels.index(label) for label in ref.labels]
    # First-order integrators are off by ~(omega dt): 0.06% at worst here; the bound is 0.2%.
    np.testing.assert_allclose(found.freqs_hz[order], ref.freqs_hz, rtol=2e-3)
    np.testing.assert_allclose(found.damping_ratios[order], ref.damping_ratios, rtol=2e-3)


def test_transfer_estimate_of_a_known_filter():
    # A second-order low-pass (2 Hz, zeta 0.3) driven by the multisine: the estimate at the
    # excited lines is its exact response (periodic input, rectangular window, no leakage).
    dt, period = 1e-3, 5.0
    t, u, lines = validate.multisine(period_s=period, periods=2, timestep=dt, band_hz=(0.5, 20.0), rms_m=1.0)
    wn, zeta = 2 * np.pi * 2.0, 0.3
    system = signal.dlti(*signal.cont2discrete(([wn**2], [1, 2 * zeta * wn, wn**2]), dt, method="bilinear")[:2],
                         dt=dt)
    _, y = signal.dlsim(system, u)
    n = round(period / dt)
    tf = validate.estimate_transfer(u[n:3 * n], {"y": y[n:3 * n, 0]}, fs=1 / dt, nperseg=n)
    band = np.isin(np.round(tf.freqs_hz, 9), np.round(lines, 9))
    _, exact = signal.dfreqresp(system, 2 * np.pi * tf.freqs_hz[band] * dt)
    err_db = 20 * np.log10(np.abs(tf.H["y"][band] / exact))
    assert band.sum() == lines.size
    assert np.abs(err_db).max() < 1e-6  # dB: what is left of the start-up transient after one period
    assert tf.coherence["y"][band].min() > 0.999


def test_engine_transfer_estimate_within_half_a_db_where_coherent():
    freq = validate.frequency_response(TINY)
    assert freq.max_error_db < 0.5
    for name in validate.BODE_OUTPUTS:
        assert freq.coherence["ice"][name].min() > 0.95
        # The whole residual is the road's zero-order hold in the engine (sinc(f dt)).
        np.testing.assert_allclose(freq.error_db["ice"][name], freq.hold_db, atol=1e-4)


@pytest.fixture
def tiny(monkeypatch):
    monkeypatch.setattr(validate, "QUICK", TINY)


def test_validate_passes_writes_the_report_and_exits_0(tiny, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["validate", "--quick", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "PASSED: every check" in text and "RK4 order of convergence" in text
    names = {p.name for p in out.iterdir()}
    assert {"report.md", "data.json", "convergence.png", "modes_frequency.png", "modes_damping.png",
            "frequency_response.png", "agreement_nrmse.png", "agreement_lift_off.png"} <= names
    data = json.loads((out / "data.json").read_text())
    assert data["summary"]["passed"] is True and "convergence" in data


def test_a_failing_check_exits_1_and_json_has_the_promised_keys(tiny, monkeypatch, tmp_path, capsys):
    # No engine meets a 0 dB bound: the Bode check must fail, and only it.
    monkeypatch.setattr(validate, "QUICK", TINY.replace(bode_tolerance_db=0.0))
    assert main(["validate", "--quick", "--json", "--out", str(tmp_path / "r")]) == 1
    data = json.loads(capsys.readouterr().out)
    assert data["passed"] is False
    assert [c["name"] for c in data["checks"] if not c["passed"]] == data["failed"]
    assert len(data["failed"]) == 1 and "Bode" in data["failed"][0]
    for check in data["checks"]:
        assert set(check) == {"name", "passed", "detail"}
    for integ in model.INTEGRATORS:
        entry = data["convergence"][integ]
        assert "order" in entry and len(entry["error"]) == len(TINY.convergence_timesteps)
    assert data["convergence"]["RK4"]["order"] >= 3.5
    assert 0.8 <= data["convergence"]["Euler"]["order"] <= 1.2
    for integ in GRADED:
        row = data["modes"][integ]["by_timestep"]["1e-05"]["ice"]
        assert {"mujoco_freqs_hz", "reference_freqs_hz", "freq_rel_error"} <= set(row)
        assert max(abs(e) for e in row["freq_rel_error"]) < 0.002
    assert "excluded_from_mjd_transitionFD" in data["modes"]["RK4"]
    fr = data["frequency_response"]
    assert fr["band_hz"] == [0.5, 20.0] and fr["coherence_threshold"] == 0.95 and fr["max_error_db"] < 0.5
    assert len(data["agreement_map"]["cells"]) == 1


@pytest.mark.parametrize("where", ["under_a_file", "is_a_file"])
def test_bad_out_is_one_line_and_exit_2(where, tmp_path, capsys):
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a folder")
    out = blocker / "report" if where == "under_a_file" else blocker
    assert main(["validate", "--quick", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("qc-mujoco validate: error:") and "file.txt" in err[0]
