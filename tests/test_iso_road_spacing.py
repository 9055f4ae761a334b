"""The ISO road's grid (``spacing``, 10 cm by default): the same road as the 2 cm grid to within
what a wheel can feel, its default step following the rule, bad spacings refused."""

import numpy as np
import pytest

from linear_ref import EV, simulate_contact
from qc_mujoco.cli import main
from qc_mujoco.errors import QcError
from qc_mujoco.scenario import defaults, scenarios

DT = 2e-4  # [s] the references' grid: 4-10 samples per wheel-hop period and below each road sample's transit


def _response(spacing, *, road_class="C", speed=20.0, seed=0):
    sc = scenarios.make("iso_road", road_class=road_class, speed=speed, seed=seed, spacing=spacing, duration=3.0)
    t = sc.time_grid(DT)
    return sc, simulate_contact(EV, t, road=sc.inputs(t, EV.wheel_radius).road)


def test_the_default_grid_is_10_cm():
    sc = scenarios.make("iso_road")
    assert sc.options["spacing"] == 0.1
    assert np.allclose(np.diff(sc.profile.x), 0.1)


@pytest.mark.parametrize("road_class, speed", [("A", 24.0), ("C", 20.0), ("E", 12.0)])
def test_the_10_cm_road_is_the_2_cm_road_for_the_car(road_class, speed):
    # Both grids sample one seeded spectrum below 2.83 cycle/m (the 0.35 m wavelength: 3.5 points
    # at 10 cm, 17 at 2 cm), and the rolling wheel (0.31 m) bridges what lies between the samples.
    # Measured on 51 roads (iso_road_grid.py): at most 0.112% NRMSE between the exact references; the bound,
    # 0.5%, is a quarter of the 2% terrain tolerance, so the grid cannot decide a verdict alone.
    _, fine = _response(0.02, road_class=road_class, speed=speed)
    _, coarse = _response(0.1, road_class=road_class, speed=speed)
    for name in ("seat_disp", "body_disp", "wheel_disp"):
        a, b = fine[name], coarse[name]
        nrmse = np.sqrt(np.mean((a - b) ** 2)) / np.ptp(a)
        assert nrmse < 0.005, (name, nrmse)


def test_the_default_step_follows_the_grid():
    # The rule (scenario.defaults, iso_road) grows with the road sample's transit time T^0.5; on a
    # road rougher than class C it is capped at 0.1 ms (flight times on class D roads at 20-30 m/s
    # missed their tolerance at 125-173 us), on class A-C (no flight to time) at SMOOTH_DT_MAX.
    for road_class, cap in (("C", defaults.SMOOTH_DT_MAX), ("D", 1e-4)):
        steps = [scenarios.make("iso_road", road_class=road_class, spacing=s).timestep for s in (0.02, 0.05, 0.1, 0.17)]
        assert steps == sorted(steps) and max(steps) <= cap, (road_class, steps)
        assert (steps[0] < steps[-1]) if road_class == "C" else steps[-1] == cap
    assert 1.5e-4 < scenarios.make("iso_road").timestep < defaults.SMOOTH_DT_MAX  # class C at 20 m/s
    assert scenarios.make("iso_road").integrator == "Euler"


@pytest.mark.parametrize("bad", [0, 0.01, -0.1, 0.2, float("nan"), float("inf")])
def test_a_spacing_outside_the_iso_band_is_refused(bad):
    with pytest.raises(QcError, match=r"spacing must be a finite number >= 0.02 and <= 0.17 m"):
        scenarios.make("iso_road", spacing=bad)


def test_the_command_line_refuses_a_bad_spacing_in_one_line(capsys):
    assert main(["run", "--scenario", "iso_road", "--spacing", "0.5", "--no-recording", "--no-cache"]) == 2
    err = capsys.readouterr().err
    assert "spacing must be a finite number >= 0.02 and <= 0.17 m, got 0.5" in err and err.count("\n") == 1


def test_spacing_applies_to_iso_road_only(capsys):
    assert main(["run", "--scenario", "pothole", "--spacing", "0.1", "--no-recording", "--no-cache"]) == 2
    assert "--spacing do not apply to scenario 'pothole'" in capsys.readouterr().err
