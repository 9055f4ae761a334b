"""What the sim layer hands up, as plain data that imports no MuJoCo: an engine's result, the
model's parts at rest (for drawings), the carriage's start and the terrain's width. A process that
only reads these (the recording's writer, recording.background) then starts 0.14 s sooner."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["CARRIAGE_START", "TERRAIN_WIDTH", "EngineResult", "Layout"]

CARRIAGE_START = -1.0  # m: tread centre 1 m before the default pothole's leading edge
TERRAIN_WIDTH = 2.0  # m across y


@dataclass(frozen=True)
class EngineResult:
    """What an engine computed on t (N,) [s], each (N,), SI, from static equilibrium: ``channels``
    by reference output name; carriage_x, the tread centre; tread_height, the tread's bottom above
    the flat road; contact_force, upward on the tread [N] (0 when kinematic); in_contact, a force
    above CONTACT_EPS_N (all True when kinematic); warnings, name -> count. A run without sensors
    (EngineRun.sensors False) has no ``*_acc`` channels and, over terrain, None for contact_force and
    in_contact."""

    t: np.ndarray
    channels: dict
    carriage_x: np.ndarray
    carriage_speed: np.ndarray
    tread_disp: np.ndarray
    tread_height: np.ndarray
    contact_force: np.ndarray
    in_contact: np.ndarray
    warnings: dict = field(default_factory=dict)
    wall_time_s: float = 0.0



@dataclass(frozen=True)
class Layout:
    """The parts at rest, for drawings: heights above the road [m] in the carriage frame; half sizes."""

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
