"""MuJoCo quarter-car models: the shipped MJCF files, a run's model compiled from them with
MjSpec (any QuarterCarParams, the scenario's terrain or the kinematic road, the integrator),
its static equilibrium, and the rest layout for drawings.

models/ holds, per vehicle, the car alone (``ice.xml``, ``ev.xml``: each compiles on its own)
and a scene that puts it on the default pothole road with light, sky, camera and the ``home``
keyframe (``scene_ice.xml``, ``scene_ev.xml``), as MuJoCo Menagerie does; see
models/README.md. :func:`build` compiles the vehicle file and adds the run's road itself.

The road's own geoms (boxes or a heightfield) and the checks that they are the profile the
reference rolls over live in :mod:`qc_mujoco.sim.model_terrain` (re-exported here).

The one place where QuarterCarParams become MuJoCo numbers is
:func:`qc_mujoco.sim.mjcf_params.apply_params` (re-exported here with :func:`read_params`).
"""

from __future__ import annotations

import hashlib
import importlib.util
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import mujoco
import numpy as np

from linear_ref import GRAVITY, PRESETS, QuarterCarParams
from linear_ref.roots import brentq
from qc_mujoco import arguments
from qc_mujoco.errors import QcError, UnknownNameError
from qc_mujoco.sim.mjcf_params import MIN_WHEEL_MASS, TREAD_MASS, apply_params, read_params  # noqa: F401 (re-exported)
from qc_mujoco.sim.model_terrain import (  # noqa: F401 (re-exported: the road's MuJoCo geometry)
    ROAD_LEVEL_TOL, ROAD_RGBA, TERRAIN_THICKNESS, TERRAIN_WIDTH, check_boxes, set_terrain)
from qc_mujoco.sim.model_terrain import check_rest_on_road
from qc_mujoco.sim.model_terrain import terrain_geom as _terrain_geom
from qc_mujoco.scenario.base import check_timestep
from qc_mujoco.scenario.terrain import Profile, pothole

VEHICLES = ("ice", "ev")
INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
}

MASSES = ("seat", "body", "wheel")  # the three bodies on vertical slides, top to bottom
CARRIAGE_START = -1.0  # m: tread centre 1 m before the default pothole's leading edge
# The road of the shipped scenes (models/scene_*.xml), which build uses when given no terrain:
# the default pothole (depth 0.1 m, opening 0.6 m, sharp edges) at x = 0, road from -6 to 6.6 m.
DEFAULT_ROAD = pothole(x_min=-6.0, x_max=6.6)
MAX_SINK = 0.01  # m: a static contact penetration beyond this is no longer a stiff tyre contact


def models_dir() -> Path:
    """The folder holding the MJCF files: models/ beside the package in a source checkout
    (also what an editable install sees), else the copy installed as qc_mujoco._models."""
    checkout = Path(__file__).resolve().parents[2] / "models"
    if (checkout / "ice.xml").is_file():
        return checkout
    # qc_mujoco._models is a data-only (namespace) package: take its folder on disk.
    spec = importlib.util.find_spec("qc_mujoco._models")
    if spec is None or not spec.submodule_search_locations:
        raise QcError("the MJCF models are missing from this installation (qc_mujoco._models)")
    return Path(list(spec.submodule_search_locations)[0])


def model_path(vehicle: str) -> Path:
    """models/<vehicle>.xml, the car alone (it compiles on its own), for vehicle 'ice' or 'ev'."""
    if vehicle not in VEHICLES:
        raise UnknownNameError("vehicle", vehicle, VEHICLES)
    return models_dir() / f"{vehicle}.xml"


def scene_path(vehicle: str) -> Path:
    """models/scene_<vehicle>.xml: the car on the default pothole road, with light, sky,
    camera and the ``home`` keyframe (what ``python -m mujoco.viewer --mjcf=...`` opens)."""
    return model_path(vehicle).with_name(f"scene_{vehicle}.xml")


def shipped_files() -> tuple[Path, ...]:
    """Every MJCF file in models/, each meant to be opened on its own (vehicles and scenes)."""
    return tuple(sorted(models_dir().glob("*.xml")))


def model_hash(vehicle: str) -> str:
    """SHA-256 of the shipped vehicle file (models/<vehicle>.xml, which includes nothing).

    This names the file a run started from, not the model it simulated (a ``--set`` override
    or the scenario's road changes the latter): for that, see :attr:`BuiltModel.model_hash`.
    """
    return hashlib.sha256(model_path(vehicle).read_bytes()).hexdigest()


def compiled_hash(model: mujoco.MjModel) -> str:
    """SHA-256 of a compiled model: of its MJB serialisation (``mj_saveModel``), which holds
    every number, name and option of the mjModel exactly, so two models hash alike only if
    MuJoCo would simulate them alike. Not of ``MjSpec.to_xml()``: MuJoCo writes XML numbers
    to 6 significant digits, so models differing in the 7th (a mass of 90 and 90.00001 kg)
    would hash alike. The same MuJoCo version gives the same hash for the same model."""
    buffer = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return hashlib.sha256(buffer.tobytes()).hexdigest()


def load_spec(vehicle: str) -> mujoco.MjSpec:
    """The MjSpec of the shipped vehicle file (the car alone, no road)."""
    return mujoco.MjSpec.from_file(str(model_path(vehicle)))


def _has_body(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0


def use_kinematic_road(spec: mujoco.MjSpec) -> None:
    """Replace the tread and its terrain contact by a kinematic road under the tyre spring.

    The tyre tendon then ends on a mocap body 'road' whose height is the road input, set
    every step: no contact is involved, so any difference from the linear reference is
    integration error alone. The tread's mass goes back into the wheel body.
    """
    spec.geom("wheel_mass").mass = spec.geom("wheel_mass").mass + spec.geom("tread").mass
    old = spec.tendon("tyre")
    tyre = {key: np.array(getattr(old, key)) for key in ("stiffness", "damping", "springlength", "rgba")}
    tyre["width"] = old.width
    tyre["springlength"] += TREAD_MASS * GRAVITY / tyre["stiffness"][0]  # the spring now carries it too
    patch_pos = np.array(spec.site("tread_patch").pos)
    spec.delete(spec.sensor("tyre_contact"))
    spec.delete(spec.body("tread"))  # takes the tyre tendon, which ends on it, along
    road = spec.worldbody.add_body(name="road", mocap=True, pos=[CARRIAGE_START, 0.0, 0.0])
    road.add_site(name="tread_patch", pos=patch_pos, size=[0.02, 0, 0], rgba=[0.3, 1, 0.4, 1])
    tendon = spec.add_tendon(name="tyre", **tyre)
    tendon.wrap_site("tread_patch")
    tendon.wrap_site("wheel_hub")
    for geom in list(spec.geoms):
        if geom.name.startswith("terrain_"):
            spec.delete(geom)
    _terrain_geom(spec, "terrain_0", type=mujoco.mjtGeom.mjGEOM_BOX,
                  size=[3.0, TERRAIN_WIDTH / 2, TERRAIN_THICKNESS / 2], pos=[CARRIAGE_START, 0, -0.3 - TERRAIN_THICKNESS / 2],
                  rgba=[0.3, 0.3, 0.3, 0.3])


def set_integrator(spec: mujoco.MjSpec, integrator: str, timestep: float) -> None:
    """Set the integrator (a name of INTEGRATORS) and the timestep [s] (scenario.base.check_timestep)."""
    spec.option.integrator = INTEGRATORS[arguments.name("integrator", integrator, INTEGRATORS)]
    spec.option.timestep = timestep = check_timestep(timestep)
    if _spec_has_geom(spec, "tread"):
        # As stiff as refsafe allows: time constant two timesteps (critically damped).
        spec.geom("tread").solref = [2.0 * timestep, 1.0]


def _spec_has_geom(spec: mujoco.MjSpec, name: str) -> bool:
    return any(g.name == name for g in spec.geoms)


@dataclass(frozen=True)
class BuiltModel:
    """A compiled quarter car and what the engine needs to know about it.

    Attributes:
      model: the compiled model a run simulates.
      params: the QuarterCarParams it carries.
      vehicle: 'ice' or 'ev' (the shipped file it was built from).
      kinematic: True for the kinematic road (no tread, no contact).
      integrator: MuJoCo integrator name (see INTEGRATORS).
      timestep: MuJoCo timestep [s].
      qpos_eq: (nq,) static equilibrium, carriage at its start.
      model_hash: (property) SHA-256 of ``model`` itself, see :func:`compiled_hash`: it
        changes with every parameter, the terrain, the integrator and the timestep, and a
        copy of a BuiltModel with another ``model`` (``dataclasses.replace``) hashes that one.
    """

    model: mujoco.MjModel
    params: QuarterCarParams
    vehicle: str
    kinematic: bool
    integrator: str
    timestep: float
    qpos_eq: np.ndarray  # (nq,) static equilibrium (carriage at its start)

    @cached_property
    def model_hash(self) -> str:
        """SHA-256 of the compiled model that runs simulate (:func:`compiled_hash`)."""
        return compiled_hash(self.model)

    def joint_qpos(self, name: str) -> int:
        return int(self.model.jnt_qposadr[self.model.joint(name).id])

    def joint_dof(self, name: str) -> int:
        return int(self.model.jnt_dofadr[self.model.joint(name).id])


def build(vehicle: str, params: QuarterCarParams | None = None, *, terrain: Profile | None = None,
          representation: str = "boxes", kinematic: bool = False, integrator: str = "RK4",
          timestep: float = 0.001) -> BuiltModel:
    """Compile the quarter car for a run.

    Args:
      vehicle: 'ice' or 'ev' (which MJCF file; params default to its preset).
      params: parameters to apply instead of the preset.
      terrain: road profile for the tread to drive over (ignored when kinematic); None: the
        shipped scenes' road, DEFAULT_ROAD.
      representation: 'boxes' or 'heightfield' for the terrain.
      kinematic: use the kinematic road (no tread, no contact).
      integrator, timestep: MuJoCo's integrator name (see INTEGRATORS) and step [s].
    """
    spec = load_spec(vehicle)
    params = PRESETS[vehicle] if params is None else params
    apply_params(spec, params)
    for key in list(spec.keys):  # the shipped rest pose; each run finds its own (static_equilibrium)
        spec.delete(key)
    if kinematic:
        use_kinematic_road(spec)
    else:
        terrain = DEFAULT_ROAD if terrain is None else terrain
        check_rest_on_road(terrain, params.wheel_radius, rest_x=CARRIAGE_START)  # else static_equilibrium finds no road
        set_terrain(spec, terrain, representation=representation)
    set_integrator(spec, integrator, timestep)
    model = spec.compile()
    qpos_eq = static_equilibrium(model, kinematic=kinematic)
    return BuiltModel(model=model, params=params, vehicle=vehicle, kinematic=kinematic, integrator=integrator,
                      timestep=float(timestep), qpos_eq=qpos_eq)


def _stack_mass(model: mujoco.MjModel) -> float:
    """Mass on the road [kg]: the bodies on vertical slides (not the carriage)."""
    return float(sum(model.body_mass[model.body(name).id] for name in (*MASSES, "tread") if _has_body(model, name)))


def static_equilibrium(model: mujoco.MjModel, *, kinematic: bool, max_sink: float = MAX_SINK) -> np.ndarray:
    """qpos at static equilibrium with zero velocity; QcError if the contact would have to
    sink more than ``max_sink`` [m] (a stiff tyre contact: MAX_SINK; sweeps of softer
    contacts pass more).

    The rest lengths make every joint at 0 an equilibrium of the springs; the tread's
    contact needs a small penetration (micrometres) to carry the weight, so the whole stack
    sinks by that amount, found here by a root search on the tread's acceleration.
    """
    qpos = model.qpos0.copy()
    if kinematic:
        return qpos
    data = mujoco.MjData(model)
    stack = [int(model.jnt_qposadr[model.joint(f"{m}_z").id]) for m in (*MASSES, "tread")]
    tread_dof = int(model.jnt_dofadr[model.joint("tread_z").id])

    def tread_acc(sink):
        data.qpos[:] = qpos
        data.qpos[stack] -= sink
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        return data.qacc[tread_dof]

    # The sink grows with the load and with the timestep squared (the contact's time
    # constant is two steps): widen the bracket until it holds the root.
    upper = 1e-4
    while tread_acc(upper) < 0.0:
        if upper >= max_sink:
            if not _tread_touches(model, data):
                x = float(data.geom_xpos[model.geom("tread").id][0])
                raise QcError(f"the tread touches no road at its rest position x = {x:g} m, even "
                              f"{max_sink * 1000:g} mm down: the terrain does not lie under the wheel there")
            raise QcError(
                f"the tyre contact cannot carry the {_stack_mass(model) * GRAVITY:.0f} N load within "
                f"{max_sink * 1000:g} mm at timestep {model.opt.timestep:g} s: use a smaller --timestep")
        upper = min(10.0 * upper, max_sink)
    sink = brentq(tread_acc, 0.0, upper, xtol=1e-15, rtol=1e-14)
    qpos[stack] -= sink
    return qpos


def _tread_touches(model: mujoco.MjModel, data: mujoco.MjData) -> bool:
    """Whether any contact of the last mj_forward involves the tread geom."""
    tread = model.geom("tread").id
    return any(tread in (int(data.contact[i].geom1), int(data.contact[i].geom2)) for i in range(data.ncon))


@dataclass(frozen=True)
class Layout:
    """Where the quarter car's parts sit at rest, read from its MJCF (for drawings).

    Heights are above the road [m] in the carriage frame (x = 0 is the tread centre);
    half sizes are box half extents or (radius, half width) for cylinders.
    """

    seat_z: float
    seat_half: tuple
    body_z: float
    body_half: tuple
    seat_bottom: float
    body_top: float
    body_bottom: float
    spring_y: float
    carriage_centre: tuple
    carriage_half: tuple
    hub_radius: float
    hub_half_width: float
    tyre_half_width: float
    wheel_radius: float


def layout(vehicle: str, params: QuarterCarParams | None = None) -> Layout:
    """The rest layout of ``vehicle`` with ``params`` applied (the preset by default)."""
    spec = load_spec(vehicle)
    apply_params(spec, PRESETS[vehicle] if params is None else params)
    m = spec.compile()

    def geom(name):
        g = m.geom(name)
        return g.pos.copy(), g.size.copy()

    def site_z(name):
        return float(m.site(name).pos[2])

    seat_pos, seat_size = geom("seat_mass")
    body_pos, body_size = geom("body_mass")
    rail_pos, rail_size = geom("carriage_rail")
    _, hub_size = geom("wheel_mass")
    _, tyre_size = geom("tyre_visual")
    return Layout(
        seat_z=float(seat_pos[2]), seat_half=tuple(map(float, seat_size)), body_z=float(body_pos[2]),
        body_half=tuple(map(float, body_size)), seat_bottom=site_z("seat_bottom"), body_top=site_z("body_top"),
        body_bottom=site_z("body_bottom"), spring_y=float(m.site("body_top").pos[1]),
        carriage_centre=tuple(map(float, rail_pos)), carriage_half=tuple(map(float, rail_size)),
        hub_radius=float(hub_size[0]), hub_half_width=float(hub_size[1]), tyre_half_width=float(tyre_size[1]),
        wheel_radius=float(tyre_size[0]),
    )
