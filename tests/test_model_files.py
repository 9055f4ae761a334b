"""The shipped MJCF files as files, the way MuJoCo Menagerie tests its models: every file
compiles on its own, every scene steps for 1 s from its home keyframe with no MuJoCo
warning, every element is named, the numbers are the presets, and the scene's road is the
one runs get by default."""

import shutil

import mujoco
import numpy as np
import pytest

from linear_ref import PRESETS
from qc_mujoco.sim import model

VEHICLES = list(model.VEHICLES)
SHIPPED = tuple(sorted(model.models_dir().glob("*.xml")))  # each meant to be opened on its own
SCENES = [p for p in SHIPPED if p.name.startswith("scene_")]
SECONDS = 1.0  # Menagerie's model test steps each scene for 1 s


def _warnings(d: mujoco.MjData) -> dict:
    return {w.name: d.warning[w].number for w in mujoco.mjtWarning.__members__.values()
            if w.name != "mjNWARNING" and d.warning[w].number}


def test_models_folder_holds_a_vehicle_file_and_a_scene_per_car_and_a_readme():
    assert {p.name for p in SHIPPED} == {f"{v}.xml" for v in VEHICLES} | {f"scene_{v}.xml" for v in VEHICLES}
    assert (model.models_dir() / "README.md").is_file()
    for v in VEHICLES:
        assert model.model_path(v) in SHIPPED and (model.models_dir() / f"scene_{v}.xml") in SHIPPED


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_vehicle_file_compiles_alone(vehicle, tmp_path):
    # Copied alone into an empty folder: it needs no other file.
    alone = shutil.copy(model.model_path(vehicle), tmp_path)
    m = mujoco.MjModel.from_xml_path(str(alone))
    assert m.nbody == 6 and m.ntendon == 3 and m.nkey == 0  # world, carriage, seat, body, wheel, tread


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_scene_compiles_with_only_its_vehicle_file(vehicle, tmp_path):
    shutil.copy(model.model_path(vehicle), tmp_path)
    scene = shutil.copy(model.models_dir() / f"scene_{vehicle}.xml", tmp_path)
    m = mujoco.MjModel.from_xml_path(str(scene))
    assert m.key("home").id == 0 and m.nlight >= 1 and m.ncam >= 1


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_file_steps_one_second_without_a_warning(path):
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    if m.nkey:
        mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    for _ in range(int(round(SECONDS / m.opt.timestep))):
        mujoco.mj_step(m, d)
    assert _warnings(d) == {}, f"{path.name}: MuJoCo warnings {_warnings(d)}"
    assert np.all(np.isfinite(d.qpos))


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.name)
def test_every_body_joint_geom_site_tendon_actuator_and_sensor_is_named(path):
    m = mujoco.MjModel.from_xml_path(str(path))
    kinds = {mujoco.mjtObj.mjOBJ_BODY: m.nbody, mujoco.mjtObj.mjOBJ_JOINT: m.njnt, mujoco.mjtObj.mjOBJ_GEOM: m.ngeom,
             mujoco.mjtObj.mjOBJ_SITE: m.nsite, mujoco.mjtObj.mjOBJ_TENDON: m.ntendon,
             mujoco.mjtObj.mjOBJ_ACTUATOR: m.nu, mujoco.mjtObj.mjOBJ_SENSOR: m.nsensor}
    unnamed = [(kind.name, i) for kind, n in kinds.items() for i in range(n)
               if not (kind == mujoco.mjtObj.mjOBJ_BODY and i == 0) and not mujoco.mj_id2name(m, kind, i)]
    assert unnamed == []


@pytest.mark.parametrize("vehicle", VEHICLES)
@pytest.mark.parametrize("which", ["vehicle", "scene"])
def test_shipped_files_carry_exactly_the_preset(vehicle, which):
    path = model.model_path(vehicle) if which == "vehicle" else model.models_dir() / f"scene_{vehicle}.xml"
    got = model.read_params(mujoco.MjModel.from_xml_path(str(path))).to_dict()
    want = PRESETS[vehicle].to_dict()
    # The XML holds the same decimal numbers as the preset; m_wheel is a sum of two of them.
    assert got == pytest.approx(want, rel=1e-12)


def _element_names(m: mujoco.MjModel) -> dict:
    kinds = ("body", "jnt", "geom", "site", "tendon", "actuator", "sensor")
    return {k: [mujoco.mj_id2name(m, getattr(mujoco.mjtObj, f"mjOBJ_{'JOINT' if k == 'jnt' else k.upper()}"), i)
                for i in range(getattr(m, f"n{k}"))] for k in kinds}


def test_ice_and_ev_files_have_the_same_structure():
    """The two vehicle files are written out in full (each compiles alone); they must differ
    only in numbers, never in structure."""
    ice, ev = (mujoco.MjModel.from_xml_path(str(model.model_path(v))) for v in ("ice", "ev"))
    assert _element_names(ice) == _element_names(ev)
    for field in ("geom_type", "geom_contype", "geom_conaffinity", "geom_condim", "geom_priority", "jnt_type",
                  "jnt_axis", "site_pos", "body_parentid", "wrap_objid", "sensor_type", "actuator_gainprm"):
        if field == "site_pos":  # the hub site sits at the wheel radius, which differs
            hub = ice.site("wheel_hub").id
            keep = np.arange(ice.nsite) != hub
            np.testing.assert_array_equal(getattr(ice, field)[keep], getattr(ev, field)[keep])
        else:
            np.testing.assert_array_equal(getattr(ice, field), getattr(ev, field), err_msg=field)


def _road(m: mujoco.MjModel) -> list:
    ids = [i for i in range(m.ngeom) if mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i).startswith("terrain_")]
    return [np.concatenate([m.geom_pos[i], m.geom_size[i], m.geom_quat[i],
                            [m.geom_type[i], m.geom_contype[i], m.geom_conaffinity[i]]]) for i in ids]


# Physics arrays that must agree between the scene and the model runs build: masses and
# inertias, joints, every geom's collision data, tendons, options, actuator, sensors.
PHYSICS = ("body_mass", "body_inertia", "body_ipos", "body_pos", "jnt_type", "jnt_axis", "dof_damping", "dof_armature",
           "geom_type", "geom_size", "geom_pos", "geom_quat", "geom_contype", "geom_conaffinity", "geom_condim",
           "geom_priority", "geom_solref", "geom_solimp", "geom_margin", "site_pos", "tendon_stiffness",
           "tendon_damping", "tendon_lengthspring", "actuator_gainprm", "actuator_biasprm", "sensor_type",
           "opt.timestep", "opt.integrator", "opt.gravity", "opt.disableflags")


def _get(m, name):
    obj = m
    for part in name.split("."):
        obj = getattr(obj, part)
    return np.asarray(obj)


@pytest.mark.parametrize("vehicle", VEHICLES)
def test_build_with_no_terrain_is_the_shipped_scene(vehicle):
    """What the viewer shows is what runs simulate: model.build(vehicle) (preset, default road,
    RK4 at 1 ms) compiles to the scene's physics. Rest lengths agree to 1e-9 m (the XML writes
    them to 9 decimals; apply_params computes them exactly), everything else to 1e-12 (build
    computes a road box's centre as (0.6 + 6.6) / 2, one rounding from the XML's 3.6)."""
    scene = mujoco.MjModel.from_xml_path(str(model.models_dir() / f"scene_{vehicle}.xml"))
    built = model.build(vehicle).model
    for name in PHYSICS:
        atol = 1e-9 if name == "tendon_lengthspring" else 1e-12
        np.testing.assert_allclose(_get(built, name), _get(scene, name), rtol=0, atol=atol, err_msg=name)
    np.testing.assert_allclose(np.array(_road(built)), np.array(_road(scene)), rtol=0, atol=1e-12)
    assert len(_road(scene)) == 3  # the default pothole: road, pit floor, road
