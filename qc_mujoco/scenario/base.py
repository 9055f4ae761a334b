"""The :class:`Scenario`, its sampled :class:`Inputs`, a registry entry :class:`Builder` and the
limits the checks apply (no scenario module imported: ``scenarios`` and ``road`` build on it)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from qc_mujoco import arguments
from qc_mujoco.scenario import terrain
from qc_mujoco.errors import QcError

# NRMSE tolerances (a pass: every displacement within). Kinematic and force runs measure
# integration error alone (1%, met by orders of magnitude); terrain adds contact: the 2%.
TOLERANCE_KINEMATIC = 0.01
TOLERANCE_TERRAIN = 0.02

LEAD_S = 0.5  # s of flat road before the wheel reaches a terrain feature
MAX_DURATION_S = 600.0
MAX_STEPS = 10_000_000  # ~1 GB of state history; 10 s at 1 MHz
# The smallest inputs graded: round-off of ~1 m positions and ~3e3 N loads is ~2e-16 m, ~7e-13 N
# (--height 1e-300 gave 3e285%); at 1 um and 1 mN it is below 1e-9 of the signal.
SIGNAL_FLOOR_M = 1e-6
SIGNAL_FLOOR_N = 1e-3
# A contact normal further than this from vertical is a wall the tread cannot climb: a sharp
# edge half a wheel radius deep (cos = 1/2), applied to any road as the wheel centre's slope.
MAX_CONTACT_ANGLE_DEG = 60.0
RADIUS_MAX = 0.5  # m, the largest wheel radius the road extents allow for (scenarios._feature)


def check_timestep(timestep) -> float:
    """``timestep`` [s] as a float in (0, 0.1]."""
    dt = arguments.real("timestep", timestep, "s")
    if not (math.isfinite(dt) and 0 < dt <= 0.1):
        raise QcError(f"timestep must be a finite number in (0, 0.1] s, got {dt}")
    return dt


def _chirp(o: dict, t: np.ndarray) -> np.ndarray:
    from scipy.signal import chirp  # scipy.signal takes ~0.5 s to import: only when needed

    return o["amplitude"] * chirp(t, f0=o["f_start"], t1=t[-1], f1=o["f_end"], method="logarithmic", phi=-90)


# Kinematic scenario name -> its road (N,) [m] from its options and the time grid (N,) [s].
KINEMATIC_ROADS: dict[str, Callable[[dict, np.ndarray], np.ndarray]] = {
    "road_step": lambda o, t: np.full(t.size, o["height"]),  # already there at t = 0 (zero-order hold)
    "sine": lambda o, t: o["amplitude"] * np.sin(2 * np.pi * o["frequency"] * t),
    "chirp": _chirp,
}


@dataclass(frozen=True)
class Scenario:
    """One scenario, defaults filled in: ``kind`` 'kinematic', 'force' or 'terrain'; options in SI."""

    name: str
    kind: str
    duration: float
    options: dict = field(default_factory=dict)
    tolerance: float = TOLERANCE_KINEMATIC
    speed: float = 0.0
    profile: terrain.Profile | None = None
    representation: str = "boxes"
    feature_start: float = 0.0
    timestep: float = 1e-3
    integrator: str = "RK4"

    @property
    def kinematic(self) -> bool:  # the MuJoCo model on the kinematic road (no tread, no contact)
        return self.kind != "terrain"

    @property
    def hold(self) -> str:
        """The road input's hold: the mocap road 'zoh', terrain 'foh'."""
        return "foh" if self.kind == "terrain" else "zoh"

    def steps(self, timestep: float) -> int:
        """N = round(duration / timestep), 2 <= N <= MAX_STEPS."""
        timestep = check_timestep(timestep)
        n = int(round(self.duration / timestep))
        if n < 2:
            raise QcError(f"duration {self.duration} s is shorter than two timesteps of {timestep} s")
        if n > MAX_STEPS:
            raise QcError(f"duration / timestep = {self.duration:g} / {timestep:g} = {n:.3g} steps; at most "
                          f"{MAX_STEPS:.0e}: use a larger --timestep or a shorter --duration")
        return n

    def time_grid(self, timestep: float) -> np.ndarray:
        return np.arange(self.steps(timestep) + 1) * timestep

    def start_x(self, radius: float) -> float:
        """The tread centre's start [m]: LEAD_S, and at least radius + 0.1 m, before the feature."""
        return self.feature_start - max(LEAD_S * self.speed, radius + 0.1)

    def inputs(self, t: np.ndarray, radius: float) -> Inputs:
        """The inputs on ``t`` for a wheel of ``radius`` [m] (terrain: at the tread centre)."""
        n, o = t.size, self.options
        if self.kind == "terrain":
            x = self.start_x(radius) + self.speed * t
            return Inputs(t=t, road=terrain.road_input(self.profile, x, radius), forces={}, x=x)
        road = KINEMATIC_ROADS[self.name](o, t) if self.kind == "kinematic" else np.zeros(n)
        forces = {o["target"]: np.full(n, o["force"])} if self.kind == "force" else {}
        return Inputs(t=t, road=road, forces=forces, x=np.full(n, np.nan))


@dataclass(frozen=True)
class Inputs:
    """t (N,) [s], road (N,) [m], forces {target: (N,) [N]}, x the tread centre (N,) [m] (or nan)."""

    t: np.ndarray
    road: np.ndarray
    forces: dict
    x: np.ndarray


@dataclass(frozen=True)
class Builder:
    """A registry entry: ``options`` the make() keywords it takes (checked; None: the default)."""

    name: str
    options: tuple
    make: Callable[..., Scenario]
    check_wheel: Callable[[Scenario, float], None] | None = None
