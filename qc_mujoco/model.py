"""MuJoCo quarter-car models: the shipped MJCF files, any QuarterCarParams applied to them
with MjSpec, the scenario's terrain, and the kinematic-road variant.

The one place where QuarterCarParams become MuJoCo numbers is :func:`apply_params`;
:func:`read_params` reads them back from a compiled model, and the tests check that the
shipped XML files carry exactly ``linear_ref.ICE`` and ``linear_ref.EV``.
"""

from __future__ import annotations

import hashlib
import importlib.util
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from scipy.optimize import brentq

from linear_ref import GRAVITY, PRESETS, QuarterCarParams
from qc_mujoco.errors import QcError, UnknownNameError
from qc_mujoco.terrain import Profile
from qc_mujoco.terrain import corners as terrain_corners  # one box per straight run

VEHICLES = ("ice", "ev")
INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
    "discrete": mujoco.mjtIntegrator.mjINT_DISCRETE,
}

MASSES = ("seat", "body", "wheel")  # the three bodies on vertical slides, top to bottom
TREAD_MASS = 0.1  # kg, taken out of m_wheel: light enough to be 0.25% of the ICE wheel
#                   yet its 178 Hz hop on the tyre spring (when airborne) stays well inside
#                   RK4's stability limit at 1 ms (omega dt = 1.1 < 2.8).
MIN_WHEEL_MASS = 10 * TREAD_MASS  # kg: below this the tread would be a sizeable part of it
CARRIAGE_START = -1.0  # m: tread centre 1 m before the default pothole's leading edge
TERRAIN_WIDTH = 2.0  # m across y
TERRAIN_THICKNESS = 0.5  # m: deeper than any pothole, so vertical walls are box faces
MAX_SINK = 0.01  # m: a static contact penetration beyond this is no longer a stiff tyre contact


def models_dir() -> Path:
    """The folder holding the MJCF files: models/ beside the package in a source checkout
    (also what an editable install sees), else the copy installed as qc_mujoco._models."""
    checkout = Path(__file__).resolve().parent.parent / "models"
    if (checkout / "quarter_car.xml").is_file():
        return checkout
    # qc_mujoco._models is a data-only (namespace) package: take its folder on disk.
    spec = importlib.util.find_spec("qc_mujoco._models")
    if spec is None or not spec.submodule_search_locations:
        raise QcError("the MJCF models are missing from this installation (qc_mujoco._models)")
    return Path(list(spec.submodule_search_locations)[0])


def model_path(vehicle: str) -> Path:
    """models/<vehicle>.xml for vehicle 'ice' or 'ev'."""
    if vehicle not in VEHICLES:
        raise UnknownNameError("vehicle", vehicle, VEHICLES)
    return models_dir() / f"{vehicle}.xml"


def model_hash(vehicle: str) -> str:
    """SHA-256 of the vehicle file and the shared structure it includes (provenance)."""
    digest = hashlib.sha256()
    for path in (model_path(vehicle), models_dir() / "quarter_car.xml"):
        digest.update(path.read_bytes())
    return digest.hexdigest()


def load_spec(vehicle: str) -> mujoco.MjSpec:
    return mujoco.MjSpec.from_file(str(model_path(vehicle)))


def _site_z(spec: mujoco.MjSpec, name: str) -> float:
    return float(spec.site(name).pos[2])


def apply_params(spec: mujoco.MjSpec, params: QuarterCarParams) -> None:
    """Write ``params`` into the quarter-car spec: masses, springs, dampers, rest lengths,
    and the wheel radius (tread sphere, tyre and hub visuals, hub site).

    Rest lengths are the tendon's geometric length plus its static preload over its
    stiffness, so that every slide joint at 0 is the static equilibrium under gravity.
    """
    if params.m_wheel < MIN_WHEEL_MASS:
        raise QcError(
            f"m_wheel must be at least {MIN_WHEEL_MASS:g} kg for the MuJoCo model "
            f"(its tread takes {TREAD_MASS:g} kg), got {params.m_wheel:g}"
        )
    radius = params.wheel_radius
    if radius >= _site_z(spec, "body_bottom"):
        raise QcError(f"wheel_radius must be below {_site_z(spec, 'body_bottom')} m for this layout, got {radius}")
    spec.geom("seat_mass").mass = params.m_seat
    spec.geom("body_mass").mass = params.m_body
    spec.geom("wheel_mass").mass = params.m_wheel - TREAD_MASS
    spec.geom("tread").mass = TREAD_MASS

    # Everything that scales with the wheel radius.
    tread, tyre = spec.geom("tread"), spec.geom("tyre_visual")
    tread.size[0] = radius
    tread.pos = [0.0, 0.0, radius]
    tyre.size[0] = radius
    tyre.pos = [0.0, 0.0, radius]
    hub = spec.geom("wheel_mass")
    hub.size[0] = 0.6 * radius
    hub.pos = [0.0, 0.0, radius]
    hub_site = spec.site("wheel_hub")
    hub_site.pos = [hub_site.pos[0], hub_site.pos[1], radius]

    g = GRAVITY
    preloads = {  # tendon -> (stiffness, damping, geometric length, static compression force)
        "seat_spring": (params.k_seat, params.c_seat,
                        _site_z(spec, "seat_bottom") - _site_z(spec, "body_top"), params.m_seat * g),
        "suspension": (params.k_susp, params.c_susp,
                       _site_z(spec, "body_bottom") - radius, (params.m_seat + params.m_body) * g),
        # The tread's own weight rests on the road, not on the tyre spring.
        "tyre": (params.k_tyre, params.c_tyre, radius, (params.total_mass - TREAD_MASS) * g),
    }
    for name, (k, c, length, load) in preloads.items():
        tendon = spec.tendon(name)
        tendon.stiffness = [k, 0.0, 0.0]
        tendon.damping = [c, 0.0, 0.0]
        rest = length + load / k
        tendon.springlength = [rest, rest]


def read_params(model: mujoco.MjModel) -> QuarterCarParams:
    """The QuarterCarParams a compiled quarter-car model carries (inverse of apply_params)."""

    def body_mass(name):
        return float(model.body_mass[model.body(name).id])

    def tendon(name):
        tid = model.tendon(name).id
        return float(np.ravel(model.tendon_stiffness[tid])[0]), float(np.ravel(model.tendon_damping[tid])[0])

    k_seat, c_seat = tendon("seat_spring")
    k_susp, c_susp = tendon("suspension")
    k_tyre, c_tyre = tendon("tyre")
    wheel = body_mass("wheel") + (body_mass("tread") if _has_body(model, "tread") else 0.0)
    return QuarterCarParams(
        m_seat=body_mass("seat"), m_body=body_mass("body"), m_wheel=wheel,
        k_seat=k_seat, k_susp=k_susp, k_tyre=k_tyre, c_seat=c_seat, c_susp=c_susp, c_tyre=c_tyre,
        wheel_radius=float(model.geom_size[model.geom("tread").id][0]) if _has_body(model, "tread")
        else float(model.site_pos[model.site("wheel_hub").id][2]),
    )


def _has_body(model: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name) >= 0


def set_terrain(spec: mujoco.MjSpec, profile: Profile, *, representation: str = "boxes") -> None:
    """Replace the shipped terrain (geoms named terrain_*) by ``profile``.

    representation 'boxes': one box per non-vertical segment, its top face exactly the
    segment (cheap, exact for few segments); 'heightfield': one heightfield over a uniform
    grid (the profile must be uniform), two rows across y, so every cell is planar and the
    surface is exactly the polyline.
    """
    for geom in list(spec.geoms):
        if geom.name.startswith("terrain_"):
            spec.delete(geom)
    for hfield in list(spec.hfields):
        spec.delete(hfield)
    if representation == "boxes":
        _add_boxes(spec, profile)
    elif representation == "heightfield":
        _add_heightfield(spec, profile)
    else:
        raise UnknownNameError("terrain representation", representation, ("boxes", "heightfield"))


def _terrain_geom(spec: mujoco.MjSpec, name: str, **kwargs):
    return spec.worldbody.add_geom(name=name, contype=0, conaffinity=1, material="asphalt", **kwargs)


def _add_boxes(spec: mujoco.MjSpec, profile: Profile) -> None:
    t = TERRAIN_THICKNESS / 2
    count = 0
    x, z = terrain_corners(profile)
    for x0, z0, x1, z1 in zip(x[:-1], z[:-1], x[1:], z[1:]):
        if x1 <= x0:
            continue  # vertical wall: the neighbouring boxes' faces make it
        dx, dz = x1 - x0, z1 - z0
        length = np.hypot(dx, dz)
        nx, nz = -dz / length, dx / length  # upward normal
        theta = np.arctan2(dz, dx)
        # Rotation about y by -theta takes the box's x axis onto the segment.
        quat = [np.cos(-theta / 2), 0.0, np.sin(-theta / 2), 0.0]
        centre = [(x0 + x1) / 2 - t * nx, 0.0, (z0 + z1) / 2 - t * nz]
        _terrain_geom(spec, f"terrain_{count}", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=[length / 2, TERRAIN_WIDTH / 2, t], pos=centre, quat=quat)
        count += 1


def _add_heightfield(spec: mujoco.MjSpec, profile: Profile) -> None:
    if not profile.uniform:
        raise QcError("a heightfield needs a profile on a uniform grid (terrain.sampled)")
    z = profile.z
    lo, hi = float(z.min()), float(z.max())
    elevation = max(hi - lo, 1e-9)  # MuJoCo normalises the data to [0, 1] at compile time
    x0, x1 = profile.x_range
    ncol = z.size
    data = np.tile((z - lo) / elevation, 2)  # row-major, nrow = 2 identical rows across y
    spec.add_hfield(name="terrain_hfield", nrow=2, ncol=ncol,
                    size=[(x1 - x0) / 2, TERRAIN_WIDTH / 2, elevation, TERRAIN_THICKNESS],
                    userdata=data.tolist())
    _terrain_geom(spec, "terrain_hfield", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain_hfield",
                  pos=[(x0 + x1) / 2, 0.0, lo])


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
    if integrator not in INTEGRATORS:
        raise UnknownNameError("integrator", integrator, INTEGRATORS)
    timestep = float(timestep)
    if not (np.isfinite(timestep) and 0 < timestep <= 0.1):
        raise QcError(f"timestep must be a finite number in (0, 0.1] s, got {timestep}")
    spec.option.integrator = INTEGRATORS[integrator]
    spec.option.timestep = timestep
    if _spec_has_geom(spec, "tread"):
        # As stiff as refsafe allows: time constant two timesteps (critically damped).
        spec.geom("tread").solref = [2.0 * timestep, 1.0]


def _spec_has_geom(spec: mujoco.MjSpec, name: str) -> bool:
    return any(g.name == name for g in spec.geoms)


@dataclass(frozen=True)
class BuiltModel:
    """A compiled quarter car and what the engine needs to know about it."""

    model: mujoco.MjModel
    params: QuarterCarParams
    vehicle: str
    kinematic: bool
    integrator: str
    timestep: float
    qpos_eq: np.ndarray  # (nq,) static equilibrium (carriage at its start)
    model_hash: str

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
      terrain: road profile for the tread to drive over (ignored when kinematic).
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
    elif terrain is not None:
        set_terrain(spec, terrain, representation=representation)
    set_integrator(spec, integrator, timestep)
    model = spec.compile()
    qpos_eq = static_equilibrium(model, kinematic=kinematic)
    return BuiltModel(model=model, params=params, vehicle=vehicle, kinematic=kinematic, integrator=integrator,
                      timestep=float(timestep), qpos_eq=qpos_eq, model_hash=model_hash(vehicle))


def _stack_mass(model: mujoco.MjModel) -> float:
    """Mass on the road [kg]: the bodies on vertical slides (not the carriage)."""
    return float(sum(model.body_mass[model.body(name).id] for name in (*MASSES, "tread") if _has_body(model, name)))


def static_equilibrium(model: mujoco.MjModel, *, kinematic: bool) -> np.ndarray:
    """qpos at static equilibrium with zero velocity.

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
        upper *= 10.0
        if upper > MAX_SINK:
            raise QcError(
                f"the tyre contact cannot carry the {_stack_mass(model) * GRAVITY:.0f} N load within "
                f"{MAX_SINK * 1000:g} mm at timestep {model.opt.timestep:g} s: use a smaller --timestep")
    sink = brentq(tread_acc, 0.0, upper, xtol=1e-15, rtol=1e-14)
    qpos[stack] -= sink
    return qpos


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
