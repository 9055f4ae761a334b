"""QuarterCarParams <-> MuJoCo numbers: masses, springs, dampers, rest lengths, wheel geometry,
suspension stops. The stops are a tendon beside the suspension, STOP_TENDON: an undamped spring
k_stop with a dead band ``springlength = [L0 - bump_clearance, L0 + rebound_clearance]`` (L0 the
static length). A tendon limit was rejected: its solver force depends on every other load (under
a 10 kN push 1346 N at 1 mm, against k_stop x 1 mm = 200 N) and a drop goes nearly as deep as
with no stop (34-35 mm, exact 26.6 mm; models/README.md, ``python tests/test_model_stops.py``).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from linear_ref import GRAVITY, QuarterCarParams
from qc_mujoco.errors import QcError

__all__ = ["TREAD_MASS", "MIN_WHEEL_MASS", "STOP_TENDON", "apply_params", "read_params", "suspension_length"]

TREAD_MASS = 0.1  # kg, taken out of m_wheel: 0.25% of the ICE wheel, yet its 178 Hz hop on the
#                   tyre spring (airborne) stays inside RK4's stability limit at 1 ms (1.1 < 2.8)
MIN_WHEEL_MASS = 10 * TREAD_MASS  # kg: below this the tread would be a sizeable part of it
STOP_TENDON = "suspension_stops"  # present only with stops
HUB_RADIUS_FRACTION = 0.6  # the hub geom's radius over the wheel radius (drawing and inertia only)
_STOP_RGBA = (0.9, 0.2, 0.2, 0.6)
_STOP_WIDTH = 0.01  # m, drawn inside the suspension's 0.02 m


def _site_z(spec: mujoco.MjSpec, name: str) -> float:
    return float(spec.site(name).pos[2])


def suspension_length(spec: mujoco.MjSpec, wheel_radius: float) -> float:
    """The suspension tendon's length at rest [m]."""
    return _site_z(spec, "body_bottom") - wheel_radius


def apply_params(spec: mujoco.MjSpec, params: QuarterCarParams) -> None:
    """Write ``params`` into the spec, each rest length with its preload: every joint at 0 is static."""
    if params.m_wheel < MIN_WHEEL_MASS:
        raise QcError(f"m_wheel must be at least {MIN_WHEEL_MASS:g} kg for the MuJoCo model "
                      f"(its tread takes {TREAD_MASS:g} kg), got {params.m_wheel:g}")
    radius = params.wheel_radius
    if radius >= _site_z(spec, "body_bottom"):
        raise QcError(f"wheel_radius must be below {_site_z(spec, 'body_bottom')} m for this layout, got {radius}")
    spec.geom("seat_mass").mass = params.m_seat
    spec.geom("body_mass").mass = params.m_body
    spec.geom("wheel_mass").mass = params.m_wheel - TREAD_MASS
    spec.geom("tread").mass = TREAD_MASS
    for name, size in (("tread", radius), ("tyre_visual", radius),
                       ("wheel_mass", HUB_RADIUS_FRACTION * radius)):
        spec.geom(name).size[0] = size
        spec.geom(name).pos = [0.0, 0.0, radius]
    hub_site = spec.site("wheel_hub")
    hub_site.pos = [hub_site.pos[0], hub_site.pos[1], radius]
    p, g = params, GRAVITY
    seat_length = _site_z(spec, "seat_bottom") - _site_z(spec, "body_top")
    preloads = {  # tendon -> (stiffness, damping, geometric length, static compression force)
        "seat_spring": (p.k_seat, p.c_seat, seat_length, p.m_seat * g),
        "suspension": (p.k_susp, p.c_susp, suspension_length(spec, radius), (p.m_seat + p.m_body) * g),
        # The tread's own weight rests on the road, not on the tyre spring.
        "tyre": (p.k_tyre, p.c_tyre, radius, (p.total_mass - TREAD_MASS) * g),
    }
    for name, (k, c, length, load) in preloads.items():
        tendon = spec.tendon(name)
        tendon.stiffness = [k, 0.0, 0.0]
        tendon.damping = [c, 0.0, 0.0]
        tendon.springlength = [length + load / k] * 2
    _apply_stops(spec, params)


def _apply_stops(spec: mujoco.MjSpec, params: QuarterCarParams) -> None:
    old = next((t for t in spec.tendons if t.name == STOP_TENDON), None)
    if old is not None:
        spec.delete(old)
    if not params.has_stops:
        return
    length = suspension_length(spec, params.wheel_radius)  # L0: every joint at 0 is static
    if math.isfinite(params.bump_clearance) and not params.bump_clearance < length:
        raise QcError(f"bump_clearance must be below the suspension's length {length:g} m for this layout "
                      f"(the body would reach the wheel first), got {params.bump_clearance:g}")
    tendon = spec.add_tendon(name=STOP_TENDON, width=_STOP_WIDTH, rgba=list(_STOP_RGBA))
    tendon.wrap_site("wheel_hub")
    tendon.wrap_site("body_bottom")
    tendon.stiffness = [params.k_stop, 0.0, 0.0]
    tendon.damping = [0.0, 0.0, 0.0]
    # -inf / +inf: no stop on that side (MuJoCo compares the length with them, never subtracts).
    tendon.springlength = [length - params.bump_clearance, length + params.rebound_clearance]


def read_params(model: mujoco.MjModel) -> QuarterCarParams:
    """The QuarterCarParams a compiled model carries (inverse of apply_params)."""

    def body_mass(name):
        return float(model.body_mass[model.body(name).id])

    def tendon(name):
        tid = model.tendon(name).id
        return float(np.ravel(model.tendon_stiffness[tid])[0]), float(np.ravel(model.tendon_damping[tid])[0])

    (k_seat, c_seat), (k_susp, c_susp), (k_tyre, c_tyre) = map(tendon, ("seat_spring", "suspension", "tyre"))
    has_tread = _has(model, mujoco.mjtObj.mjOBJ_BODY, "tread")
    stops = {}  # without the stop tendon, no stops
    if _has(model, mujoco.mjtObj.mjOBJ_TENDON, STOP_TENDON):
        tid = model.tendon(STOP_TENDON).id
        length = float(model.tendon_length0[tid])  # L0, the tendon's length with every joint at 0
        lo, hi = (float(v) for v in model.tendon_lengthspring[tid])  # -inf / inf: no stop that side
        stops = {"k_stop": tendon(STOP_TENDON)[0], "bump_clearance": length - lo,
                 "rebound_clearance": hi - length}
    return QuarterCarParams(
        m_seat=body_mass("seat"), m_body=body_mass("body"),
        m_wheel=body_mass("wheel") + (body_mass("tread") if has_tread else 0.0),
        k_seat=k_seat, k_susp=k_susp, k_tyre=k_tyre, c_seat=c_seat, c_susp=c_susp, c_tyre=c_tyre,
        wheel_radius=float(model.geom_size[model.geom("tread").id][0]) if has_tread
        else float(model.site_pos[model.site("wheel_hub").id][2]),
        **stops,
    )


def _has(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> bool:
    return mujoco.mj_name2id(model, kind, name) >= 0
