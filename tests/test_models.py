"""The MJCF models as runs build them: they carry the paper's presets, start at static
equilibrium, their tyre contact adds no spring of its own, and the built model's hash names
the model simulated. (tests/test_model_files.py checks the shipped files as files;
tests/test_model_stops.py the suspension stops.)"""

import dataclasses
import hashlib
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from linear_ref import EV, GRAVITY, ICE, PRESETS, QuarterCarParams
from qc_mujoco.sim import model
from qc_mujoco.scenario import terrain
from qc_mujoco.errors import QcError

VEHICLES = ["ice", "ev"]


def _fields(p: QuarterCarParams) -> dict:
    return dataclasses.asdict(p)


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_shipped_xml_carries_exactly_the_preset(vehicle):
    shipped = mujoco.MjModel.from_xml_path(str(model.model_path(vehicle)))
    got, want = _fields(model.read_params(shipped)), _fields(PRESETS[vehicle])
    # The XML holds the same decimal numbers as the preset; m_wheel is a sum of two of them.
    for name in want:
        assert got[name] == pytest.approx(want[name], rel=1e-12), name


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_shipped_rest_lengths_equal_those_apply_params_computes(vehicle):
    shipped = mujoco.MjModel.from_xml_path(str(model.model_path(vehicle)))
    spec = model.load_spec(vehicle)
    model.apply_params(spec, PRESETS[vehicle])
    built = spec.compile()
    # The XML writes rest lengths to 9 decimals (1 nm); apply_params computes them exactly.
    np.testing.assert_allclose(shipped.tendon_lengthspring, built.tendon_lengthspring, atol=1e-9)
    np.testing.assert_array_equal(shipped.body_mass, built.body_mass)


def test_any_params_round_trip_through_the_spec():
    p = ICE.replace(m_wheel=61.5, k_susp=51234.0, c_tyre=120.0, wheel_radius=0.33, m_seat=77.0)
    built = model.build("ice", p)
    assert _fields(model.read_params(built.model)) == pytest.approx(_fields(p), rel=1e-12)


def _drift(built: model.BuiltModel, seconds: float = 1.0) -> float:
    m = built.model
    d = mujoco.MjData(m)
    d.qpos[:] = built.qpos_eq
    worst = 0.0
    for _ in range(int(round(seconds / m.opt.timestep))):
        mujoco.mj_step(m, d)
        worst = max(worst, float(np.abs(d.qpos - built.qpos_eq).max()))
    assert not any(d.warning[w].number for w in mujoco.mjtWarning.__members__.values() if w.name != "mjNWARNING")
    return worst


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize("kinematic", [False, True], ids=["contact", "kinematic"])
def test_no_mass_moves_on_a_flat_road(vehicle, kinematic):
    built = model.build(vehicle, terrain=terrain.flat(-5, 5), kinematic=kinematic)
    assert _drift(built) <= 1e-6  # m in 1 s: the bound


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_shipped_model_stands_still_as_loaded(vehicle):
    # Opened as it is (the scene at qpos0, as in the viewer), the car sinks only by the
    # contact's static penetration, ~30-40 um, and rings about it: it stands on the road.
    m = mujoco.MjModel.from_xml_path(str(model.models_dir() / f"scene_{vehicle}.xml"))
    d = mujoco.MjData(m)
    for _ in range(1000):
        mujoco.mj_step(m, d)
    assert np.abs(d.qpos - m.qpos0).max() < 1e-4  # m: 0.1 mm, against a 17-24 mm tyre deflection


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_shipped_home_keyframe_is_the_static_equilibrium(vehicle):
    m = mujoco.MjModel.from_xml_path(str(model.models_dir() / f"scene_{vehicle}.xml"))
    home = m.key("home").qpos
    np.testing.assert_allclose(home, model.static_equilibrium(m, kinematic=False), atol=1e-12)  # 9 digits in XML
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    worst = 0.0
    for _ in range(1000):  # 1 s at 1 ms
        mujoco.mj_step(m, d)
        worst = max(worst, float(np.abs(d.qpos - home).max()))
    assert worst <= 1e-6  # the bound, for the XML as shipped


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_static_tyre_deflection_has_no_contact_spring(vehicle):
    """Drop the car with unloaded springs onto the road (validate's measurement): the hub
    sinks by the weight over k_tyre, within the issue's 0.5%, so the contact adds (almost)
    no compliance; and the road carries the whole weight."""
    from qc_mujoco.sim.model import static_tyre_deflection

    p = PRESETS[vehicle]
    sink, expected, road = static_tyre_deflection(vehicle)
    assert expected == pytest.approx(p.total_mass * GRAVITY / p.k_tyre)
    assert sink == pytest.approx(expected, rel=0.005)
    # 1e-5: after 8 s of damped settling the residual ringing is ~1e-6 of the load.
    assert road == pytest.approx(p.total_mass * GRAVITY, rel=1e-5)


@pytest.mark.parametrize("representation", ["boxes", "heightfield"])
def test_terrain_geometry_is_the_profile_the_reference_rolls_over(representation):
    """Press the tread 20 um into the rolling-wheel envelope that terrain.road_input
    computes: the penetration MuJoCo's collision finds equals the one found by brute force
    against the profile's polyline, on the flat, on the flanks and on the crest of the bump:
    both geometries are that polyline."""
    prof = terrain.bump(height=0.08, length=3.7, x_min=-3, x_max=7, uniform=True)
    b = model.build("ice", terrain=prof, representation=representation)
    m, R = b.model, ICE.wheel_radius
    d = mujoco.MjData(m)
    for x in (-1.0, 0.4, 0.9, 1.85, 3.2):
        d.qpos[:] = b.qpos_eq
        d.qpos[b.joint_qpos("carriage_x")] = x - model.CARRIAGE_START
        d.qpos[b.joint_qpos("tread_z")] = terrain.road_input(prof, [x], R)[0] - 20e-6
        mujoco.mj_forward(m, d)
        dist = min(d.contact[i].dist for i in range(d.ncon))
        centre = d.geom_xpos[m.geom("tread").id]
        xs = np.linspace(x - 2 * R, x + 2 * R, 400_001)  # 3 um spacing: sampling error < 1e-10 m
        brute = np.hypot(xs - centre[0], prof.height(xs) - centre[2]).min() - R
        assert -20e-6 - 1e-12 < brute < -19e-6  # 20 um, seen along the slope's normal
        # 1e-8 m: 0.05% of the penetration, the collision solvers' tolerance and better.
        assert dist == pytest.approx(brute, abs=1e-8), x


def test_build_rejects_a_wheel_lighter_than_its_tread():
    with pytest.raises(QcError, match="m_wheel must be at least 1 kg"):
        model.build("ice", ICE.replace(m_wheel=0.5))


def test_unknown_vehicle_lists_the_known_ones():
    with pytest.raises(QcError, match=r"unknown vehicle 'van'; available: ice, ev"):
        model.model_path("van")


def test_unknown_integrator_lists_the_known_ones():
    with pytest.raises(QcError, match="unknown integrator 'rk45'; available: Euler, implicit, implicitfast, RK4, discrete"):
        model.build("ev", EV, integrator="rk45")


@pytest.mark.parametrize("timestep", [0.0, -1e-3, float("nan"), 1.0])
def test_bad_timestep_raises(timestep):
    with pytest.raises(QcError, match=r"timestep must be a finite number in \(0, 0.1\] s"):
        model.build("ev", EV, timestep=timestep)


def test_layout_reads_the_rest_positions_from_the_mjcf():
    lay = model.layout("ev")
    m = mujoco.MjModel.from_xml_path(str(model.model_path("ev")))
    assert lay.body_z == pytest.approx(m.geom("body_mass").pos[2])
    assert lay.seat_bottom == pytest.approx(m.site("seat_bottom").pos[2])
    assert lay.wheel_radius == pytest.approx(EV.wheel_radius)
    assert model.layout("ev", EV.replace(wheel_radius=0.35)).wheel_radius == pytest.approx(0.35)


# --- Provenance: BuiltModel.model_hash is the hash of the model simulated -----------------

def test_built_model_hash_is_the_compiled_model_s_own():
    built = model.build("ev", terrain=terrain.flat(-5, 5))
    buffer = np.zeros(mujoco.mj_sizeModel(built.model), dtype=np.uint8)
    mujoco.mj_saveModel(built.model, None, buffer)
    assert built.model_hash == hashlib.sha256(buffer.tobytes()).hexdigest()
    # ... and not the shipped file's, which names where the run started.
    assert model.model_hash("ev") == hashlib.sha256(model.model_path("ev").read_bytes()).hexdigest()
    assert built.model_hash != model.model_hash("ev")


def test_built_model_hash_is_the_same_for_the_same_inputs_in_another_process():
    here = model.build("ice", ICE.replace(m_wheel=60.0), terrain=terrain.pothole(depth=0.05)).model_hash
    again = model.build("ice", ICE.replace(m_wheel=60.0), terrain=terrain.pothole(depth=0.05)).model_hash
    code = ("from linear_ref import ICE; from qc_mujoco.sim import model; from qc_mujoco.scenario import terrain; "
            "print(model.build('ice', ICE.replace(m_wheel=60.0), terrain=terrain.pothole(depth=0.05)).model_hash)")
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert here == again == other


@pytest.mark.parametrize("change", [
    {"params": ICE.replace(m_wheel=60.0)},
    {"params": ICE.replace(m_seat=90.00001)},  # 7th significant digit: MuJoCo's XML would not show it
    {"params": ICE.replace(k_susp=44070.0001)},
    {"terrain": terrain.pothole(depth=0.05)},
    {"representation": "heightfield", "terrain": terrain.bump(uniform=True)},
    {"kinematic": True},
    {"integrator": "Euler"},
    {"timestep": 5e-4},
], ids=["m_wheel", "m_seat_7th_digit", "k_susp_7th_digit", "terrain", "heightfield", "kinematic", "integrator",
        "timestep"])
def test_built_model_hash_changes_with_every_input(change):
    base = model.build("ice", ICE, terrain=terrain.pothole())
    options = {"terrain": terrain.pothole(), **change}
    assert model.build("ice", options.pop("params", ICE), **options).model_hash != base.model_hash


def test_a_copy_with_another_compiled_model_hashes_that_model():
    built = model.build("ev")
    other = built.model.__copy__()
    other.geom_solref[other.geom("tread").id] = [0.01, 1.0]
    assert dataclasses.replace(built, model=other).model_hash != built.model_hash
