"""What ``qc-mujoco paper`` runs: :class:`PaperConfig`, the full analysis (:data:`FULL`) and a
quick look (:data:`QUICK`)."""

from __future__ import annotations

import dataclasses
import os
from dataclasses import dataclass, field

import numpy as np


def all_cores() -> int:
    """The machine's core count (at least 1): the default number of worker processes."""
    return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class PaperConfig:
    """What :func:`qc_mujoco.analyses.paper.analyse` runs. Times [s], speeds [m/s], masses [kg], forces [N].

    Attributes:
      step_duration: length of each step run [s] (every response settles within 1% by ~1.6 s).
      step_height: the road step [m]: the paper's 100 mm pothole as an upward step, plotted
        per metre of step.
      step_force: the load step on one mass [N] (negative: downward).
      sine_freqs_hz: frequencies of MuJoCo's kinematic sine runs, the Bode points [Hz].
      sine_height: their amplitude [m] (small: the kinematic road is linear anyway).
      road_classes: ISO 8608 classes of the road grid; speeds: its speeds [m/s].
      road_duration: length of each road run [s]; seed: one road per class, the same for
        every car and speed.
      sweep_masses: unsprung masses run in MuJoCo and the reference [kg];
        sweep_reference_masses: the finer grid of the reference alone [kg] (cheap).
      sweep_class, sweep_speed: the sweep's road and speed [m/s];
        sweep_vehicles: the bodies the unsprung mass is swept on.
      jobs: worker processes for the ISO-road runs (default: every core of the machine).
    """

    step_duration: float = 5.0
    step_height: float = 0.1
    step_force: float = -1000.0
    sine_freqs_hz: tuple = (0.5, 1.0, 1.25, 1.5, 2.0, 3.0, 5.0, 8.0, 12.0, 20.0)
    sine_height: float = 0.01
    road_classes: tuple = ("A", "B", "C", "D")
    speeds: tuple = (10.0, 20.0, 30.0)
    road_duration: float = 10.0
    seed: int = 0
    sweep_masses: tuple = (30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0)
    sweep_reference_masses: tuple = tuple(float(m) for m in np.arange(30.0, 100.01, 2.5))
    sweep_class: str = "C"  # an average road ...
    sweep_speed: float = 20.0  # ... at 72 km/h
    sweep_vehicles: tuple = ("ice", "ev")
    jobs: int = field(default_factory=all_cores)

    def replace(self, **changes) -> "PaperConfig":
        """A copy with ``changes`` (field -> value)."""
        return dataclasses.replace(self, **changes)


FULL = PaperConfig()
"""The whole analysis: four road classes at three speeds, eight swept masses on both bodies
(2-3 minutes on 2 cores)."""

QUICK = PaperConfig(sine_freqs_hz=(1.0, 5.0), road_classes=("A",), speeds=(20.0,), road_duration=2.0,
                    sweep_masses=(40.0, 80.0), sweep_reference_masses=(40.0, 60.0, 80.0), sweep_vehicles=("ice",),
                    jobs=1)
"""A quick look at every part (``qc-mujoco paper --quick``, about 10 s): two Bode points,
one 2 s road, two swept masses on the ICE body. It runs in one process: its three road runs
take less time than starting worker interpreters would (``--jobs`` overrides)."""
