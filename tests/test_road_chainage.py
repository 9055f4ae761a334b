"""Roads whose distances do not start at 0 m (a measured road's chainage) run, are graded
like every terrain run, and report the file's own distances; a road that does not lie
under the wheel is said to be the cause, never the timestep."""

import mujoco
import numpy as np
import pytest

from qc_mujoco.sim import model
from qc_mujoco.scenario import roadfile, scenarios, terrain
from qc_mujoco.pipeline import runner
from qc_mujoco.cli import main
from qc_mujoco.errors import QcError

SPEED, DURATION = 5.0, 1.2  # m/s, s: the wheel (2.5 m of lead-in) reaches 3.5 m of the wavy road


def wavy_csv(tmp_path, start, *, name="wavy.csv", dx=0.01, n=1201, digits=6):
    """A 12 m road on a uniform grid from ``start`` [m]: flat for 1 m, then a 2 cm wave of
    1.7 m wavelength, written with ``digits`` decimals (as a measuring tool would)."""
    k = np.arange(n)
    rel = k * dx
    z = 0.02 * np.sin(2 * np.pi * rel / 1.7) * (rel > 1.0)
    lines = [f"{start + d:.{digits}f},{h:.6f}" for d, h in zip(rel, z)]
    path = tmp_path / name
    path.write_text("distance [m],height [m]\n" + "\n".join(lines) + "\n")
    return str(path)


def test_a_road_starting_at_1200_m_runs_exactly_as_the_same_road_at_0_m(tmp_path):
    # Independent: the same heights starting at 0 m, which ran before chainage was supported.
    at_zero = scenarios.make("road", road=wavy_csv(tmp_path, 0.0, name="a.csv"), speed=SPEED, duration=DURATION)
    far = scenarios.make("road", road=wavy_csv(tmp_path, 1200.0, name="b.csv"), speed=SPEED, duration=DURATION)
    assert far.options["road_start"] == 1200.0 and at_zero.options["road_start"] == 0.0
    assert far.representation == at_zero.representation == "heightfield"
    # At RK4 0.2 ms, the setting the 1e-7 below was measured at (Euler, the default, amplifies
    # the extent's round-off in the accelerations' largest errors to ~1e-6).
    a, b = (runner.run("ev", sc, integrator="RK4", timestep=2e-4) for sc in (at_zero, far))
    assert a.verdict == b.verdict == "pass"
    for name, m in a.comparison.channels.items():
        other = b.comparison.channels[name]
        # The file's distances at 1200 m carry 6 decimals, as at 0 m: the moved grids agree
        # to ~1e-12 m, so the runs agree to round-off of the heightfield's extent, 1e-7.
        for key in ("nrmse", "max_abs_error", "peak_engine", "peak_reference"):
            assert getattr(other, key) == pytest.approx(getattr(m, key), rel=1e-7, abs=1e-12), (name, key)


def test_uniform_1_mm_grid_at_12_km_is_one_uniform_grid_for_reader_and_terrain(tmp_path):
    path = wavy_csv(tmp_path, 12000.0, dx=0.001, n=12001, digits=6)
    road = roadfile.load(path)
    assert road.profile.uniform and road.start == 12000.0
    np.testing.assert_allclose(np.diff(road.profile.x), 0.001, rtol=1e-8)  # snapped: 2e-12 m round-off at 12 km
    # terrain.sampled takes what the reader takes (one rule, relative to the spacing).
    x = 12000.0 + 0.001 * np.arange(1000)
    assert terrain.sampled(x, np.zeros(x.size)).uniform
    assert scenarios.make("road", road=path, speed=SPEED, duration=DURATION).representation == "heightfield"


@pytest.mark.parametrize("moved, within", [(2e-3, False), (-5e-5, True)], ids=["0.2% of the spacing", "-0.005%"])
def test_uniformity_rule_is_relative_to_the_spacing_the_same_for_both(moved, within, tmp_path):
    # The rule: every x within 1e-4 of the spacing from x0 + k dx, wherever x0 lies.
    x = 12000.0 + 0.01 * np.arange(50)
    x[20] += moved * 0.01  # one sample off the grid by this fraction of the spacing
    z = 0.01 * (np.arange(50) % 3)
    if within:
        assert terrain.sampled(x, z).uniform
    else:
        with pytest.raises(QcError, match="a sampled road needs a uniform, increasing x grid"):
            terrain.sampled(x, z)
    path = tmp_path / "r.csv"
    path.write_text("".join(f"{float(a)!r},{float(b)!r}\n" for a, b in zip(x, z)))
    assert roadfile.load(path).profile.uniform == within


def test_cli_runs_a_road_far_from_0_m_and_reports_its_distances(tmp_path, capsys):
    path = wavy_csv(tmp_path, 1200.0)
    code = main(["run", "--scenario", "road", "--road", path, "--speed", str(SPEED), "--duration", str(DURATION),
                 "--no-recording"])
    out = capsys.readouterr()
    assert code == 0, out.err
    assert "verdict: PASS" in out.out and "road_start=1200" in out.out


def test_a_wall_is_named_at_its_distance_in_the_file(tmp_path, capsys):
    path = tmp_path / "wall.csv"
    path.write_text("1000,0\n1005,0\n1005,0.2\n1050,0.2\n")  # a 0.2 m step at 1005 m
    assert main(["run", "--scenario", "road", "--road", str(path), "--no-recording"]) == 2
    err = capsys.readouterr().err
    assert "has a wall near distance 1004." in err and err.count("\n") == 1, err


def test_a_road_not_under_the_wheel_is_blamed_not_the_timestep():
    with pytest.raises(QcError, match=r"spans x = 10 to 20 m, not under the wheel at its rest position x = -1 m") as e:
        model.build("ev", terrain=terrain.flat(10.0, 20.0))
    assert "timestep" not in str(e.value)
    with pytest.raises(QcError, match=r"is at z = 0.05 m under the wheel at its rest position"):
        model.build("ev", terrain=terrain.Profile(np.array([-5.0, 5.0]), np.array([0.05, 0.05])))


def test_static_equilibrium_says_when_the_tread_touches_nothing():
    # A model compiled without build's check: the road lies 10 m away from the wheel.
    spec = model.load_spec("ev")
    model.apply_params(spec, model.PRESETS["ev"])
    for key in list(spec.keys):
        spec.delete(key)
    model.set_terrain(spec, terrain.flat(10.0, 20.0))
    model.set_integrator(spec, "RK4", 2e-4)
    compiled = spec.compile()
    with pytest.raises(QcError, match="the tread touches no road at its rest position x = -1 m") as e:
        model.static_equilibrium(compiled, kinematic=False)
    assert "timestep" not in str(e.value)
    assert isinstance(compiled, mujoco.MjModel)
