"""MuJoCo quarter-car models [m, kg, s]: the shipped MJCF files (models/README.md), a run's model
compiled from them with MjSpec on its road (boxes or a heightfield carrying exactly the profile
the reference rolls over), its static equilibrium (also with the tread contact changed: a sweep's
solref, solimp, tread mass), the static tyre deflection of a drop, the rest layout for drawings."""

from __future__ import annotations

import hashlib
import importlib.util
from dataclasses import dataclass, replace
from pathlib import Path

import mujoco
import numpy as np

from linear_ref import GRAVITY, PRESETS, QuarterCarParams
from linear_ref.roots import brentq
from qc_mujoco import arguments
from qc_mujoco.errors import QcError
from qc_mujoco.sim.records import CARRIAGE_START, TERRAIN_WIDTH, Layout  # noqa: F401 (re-exported)
from qc_mujoco.sim.mjcf_params import MIN_WHEEL_MASS, TREAD_MASS, apply_params, read_params  # noqa: F401 (re-exported)
from qc_mujoco.scenario.base import check_timestep
from qc_mujoco.scenario.terrain import TERRAIN_THICKNESS, Profile, check_boxes, flat, pothole, road_input
from qc_mujoco.scenario.terrain import corners as terrain_corners  # one box per straight run

VEHICLES = ("ice", "ev")
INTEGRATORS = {name: getattr(mujoco.mjtIntegrator, f"mjINT_{name.upper()}")
               for name in ("Euler", "implicit", "implicitfast", "RK4", "discrete")}

MASSES = ("seat", "body", "wheel")  # the three bodies on vertical slides, top to bottom
# The shipped scenes' road: the default pothole (0.1 m deep, 0.6 m open) at x = 0, from -6 to 6.6 m.
DEFAULT_ROAD = pothole(x_min=-6.0, x_max=6.6)
MAX_SINK = 0.01  # m: a static contact penetration beyond this is no longer a stiff tyre contact
ROAD_RGBA = (0.28, 0.28, 0.30, 1.0)  # the colour of the road geoms build adds
# m: the road under the wheel at rest must be at z = 0 to this (round-off of the envelope
# over a road moved to the origin, ~1e-15 m), far below the static sink (31-39 um).
ROAD_LEVEL_TOL = 1e-9
TESTBED = "testbed"  # a solref / solimp value: the testbed's own
MAX_SOFT_SINK_FRACTION = 0.9  # a contact sinking more than this share of the wheel radius cannot carry the car
SETTLE_STEPS = 8000  # 8 s at 1 ms: the drop settles
SETTLE_TIMESTEP = 1e-3  # s
SETTLE_DAMPING = 5000.0  # N s/m on each mass while settling; no effect on the statics


def models_dir() -> Path:
    """models/ beside the package in a source checkout, else the installed qc_mujoco._models."""
    checkout = Path(__file__).resolve().parents[2] / "models"
    if (checkout / "ice.xml").is_file():
        return checkout
    spec = importlib.util.find_spec("qc_mujoco._models")
    if spec is None or not spec.submodule_search_locations:
        raise QcError("the MJCF models are missing from this installation (qc_mujoco._models)")
    return Path(list(spec.submodule_search_locations)[0])


def model_path(vehicle: str) -> Path:
    """models/<vehicle>.xml, the car alone."""
    return models_dir() / f"{arguments.name('vehicle', vehicle, VEHICLES)}.xml"


def model_hash(vehicle: str) -> str:
    """SHA-256 of models/<vehicle>.xml, the file a run started from (not what it simulated)."""
    return hashlib.sha256(model_path(vehicle).read_bytes()).hexdigest()


def compiled_hash(model: mujoco.MjModel) -> str:
    """SHA-256 of the model's MJB (the XML's 6 digits would hash 90 and 90.00001 kg alike)."""
    buffer = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buffer)
    return hashlib.sha256(buffer.tobytes()).hexdigest()


def load_spec(vehicle: str) -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(str(model_path(vehicle)))


def set_terrain(spec: mujoco.MjSpec, profile: Profile, *, representation: str = "boxes") -> None:
    """Make ``profile`` the road: 'boxes', one per sloped segment, or 'heightfield' on its uniform grid."""
    add = {"boxes": _add_boxes, "heightfield": _add_heightfield}[
        arguments.name("terrain representation", representation, ("boxes", "heightfield"))]
    _remove_terrain_geoms(spec)
    for hfield in list(spec.hfields):
        spec.delete(hfield)
    add(spec, profile)


def _remove_terrain_geoms(spec: mujoco.MjSpec) -> None:
    for geom in list(spec.geoms):
        if geom.name.startswith("terrain_"):
            spec.delete(geom)


def _terrain_geom(spec: mujoco.MjSpec, name: str, **kwargs):
    kwargs.setdefault("rgba", ROAD_RGBA)
    return spec.worldbody.add_geom(name=name, contype=0, conaffinity=1, **kwargs)


def _add_boxes(spec: mujoco.MjSpec, profile: Profile) -> None:
    check_boxes(profile)  # the boxes must be the profile, no more, no less
    t = TERRAIN_THICKNESS / 2
    x, z = terrain_corners(profile)
    slopes = [(x0, z0, x1, z1) for x0, z0, x1, z1 in zip(x[:-1], z[:-1], x[1:], z[1:])
              if x1 > x0]  # a vertical wall is the neighbouring boxes' faces
    for count, (x0, z0, x1, z1) in enumerate(slopes):
        dx, dz = x1 - x0, z1 - z0
        length = np.hypot(dx, dz)
        nx, nz = -dz / length, dx / length  # upward normal
        theta = np.arctan2(dz, dx)
        # Rotation about y by -theta takes the box's x axis onto the segment.
        quat = [np.cos(-theta / 2), 0.0, np.sin(-theta / 2), 0.0]
        centre = [(x0 + x1) / 2 - t * nx, 0.0, (z0 + z1) / 2 - t * nz]
        _terrain_geom(spec, f"terrain_{count}", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[length / 2, TERRAIN_WIDTH / 2, t], pos=centre, quat=quat)


def _add_heightfield(spec: mujoco.MjSpec, profile: Profile) -> None:
    if not profile.uniform:
        raise QcError("a heightfield needs a profile on a uniform grid (terrain.sampled)")
    z = profile.z
    lo = float(z.min())
    elevation = max(float(z.max()) - lo, 1e-9)  # MuJoCo normalises the data to [0, 1] at compile time
    x0, x1 = profile.x_range
    data = np.tile((z - lo) / elevation, 2)  # row-major, nrow = 2 identical rows across y
    spec.add_hfield(name="terrain_hfield", nrow=2, ncol=z.size,
                    size=[(x1 - x0) / 2, TERRAIN_WIDTH / 2, elevation, TERRAIN_THICKNESS],
                    userdata=data.tolist())
    _terrain_geom(spec, "terrain_hfield", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain_hfield",
                  pos=[(x0 + x1) / 2, 0.0, lo])


def check_rest_on_road(profile: Profile, radius: float, *, rest_x: float) -> None:
    """QcError unless the wheel (``radius`` [m]) at rest at rest_x stands on the road at z = 0."""
    lo, hi = profile.x_range
    if not lo + radius <= rest_x <= hi - radius:
        raise QcError(f"the road ({profile.name}) spans x = {lo:g} to {hi:g} m, not under the wheel at its rest "
                      f"position x = {rest_x:g} m (radius {radius:g} m): a road must reach from at least "
                      f"{rest_x - radius:g} to {rest_x + radius:g} m, at z = 0 (move its distances)")
    level = float(road_input(profile, [rest_x], radius)[0])
    if abs(level) > ROAD_LEVEL_TOL:
        raise QcError(f"the road ({profile.name}) is at z = {level:.3g} m under the wheel at its rest position "
                      f"x = {rest_x:g} m, not at the level 0 every run starts from: give it a flat lead-in "
                      f"at z = 0 there")


def use_kinematic_road(spec: mujoco.MjSpec) -> None:
    """Replace the tread and its contact by a mocap body 'road' under the tyre spring."""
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
    _remove_terrain_geoms(spec)
    _terrain_geom(spec, "terrain_0", type=mujoco.mjtGeom.mjGEOM_BOX,
                  size=[3.0, TERRAIN_WIDTH / 2, TERRAIN_THICKNESS / 2], pos=[CARRIAGE_START, 0, -0.3 - TERRAIN_THICKNESS / 2],
                  rgba=[0.3, 0.3, 0.3, 0.3])


def set_integrator(spec: mujoco.MjSpec, integrator: str, timestep: float) -> None:
    """Set the integrator (a name of INTEGRATORS), the timestep [s] and the tread's solref."""
    spec.option.integrator = INTEGRATORS[arguments.name("integrator", integrator, INTEGRATORS)]
    spec.option.timestep = timestep = check_timestep(timestep)
    if any(g.name == "tread" for g in spec.geoms):
        # As stiff as refsafe allows: time constant two timesteps (critically damped).
        spec.geom("tread").solref = [2.0 * timestep, 1.0]


@dataclass(frozen=True)
class BuiltModel:
    """A compiled quarter car and what the engine needs of it."""

    model: mujoco.MjModel
    params: QuarterCarParams
    vehicle: str  # 'ice' or 'ev': the shipped file it was built from
    kinematic: bool  # the kinematic road: no tread, no contact
    integrator: str  # a name of INTEGRATORS
    timestep: float  # s
    qpos_eq: np.ndarray  # (nq,) static equilibrium (carriage at its start)

    @property
    def model_hash(self) -> str:
        """:func:`compiled_hash` of ``model`` as it is now (an in-memory change hashes anew)."""
        return compiled_hash(self.model)

    def joint_qpos(self, name: str) -> int:
        return int(self.model.jnt_qposadr[self.model.joint(name).id])

    def joint_dof(self, name: str) -> int:
        return int(self.model.jnt_dofadr[self.model.joint(name).id])


def build(vehicle: str, params: QuarterCarParams | None = None, *, terrain: Profile | None = None,
          representation: str = "boxes", kinematic: bool = False, integrator: str = "RK4",
          timestep: float = 0.001) -> BuiltModel:
    """Compile ``vehicle`` with ``params`` on ``terrain`` (None: DEFAULT_ROAD; unused if ``kinematic``)."""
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
    return BuiltModel(model=model, params=params, vehicle=vehicle, kinematic=kinematic, integrator=integrator,
                      timestep=float(timestep), qpos_eq=static_equilibrium(model, kinematic=kinematic))


def static_equilibrium(model: mujoco.MjModel, *, kinematic: bool, max_sink: float = MAX_SINK) -> np.ndarray:
    """qpos at rest: sunk by the contact penetration that carries the weight; QcError beyond ``max_sink``."""
    qpos = model.qpos0.copy()
    if kinematic:
        return qpos
    data = mujoco.MjData(model)
    bodies = (*MASSES, "tread")
    stack = [int(model.jnt_qposadr[model.joint(f"{m}_z").id]) for m in bodies]
    tread_dof = int(model.jnt_dofadr[model.joint("tread_z").id])

    def tread_acc(sink):
        data.qpos[:] = qpos
        data.qpos[stack] -= sink
        data.qvel[:] = 0.0
        mujoco.mj_forward(model, data)
        return data.qacc[tread_dof]

    # The sink grows with the load and the timestep squared: widen the bracket to the root.
    upper = 1e-4
    while tread_acc(upper) < 0.0:
        if upper >= max_sink:
            tread = model.geom("tread").id
            if not any(tread in (data.contact[i].geom1, data.contact[i].geom2) for i in range(data.ncon)):
                x = float(data.geom_xpos[tread][0])
                raise QcError(f"the tread touches no road at its rest position x = {x:g} m, even "
                              f"{max_sink * 1000:g} mm down: the terrain does not lie under the wheel there")
            load = sum(model.body_mass[model.body(name).id] for name in bodies) * GRAVITY
            raise QcError(f"the tyre contact cannot carry the {load:.0f} N load within {max_sink * 1000:g} mm "
                          f"at timestep {model.opt.timestep:g} s: use a smaller --timestep")
        upper = min(10.0 * upper, max_sink)
    sink = brentq(tread_acc, 0.0, upper, xtol=1e-15, rtol=1e-14)
    qpos[stack] -= sink
    return qpos


def apply_contact(built: BuiltModel, *, solref=None, solimp=None, tread_mass=None) -> BuiltModel:
    """A copy of ``built`` with the tread contact changed (None or TESTBED: unchanged) and its static
    equilibrium found again, the search wider than MAX_SINK (MuJoCo's default contact sinks the EV's
    tread about 0.2 m)."""
    m = built.model.__copy__()
    tread = m.geom("tread").id
    if solref not in (None, TESTBED):
        m.geom_solref[tread] = solref
    if solimp not in (None, TESTBED):
        m.geom_solimp[tread, :len(solimp)] = solimp
    if tread_mass not in (None, TESTBED):
        p = built.params
        m.body_mass[m.body("tread").id] = tread_mass
        m.body_mass[m.body("wheel").id] = p.m_wheel - tread_mass
        rest = p.wheel_radius + (p.total_mass - tread_mass) * GRAVITY / p.k_tyre
        m.tendon_lengthspring[m.tendon("tyre").id] = [rest, rest]
        mujoco.mj_setConst(m, mujoco.MjData(m))
    upper = MAX_SOFT_SINK_FRACTION * built.params.wheel_radius
    try:
        qpos_eq = static_equilibrium(m, kinematic=False, max_sink=upper)
    except QcError:
        raise QcError(f"the tread contact cannot carry the car within {upper:g} m of sink: it is too soft") from None
    return replace(built, model=m, qpos_eq=qpos_eq)


def static_tyre_deflection(vehicle: str, *, integrator: str = "RK4") -> tuple[float, float, float]:
    """(sink, weight / k_tyre) [m] of the car dropped onto a flat road, and the road's load [N]:
    the contact adds no compliance of its own."""
    p = PRESETS[vehicle]
    spec = load_spec(vehicle)
    apply_params(spec, p)
    set_terrain(spec, flat(-5.0, 5.0))
    set_integrator(spec, integrator, SETTLE_TIMESTEP)
    for name, (a, b) in {"seat_spring": ("seat_bottom", "body_top"), "suspension": ("body_bottom", "wheel_hub"),
                         "tyre": ("wheel_hub", "tread_patch")}.items():
        free = spec.site(a).pos[2] - spec.site(b).pos[2]
        spec.tendon(name).springlength = [free, free]
    m = spec.compile()
    for mass in MASSES:
        m.dof_damping[m.jnt_dofadr[m.joint(f"{mass}_z").id]] = SETTLE_DAMPING
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, nstep=SETTLE_STEPS)
    sink = -float(d.qpos[m.jnt_qposadr[m.joint("wheel_z").id]])
    force, road = np.zeros(6), 0.0
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, force)
        road += abs(force[0] * d.contact[i].frame[2])  # normal force, its vertical share
    return sink, p.total_mass * GRAVITY / p.k_tyre, road


def layout(vehicle: str, params: QuarterCarParams | None = None) -> Layout:
    spec = load_spec(vehicle)
    apply_params(spec, PRESETS[vehicle] if params is None else params)
    m = spec.compile()
    seat, body, rail, hub, tyre = map(m.geom, ("seat_mass", "body_mass", "carriage_rail", "wheel_mass",
                                               "tyre_visual"))
    site_z = {name: float(m.site(name).pos[2]) for name in ("seat_bottom", "body_top", "body_bottom")}
    return Layout(
        seat_z=float(seat.pos[2]), seat_half=tuple(map(float, seat.size)), body_z=float(body.pos[2]),
        body_half=tuple(map(float, body.size)), **site_z, spring_y=float(m.site("body_top").pos[1]),
        carriage_centre=tuple(map(float, rail.pos)), carriage_half=tuple(map(float, rail.size)),
        hub_radius=float(hub.size[0]), hub_half_width=float(hub.size[1]), tyre_half_width=float(tyre.size[1]),
        wheel_radius=float(tyre.size[0]))
