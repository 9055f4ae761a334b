"""QuarterCarParams <-> MuJoCo numbers: the one place where parameters become the quarter
car's masses, springs, dampers, rest lengths, wheel geometry and suspension stops.

:func:`apply_params` writes a ``QuarterCarParams`` into an ``MjSpec`` of a shipped vehicle
file (models/ice.xml, models/ev.xml); :func:`read_params` reads them back from a compiled
model. The tests check that the shipped files carry exactly ``linear_ref.ICE`` and
``linear_ref.EV`` and that every field survives the round trip.

Bump and rebound stops (``QuarterCarParams.bump_clearance``, ``rebound_clearance``,
``k_stop``) are a second spatial tendon beside the suspension, ``suspension_stops``, whose
linear spring has a dead band (``springlength = [lo, hi]``): no force while the suspension
length L lies in [lo, hi], ``-k_stop (L - lo)`` below and ``-k_stop (L - hi)`` above. With
s = body_z - wheel_z (the suspension's extension from static) and L0 the static length,
L = L0 + s, so lo = L0 - bump_clearance and hi = L0 + rebound_clearance give exactly

    bump stop     k_stop (-s - bump_clearance)     pushing body and wheel apart, while -s > bump_clearance
    rebound stop  k_stop (s - rebound_clearance)   pulling them together,         while s > rebound_clearance

undamped (the tendon's damping is 0). A joint limit cannot hold the relative motion (body and
wheel slide on the carriage separately); a tendon limit was measured against the spring and
rejected: a limit is a soft constraint whose force comes out of the constraint solver, so at
rest it depends on every other load on the bodies, not on the deflection alone (with its rate
tuned to k_stop: 0 N at 1-10 mm into the stop with no load; under a 10 kN push 1346 N at 1 mm
and 626 N at 10 mm, where the formula says 200 N and 2000 N), and a drop into it goes nearly
as deep as with no stop at all (34-35 mm against the exact 26.6 mm and 35.8 mm unstopped).
The dead-band spring is a passive force that equals the formula to rounding, and the drop
converges to the exact one with the timestep (8e-8 m at 1 ms, 1.3e-9 m at 0.1 ms).
Measured by ``python tests/test_model_stops.py``; see models/README.md ("Bump and rebound
stops"). Without stops (``params.has_stops`` false) no tendon is added and the compiled model
is exactly the one without this feature.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from linear_ref import GRAVITY, QuarterCarParams
from qc_mujoco.errors import QcError

__all__ = ["TREAD_MASS", "MIN_WHEEL_MASS", "STOP_TENDON", "apply_params", "read_params", "suspension_length"]

TREAD_MASS = 0.1  # kg, taken out of m_wheel: light enough to be 0.25% of the ICE wheel
#                   yet its 178 Hz hop on the tyre spring (when airborne) stays well inside
#                   RK4's stability limit at 1 ms (omega dt = 1.1 < 2.8).
MIN_WHEEL_MASS = 10 * TREAD_MASS  # kg: below this the tread would be a sizeable part of it
STOP_TENDON = "suspension_stops"  # the bump/rebound stop tendon, present only with stops
HUB_RADIUS_FRACTION = 0.6  # the hub geom's radius over the wheel radius (drawing and inertia only)
_STOP_RGBA = (0.9, 0.2, 0.2, 0.6)
_STOP_WIDTH = 0.01  # m, drawn inside the suspension's 0.02 m


def _site_z(spec: mujoco.MjSpec, name: str) -> float:
    return float(spec.site(name).pos[2])


def suspension_length(spec: mujoco.MjSpec, wheel_radius: float) -> float:
    """The suspension tendon's geometric length at rest [m]: body_bottom's height less the
    wheel centre's (the hub site sits at the wheel radius)."""
    return _site_z(spec, "body_bottom") - wheel_radius


def apply_params(spec: mujoco.MjSpec, params: QuarterCarParams) -> None:
    """Write ``params`` into the quarter-car spec: masses, springs, dampers, rest lengths,
    the wheel radius (tread sphere, tyre and hub visuals, hub site) and the suspension stops.

    Rest lengths are the tendon's geometric length plus its static preload over its
    stiffness, so that every slide joint at 0 is the static equilibrium under gravity.
    Stops are added only when ``params.has_stops`` (and replace any the spec had).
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
    hub.size[0] = HUB_RADIUS_FRACTION * radius
    hub.pos = [0.0, 0.0, radius]
    hub_site = spec.site("wheel_hub")
    hub_site.pos = [hub_site.pos[0], hub_site.pos[1], radius]

    g = GRAVITY
    preloads = {  # tendon -> (stiffness, damping, geometric length, static compression force)
        "seat_spring": (params.k_seat, params.c_seat,
                        _site_z(spec, "seat_bottom") - _site_z(spec, "body_top"), params.m_seat * g),
        "suspension": (params.k_susp, params.c_susp,
                       suspension_length(spec, radius), (params.m_seat + params.m_body) * g),
        # The tread's own weight rests on the road, not on the tyre spring.
        "tyre": (params.k_tyre, params.c_tyre, radius, (params.total_mass - TREAD_MASS) * g),
    }
    for name, (k, c, length, load) in preloads.items():
        tendon = spec.tendon(name)
        tendon.stiffness = [k, 0.0, 0.0]
        tendon.damping = [c, 0.0, 0.0]
        rest = length + load / k
        tendon.springlength = [rest, rest]
    _apply_stops(spec, params)


def _apply_stops(spec: mujoco.MjSpec, params: QuarterCarParams) -> None:
    """The bump/rebound stop tendon (see the module docstring), or none without stops."""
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
    """The QuarterCarParams a compiled quarter-car model carries (inverse of apply_params).

    A model without the stop tendon reads as no stops (both clearances inf, k_stop 0).
    """

    def body_mass(name):
        return float(model.body_mass[model.body(name).id])

    def tendon(name):
        tid = model.tendon(name).id
        return float(np.ravel(model.tendon_stiffness[tid])[0]), float(np.ravel(model.tendon_damping[tid])[0])

    k_seat, c_seat = tendon("seat_spring")
    k_susp, c_susp = tendon("suspension")
    k_tyre, c_tyre = tendon("tyre")
    has_tread = _has(model, mujoco.mjtObj.mjOBJ_BODY, "tread")
    wheel = body_mass("wheel") + (body_mass("tread") if has_tread else 0.0)
    return QuarterCarParams(
        m_seat=body_mass("seat"), m_body=body_mass("body"), m_wheel=wheel,
        k_seat=k_seat, k_susp=k_susp, k_tyre=k_tyre, c_seat=c_seat, c_susp=c_susp, c_tyre=c_tyre,
        wheel_radius=float(model.geom_size[model.geom("tread").id][0]) if has_tread
        else float(model.site_pos[model.site("wheel_hub").id][2]),
        **_read_stops(model),
    )


def _read_stops(model: mujoco.MjModel) -> dict:
    if not _has(model, mujoco.mjtObj.mjOBJ_TENDON, STOP_TENDON):
        return {}
    tid = model.tendon(STOP_TENDON).id
    length = float(model.tendon_length0[tid])  # L0, the tendon's length with every joint at 0
    lo, hi = (float(v) for v in model.tendon_lengthspring[tid])
    return {"bump_clearance": length - lo if math.isfinite(lo) else math.inf,
            "rebound_clearance": hi - length if math.isfinite(hi) else math.inf,
            "k_stop": float(np.ravel(model.tendon_stiffness[tid])[0])}


def _has(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> bool:
    return mujoco.mj_name2id(model, kind, name) >= 0
