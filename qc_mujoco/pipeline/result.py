"""A run's result as plain data (fileio.summary and recording render it): its module, and those of
its fields' types, import neither MuJoCo nor SciPy, so a process that only reads results (the
recording's writer, recording.background) need not import them (0.26 s)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from linear_ref import QuarterCarParams, Response
from qc_mujoco.grading.compare import Comparison
from qc_mujoco.scenario.base import Scenario
from qc_mujoco.sim.records import EngineResult

__all__ = ["RunResult"]


@dataclass(frozen=True)
class RunResult:
    """One run. t, road, x: (N,) time [s], the reference's road, the tread centre [m] (nan when
    kinematic); reference: a ContactResponse (the linear Response when kinematic); gap: (N,)
    :func:`massless_gap`, 0 on the road; cached: read from the run cache (the computed run's times)."""

    vehicle: str
    scenario: Scenario
    params: QuarterCarParams
    integrator: str
    timestep: float
    t: np.ndarray
    road: np.ndarray
    x: np.ndarray
    engine: EngineResult
    reference: Response
    gap: np.ndarray
    comparison: Comparison
    provenance: dict = field(default_factory=dict)
    linear: Response | None = None
    cached: bool = False

    @property
    def verdict(self) -> str:
        return self.comparison.verdict
