"""Engine settings a sweep varies (engine, precision, integrator, timestep, tread contact, a sampled
road's terrain geometry); the reference and the grading keep the scenario's own road."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from qc_mujoco.sim import engine, engines, model
from qc_mujoco.sim.model import TESTBED, apply_contact
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import terrain
from qc_mujoco.scenario.scenarios import REPRESENTATIONS
from qc_mujoco.errors import QcError

__all__ = ["EngineSettings", "check", "canonical", "prepare", "resample"]


@dataclass(frozen=True)
class EngineSettings:
    """How the engine runs; None (or 'testbed') keeps the runner's default."""

    integrator: str | None = None  # model.INTEGRATORS; None: the scenario's
    timestep: float | None = None  # [s]; None: the scenario's
    solref: tuple | str | None = None  # tread contact: (timeconst [s], dampratio) or (-k [N/m], -c [N s/m])
    solimp: tuple | str | None = None  # (dmin, dmax, width [m][, midpoint, power])
    tread_mass: float | None = None  # [kg], out of m_wheel; None: model.TREAD_MASS
    representation: str | None = None  # 'boxes' or 'heightfield' where the scenario has no such option
    terrain_dx: float | None = None  # [m] the engine's terrain grid spacing, for sampled roads
    engine: str | None = None  # sim.engines' name; None: MuJoCo C
    precision: str | None = None  # None: the engine's default

    @property
    def contact_changed(self) -> bool:
        return any(v not in (None, TESTBED) for v in (self.solref, self.solimp, self.tread_mass))

    @property
    def terrain_changed(self) -> bool:
        return self.representation is not None or self.terrain_dx is not None


def check(s: EngineSettings, scenario, params) -> None:
    """QcError if ``s`` cannot apply to ``scenario`` with ``params`` (or its engine is missing)."""
    engines.get(s.engine or engines.DEFAULT, s.precision)
    if s.contact_changed and scenario.kinematic:
        raise QcError(f"solref, solimp and tread_mass apply to terrain scenarios only, not {scenario.name!r} "
                      f"(it has no tread contact)")
    if s.terrain_changed and scenario.kinematic:
        raise QcError(f"representation and terrain_dx apply to terrain scenarios only, not {scenario.name!r}")
    if s.representation is not None and s.representation not in REPRESENTATIONS:
        raise QcError(f"unknown terrain representation {s.representation!r}; available: {', '.join(REPRESENTATIONS)}")
    if s.terrain_dx is not None:
        if not scenario.profile.uniform:
            raise QcError(f"terrain_dx applies to roads sampled on a grid (iso_road, bump on a heightfield), "
                          f"not {scenario.profile.name!r}")
        if not 0 < s.terrain_dx <= params.wheel_radius:
            raise QcError(f"terrain_dx must be in (0, wheel_radius] = (0, {params.wheel_radius:g}] m, "
                          f"got {s.terrain_dx:g}")
    if s.timestep is not None and not 0 < s.timestep <= 0.1:
        raise QcError(f"timestep must be in (0, 0.1] s, got {s.timestep:g}")
    if s.tread_mass is not None and not 0 < s.tread_mass <= params.m_wheel / 10:
        raise QcError(f"tread_mass must be in (0, m_wheel / 10] = (0, {params.m_wheel / 10:g}] kg, "
                      f"got {s.tread_mass:g}")
    if isinstance(s.solimp, tuple):
        dmin, dmax, width = s.solimp[:3]
        if not (0 < dmin <= dmax < 1 and width > 0):
            raise QcError(f"solimp needs 0 < dmin <= dmax < 1 and width > 0, got {' '.join(map(str, s.solimp))}")
    if isinstance(s.solref, tuple):
        a, b = s.solref
        if (a > 0) != (b > 0) or a == 0:
            raise QcError(f"solref needs (timeconst > 0, dampratio > 0) or (-stiffness < 0, -damping < 0), "
                          f"got {a:g} {b:g}")


def canonical(s: EngineSettings, scenario) -> dict:
    """The settings, defaults filled in, for the run's hash; engine and precision only where not
    MuJoCo C's float64 (earlier sweeps' runs keep their ids)."""
    engine = s.engine or engines.DEFAULT
    precision = s.precision or engines.ENGINES[engine].precisions[0]
    other = {"engine": engine, "precision": precision}
    return {**({} if other == {"engine": engines.DEFAULT, "precision": "float64"} else other),
        "integrator": s.integrator or scenario.integrator,
        "timestep": scenario.timestep if s.timestep is None else s.timestep,
        "solref": None if s.solref in (None, TESTBED) else list(s.solref),
        "solimp": None if s.solimp in (None, TESTBED) else list(s.solimp),
        "tread_mass": model.TREAD_MASS if s.tread_mass is None else s.tread_mass,
        "representation": s.representation, "terrain_dx": s.terrain_dx,
    }


def prepare(vehicle: str, scenario, params, s: EngineSettings) -> engine.EngineRun:
    """runner.prepare with ``s`` applied; the inputs are always the scenario's own."""
    geometry = scenario if not s.terrain_changed else dataclasses.replace(
        scenario, representation=s.representation or scenario.representation,
        profile=resample(scenario.profile, s.terrain_dx))
    tread = None if s.tread_mass in (None, TESTBED) else s.tread_mass  # for the stiffness check
    prepared = runner.prepare(vehicle, geometry, params=params, timestep=s.timestep, tread_mass=tread,
                              integrator=s.integrator or scenario.integrator)
    if s.terrain_changed:
        inputs = scenario.inputs(prepared.inputs.t, params.wheel_radius)
        prepared = engine.EngineRun(prepared.built, inputs, x0=scenario.start_x(params.wheel_radius),
                                    speed=scenario.speed)
    if s.contact_changed:
        built = apply_contact(prepared.built, solref=s.solref, solimp=s.solimp, tread_mass=s.tread_mass)
        prepared = dataclasses.replace(prepared, built=built)
    return prepared


def resample(profile: terrain.Profile, dx: float | None) -> terrain.Profile:
    """``profile`` on a uniform grid of about ``dx`` [m] (itself for None)."""
    if dx is None:
        return profile
    x0, x1 = profile.x_range
    x = np.linspace(x0, x1, max(2, math.ceil((x1 - x0) / dx) + 1))
    return terrain.sampled(x, profile.height(x), name=f"{profile.name}, resampled every {dx:g} m")
