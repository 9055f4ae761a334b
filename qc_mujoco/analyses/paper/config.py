"""What ``qc-mujoco paper`` runs: :class:`PaperConfig`, :data:`FULL` and :data:`QUICK`."""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np


def all_cores() -> int:
    """The machine's core count (at least 1), the default workers."""
    return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class PaperConfig:
    """Times [s], speeds [m/s], masses [kg]; step_height [m]: the paper's 100 mm pothole as a step;
    step_force [N] on one mass (negative: down); seed: one road per class for every car and speed;
    sweep_masses: MuJoCo and the reference, sweep_reference_masses: the reference alone."""

    step_duration: float = 5.0  # every response settles within 1% by ~1.6 s
    step_height: float = 0.1
    step_force: float = -1000.0
    sine_freqs_hz: tuple = (0.5, 1.0, 1.25, 1.5, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0)  # MuJoCo's Bode points
    sine_height: float = 0.01  # small: the kinematic road is linear anyway
    road_classes: tuple = ("A", "B", "C", "D")  # ISO 8608
    speeds: tuple = (10.0, 20.0, 30.0)
    road_duration: float = 10.0
    seed: int = 0
    sweep_masses: tuple = (30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0)
    sweep_reference_masses: tuple = tuple(float(m) for m in np.arange(30.0, 100.01, 2.5))
    sweep_class: str = "C"  # an average road ...
    sweep_speed: float = 20.0  # ... at 72 km/h
    sweep_vehicles: tuple = ("ice", "ev")  # the bodies the unsprung mass is swept on
    jobs: int = field(default_factory=all_cores)


FULL = PaperConfig()
"""Four road classes at three speeds, eight swept masses on both bodies (2-3 minutes on 2 cores)."""

QUICK = PaperConfig(sine_freqs_hz=(1.0, 5.0), road_classes=("A",), speeds=(20.0,), road_duration=2.0,
                    sweep_masses=(40.0, 80.0), sweep_reference_masses=(40.0, 60.0, 80.0),
                    sweep_vehicles=("ice",), jobs=1)
"""``--quick``, about 10 s, in one process (cheaper than starting worker interpreters)."""
