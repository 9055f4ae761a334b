"""The agreement map: the pothole over speed x depth x length, every cell run at the
scenario's defaults and graded against the exact contact reference (the engine's and the
linear model's NRMSE, flights); the stops cells (:mod:`.stops`) sit beside the grid."""

from __future__ import annotations

from dataclasses import dataclass

import math

import numpy as np

from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses.validation.cell import measure
from qc_mujoco.analyses.validation.config import Config
from qc_mujoco.analyses.validation.runs import GradedJob, RunLog, run_graded
from qc_mujoco.analyses.validation.stops import stop_cells

# CellRun field -> (AgreementMap array, fill value of a diverged cell)
_ARRAYS = {"nrmse": np.nan, "integration_nrmse": np.nan, "worst_channel": "", "verdict": "diverged",
           "verdict_reason": "diverged", "lift_off": False, "reference_lift_off": False,
           "min_tyre_force_n": np.nan, "linear_min_tyre_force_n": np.nan, "linear_model_nrmse": np.nan,
           "linear_model_valid": False, "reference_flights": 0, "missed_flights": 0, "spurious_flights": 0,
           "lift_off_time_error_s": np.nan, "landing_time_error_s": np.nan, "timestep_s": np.nan}


@dataclass(frozen=True)
class AgreementMap:
    """The pothole grid: arrays (vehicle x length x depth x speed) over vehicles, lengths_m
    [m], depths_m [m], speeds_m_s [m/s], each the CellRun field of its name (verdict
    'diverged' where the run did; reference_min_tyre_force_n is CellRun's
    linear_min_tyre_force_n [N]). tolerance: NRMSE bound [-]; flight_time_tolerance_s [s];
    stops: the StopCells."""

    vehicles: tuple
    lengths_m: np.ndarray
    depths_m: np.ndarray
    speeds_m_s: np.ndarray
    nrmse: np.ndarray
    integration_nrmse: np.ndarray
    worst_channel: np.ndarray
    verdict: np.ndarray
    verdict_reason: np.ndarray
    lift_off: np.ndarray
    reference_lift_off: np.ndarray
    min_tyre_force_n: np.ndarray
    reference_min_tyre_force_n: np.ndarray
    linear_model_nrmse: np.ndarray
    linear_model_valid: np.ndarray
    reference_flights: np.ndarray
    missed_flights: np.ndarray
    spurious_flights: np.ndarray
    lift_off_time_error_s: np.ndarray
    landing_time_error_s: np.ndarray
    timestep_s: np.ndarray
    tolerance: float
    integrator: str
    flight_time_tolerance_s: float = float("nan")
    stops: tuple = ()

    @property
    def timestep_range(self) -> tuple[float, float]:
        """The smallest and largest MuJoCo step of the cells that ran [s] (nan: none ran)."""
        ran = self.timestep_s[np.isfinite(self.timestep_s)]
        return (float(ran.min()), float(ran.max())) if ran.size else (math.nan, math.nan)


@dataclass(frozen=True)
class Cell:
    """One pothole cell: vehicle, length [m], depth [m], speed [m/s], an NRMSE of it [-]."""

    vehicle: str
    length_m: float
    depth_m: float
    speed_m_s: float
    nrmse: float


@dataclass(frozen=True)
class AgreementSummary:
    """Counts of cells over the map and its extremes (None where no cell qualifies).
    linear_regime: no lift-off on either side; worst_linear_cell: of those, the largest
    engine NRMSE; worst_linear_model_cell carries the linear model's NRMSE;
    max_integration_fraction: the largest integration share over its cell's NRMSE among
    the cells above the tolerance [-]."""

    cells: int
    engine_lift_off: int
    reference_predicts_lift_off: int
    lift_off_agree: int
    engine_only: int
    reference_only: int
    linear_regime: int
    linear_regime_above_tolerance: int
    diverged: int
    worst_linear_cell: Cell | None
    max_integration_nrmse: float | None
    max_integration_fraction: float | None
    passed: int = 0
    failed: int = 0
    missed_flights: int = 0
    spurious_flights: int = 0
    cells_missing_a_flight: int = 0
    linear_model_invalid: int = 0
    worst_cell: Cell | None = None
    worst_linear_model_cell: Cell | None = None
    max_lift_off_time_error_s: float | None = None
    max_landing_time_error_s: float | None = None

    @property
    def all_pass(self) -> bool:
        """Every cell passed (none failed or diverged) and no reference flight was missed."""
        return self.cells > 0 and self.passed == self.cells and self.missed_flights == 0


def _worst(amap: AgreementMap, values: np.ndarray, where: np.ndarray) -> Cell | None:
    where = where & np.isfinite(values)
    if not where.any():
        return None
    idx = np.unravel_index(int(np.argmax(np.where(where, values, -np.inf))), values.shape)
    return Cell(amap.vehicles[idx[0]], float(amap.lengths_m[idx[1]]), float(amap.depths_m[idx[2]]),
                float(amap.speeds_m_s[idx[3]]), float(values[idx]))


def _max(values: np.ndarray) -> float | None:
    finite = values[np.isfinite(values)]
    return float(finite.max()) if finite.size else None


def agreement_summary(amap: AgreementMap) -> AgreementSummary:
    """The counts of :class:`AgreementSummary` over ``amap``."""
    ran = np.isfinite(amap.nrmse)
    linear = ~amap.lift_off & ~amap.reference_lift_off & ran
    finite = np.isfinite(amap.integration_nrmse)
    above = finite & ran & (amap.nrmse > amap.tolerance)
    return AgreementSummary(
        cells=int(amap.nrmse.size), engine_lift_off=int(amap.lift_off.sum()),
        reference_predicts_lift_off=int(amap.reference_lift_off.sum()),
        lift_off_agree=int((amap.lift_off == amap.reference_lift_off).sum()),
        engine_only=int((amap.lift_off & ~amap.reference_lift_off).sum()),
        reference_only=int((~amap.lift_off & amap.reference_lift_off).sum()),
        linear_regime=int(linear.sum()),
        linear_regime_above_tolerance=int((linear & (amap.nrmse > amap.tolerance)).sum()),
        diverged=int((amap.verdict == "diverged").sum()), worst_linear_cell=_worst(amap, amap.nrmse, linear),
        max_integration_nrmse=_max(amap.integration_nrmse),
        max_integration_fraction=float(np.max(amap.integration_nrmse[above] / amap.nrmse[above]))
        if above.any() else None,
        passed=int((amap.verdict == "pass").sum()), failed=int((amap.verdict == "fail").sum()),
        missed_flights=int(amap.missed_flights.sum()), spurious_flights=int(amap.spurious_flights.sum()),
        cells_missing_a_flight=int((amap.missed_flights > 0).sum()),
        linear_model_invalid=int((ran & ~amap.linear_model_valid).sum()),
        worst_cell=_worst(amap, amap.nrmse, ran),
        worst_linear_model_cell=_worst(amap, amap.linear_model_nrmse, ran),
        max_lift_off_time_error_s=_max(amap.lift_off_time_error_s),
        max_landing_time_error_s=_max(amap.landing_time_error_s))


def _scenario(speed: float, depth: float, length: float) -> scenarios.Scenario:
    return scenarios.make("pothole", speed=speed, depth=depth, length=length)


def map_jobs(config: Config) -> list:
    """The GradedJob of every pothole cell of config, in the map's (C) order."""
    return [GradedJob(v, _scenario(speed, depth, length), f"pothole {v} v={speed:g} m/s depth={depth:g} m "
                                                          f"length={length:g} m")
            for v in config.vehicles for length in config.map_lengths for depth in config.map_depths
            for speed in config.map_speeds]


def agreement_map(config: Config, *, log: RunLog | None = None) -> AgreementMap:
    """Every pothole cell and stops cell of config, run in this process."""
    log = RunLog() if log is None else log
    cells = run_graded(map_jobs(config), measure, log)
    return assemble_map(config, cells, stop_cells(config, log=log))


def assemble_map(config: Config, cells: list, stops: tuple) -> AgreementMap:
    """The AgreementMap of the CellRuns (None: diverged) of :func:`map_jobs`, in order, and ``stops``."""
    shape = (len(config.vehicles), len(config.map_lengths), len(config.map_depths), len(config.map_speeds))
    arrays = {name: np.full(shape, fill, dtype=object if isinstance(fill, str) else type(fill))
              for name, fill in _ARRAYS.items()}
    tol_t = float("nan")
    for flat, cell in enumerate(cells):
        if cell is None:
            continue
        idx = np.unravel_index(flat, shape)
        for name in _ARRAYS:
            arrays[name][idx] = getattr(cell, name)
        tol_t = cell.flight_time_tolerance_s
    sc = _scenario(config.map_speeds[0], config.map_depths[0], config.map_lengths[0])
    linear_min = arrays.pop("linear_min_tyre_force_n")
    return AgreementMap(tuple(config.vehicles), np.asarray(config.map_lengths, float),
                        np.asarray(config.map_depths, float), np.asarray(config.map_speeds, float),
                        reference_min_tyre_force_n=linear_min, tolerance=sc.tolerance,
                        integrator=sc.integrator, flight_time_tolerance_s=tol_t,
                        stops=stops, **arrays)
