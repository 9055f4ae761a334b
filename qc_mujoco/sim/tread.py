"""A built model's tread contact changed (a sweep's solref, solimp, tread mass) and its static
equilibrium found again, the search wider than model.MAX_SINK (MuJoCo's default contact sinks
the EV's tread about 0.2 m)."""

from __future__ import annotations

import dataclasses

import mujoco

from linear_ref import GRAVITY
from qc_mujoco.errors import QcError
from qc_mujoco.sim import model

__all__ = ["TESTBED", "apply_contact"]

TESTBED = "testbed"  # a solref / solimp value: the testbed's own
MAX_SOFT_SINK_FRACTION = 0.9  # a contact sinking more than this share of the wheel radius cannot carry the car


def apply_contact(built: model.BuiltModel, *, solref=None, solimp=None, tread_mass=None) -> model.BuiltModel:
    """A copy of ``built`` with the tread contact changed (None or TESTBED: unchanged)."""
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
        qpos_eq = model.static_equilibrium(m, kinematic=False, max_sink=upper)
    except QcError:
        raise QcError(f"the tread contact cannot carry the car within {upper:g} m of sink: it is too soft") from None
    return dataclasses.replace(built, model=m, qpos_eq=qpos_eq)
