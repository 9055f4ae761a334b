"""The static tyre deflection of a MuJoCo model: the contact adds no compliance of its own."""

from __future__ import annotations

import mujoco
import numpy as np

from linear_ref import GRAVITY, PRESETS
from qc_mujoco.sim import model
from qc_mujoco.scenario.terrain import flat

__all__ = ["SETTLE_DAMPING", "SETTLE_STEPS", "SETTLE_TIMESTEP", "static_tyre_deflection"]

SETTLE_STEPS = 8000  # 8 s at 1 ms: the drop settles
SETTLE_TIMESTEP = 1e-3  # s
SETTLE_DAMPING = 5000.0  # N s/m on each mass while settling; no effect on the statics


def static_tyre_deflection(vehicle: str, *, integrator: str = "RK4") -> tuple[float, float, float]:
    """(sink, weight / k_tyre) [m] of the car dropped onto a flat road, and the road's load [N]."""
    p = PRESETS[vehicle]
    spec = model.load_spec(vehicle)
    model.apply_params(spec, p)
    model.set_terrain(spec, flat(-5.0, 5.0))
    model.set_integrator(spec, integrator, SETTLE_TIMESTEP)
    for name, (a, b) in {"seat_spring": ("seat_bottom", "body_top"), "suspension": ("body_bottom", "wheel_hub"),
                         "tyre": ("wheel_hub", "tread_patch")}.items():
        free = spec.site(a).pos[2] - spec.site(b).pos[2]
        spec.tendon(name).springlength = [free, free]
    m = spec.compile()
    for mass in model.MASSES:
        m.dof_damping[m.jnt_dofadr[m.joint(f"{mass}_z").id]] = SETTLE_DAMPING
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, nstep=SETTLE_STEPS)
    sink = -float(d.qpos[m.jnt_qposadr[m.joint("wheel_z").id]])
    force, road = np.zeros(6), 0.0
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, force)
        road += abs(force[0] * d.contact[i].frame[2])  # normal force, its vertical share
    return sink, p.total_mass * GRAVITY / p.k_tyre, road
