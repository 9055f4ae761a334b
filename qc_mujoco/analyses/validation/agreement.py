"""The agreement map: the pothole over speed x depth x length, every cell run through the runner
at the scenario's defaults, reduced to a :class:`CellRun` and graded against the exact contact
reference; beside the grid, config.map_stops on every car with bump and rebound stops (the exact
reference has them too): the stops engaged and the travel past each clearance."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from qc_mujoco.errors import DivergenceError
from qc_mujoco.grading import compare
from qc_mujoco.pipeline import runner
from qc_mujoco.scenario import scenarios
from qc_mujoco.analyses.validation.config import COST_TERRAIN_STEP, Config, RunLog, StopCase, steps

# AgreementMap's per-cell arrays, in order -> fill value of a diverged cell
CELL_ARRAYS = {"nrmse": np.nan, "integration_nrmse": np.nan, "worst_channel": "", "verdict": "diverged",
               "verdict_reason": "diverged", "lift_off": False, "reference_lift_off": False,
               "min_tyre_force_n": np.nan, "reference_min_tyre_force_n": np.nan,
               "linear_model_nrmse": np.nan, "linear_model_valid": False, "reference_flights": 0,
               "missed_flights": 0, "spurious_flights": 0, "lift_off_time_error_s": np.nan,
               "landing_time_error_s": np.nan, "timestep_s": np.nan}
STOPS = ("bump", "rebound")


@dataclass(frozen=True)
class CellRun:
    """One terrain run against the exact contact reference. nrmse, integration_nrmse,
    linear_model_nrmse: the largest displacement NRMSE of the engine, of its integration share, of
    the linear model [-]; lift_off: a tyre rose above compare.LIFT_OFF_GAP_M; linear_min_tyre_force_n
    [N] (negative: it pulls); reference_flights (any length), missed and spurious ones (of
    flights.MIN_FLIGHT_S or more); lift-off/landing time errors: the largest matched [s] (nan: none)."""

    nrmse: float
    integration_nrmse: float
    worst_channel: str
    verdict: str
    verdict_reason: str
    lift_off: bool
    reference_lift_off: bool
    min_tyre_force_n: float
    linear_min_tyre_force_n: float
    linear_model_nrmse: float
    linear_model_valid: bool
    reference_flights: int
    missed_flights: int
    spurious_flights: int
    lift_off_time_error_s: float
    landing_time_error_s: float
    flight_time_tolerance_s: float
    timestep_s: float = float("nan")  # the run's MuJoCo step [s] (the scenario's default on the map)


def measure(res: runner.RunResult) -> CellRun:
    c, names = res.comparison, compare.DISPLACEMENTS
    f, lin = c.flights, c.linear_model
    return CellRun(
        nrmse=max(c.channels[n].nrmse for n in names),
        integration_nrmse=max(c.budget[n].integration for n in names) if c.budget else float("nan"),
        worst_channel=c.worst_displacement, verdict=c.verdict, verdict_reason=c.verdict_reason,
        lift_off=c.contact.lift_off,
        reference_lift_off=any(r.max_gap_m > compare.LIFT_OFF_GAP_M for r in f.reference_flights),
        min_tyre_force_n=c.contact.min_tyre_force_n, linear_min_tyre_force_n=lin.min_tyre_force_n,
        linear_model_nrmse=max(lin.channels[n] for n in names), linear_model_valid=lin.valid,
        reference_flights=len(f.reference_flights), missed_flights=len(f.missed_flights),
        spurious_flights=len(f.spurious_flights), lift_off_time_error_s=float(f.lift_off_time_error_s),
        landing_time_error_s=float(f.landing_time_error_s), flight_time_tolerance_s=f.time_tolerance_s,
        timestep_s=float(res.timestep))


def cell_work(sc: scenarios.Scenario) -> int:
    return COST_TERRAIN_STEP * steps(sc.duration, sc.timestep)


@dataclass(frozen=True)
class GradedJob:
    """One runner.run at the scenario's defaults (params None: the preset), logged under ``label``."""

    vehicle: str
    scenario: scenarios.Scenario
    label: str
    params: object = None


def run_graded(jobs: list, reduce: Callable, log: RunLog) -> list:
    """``reduce(runner.run(job))`` (None: diverged) for every GradedJob in turn, each logged;
    ``reduce`` keeps numbers only, so one whole run is held at a time."""
    out = []
    for job in jobs:
        try:
            res = runner.run(job.vehicle, job.scenario, params=job.params)
        except DivergenceError:
            res = None
        out.append(None if res is None else reduce(res))
        log.add(job.label, {} if res is None else res.engine.warnings, diverged=res is None)
    return out


@dataclass(frozen=True)
class AgreementMap:
    """The pothole grid: arrays (vehicle x length x depth x speed) over vehicles, lengths_m [m],
    depths_m [m], speeds_m_s [m/s], each the CellRun field of its name (verdict 'diverged' where
    the run did; reference_min_tyre_force_n: linear_min_tyre_force_n [N]); stops: the StopCells."""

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
    """Counts of cells and the map's extremes (None: no cell qualifies). linear_regime: no lift-off on
    either side; max_integration_fraction: the largest integration share of NRMSE above the tolerance."""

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
    ran = np.isfinite(amap.nrmse)
    linear = ~amap.lift_off & ~amap.reference_lift_off & ran
    above = np.isfinite(amap.integration_nrmse) & ran & (amap.nrmse > amap.tolerance)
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
    """The GradedJob of every pothole cell, in the map's (C) order."""
    return [GradedJob(v, _scenario(speed, depth, length), f"pothole {v} v={speed:g} m/s depth={depth:g} m "
                                                          f"length={length:g} m")
            for v in config.vehicles for length in config.map_lengths for depth in config.map_depths
            for speed in config.map_speeds]


def agreement_map(config: Config, *, log: RunLog | None = None) -> AgreementMap:
    """Every pothole cell and stops cell, run in this process."""
    log = RunLog() if log is None else log
    return assemble_map(config, run_graded(map_jobs(config), measure, log), stop_cells(config, log=log))


def assemble_map(config: Config, cells: list, stops: tuple) -> AgreementMap:
    """The AgreementMap of the CellRuns (None: diverged) of :func:`map_jobs` and the StopCells."""
    shape = (len(config.vehicles), len(config.map_lengths), len(config.map_depths), len(config.map_speeds))
    arrays = {name: np.full(shape, fill, dtype=object if isinstance(fill, str) else type(fill))
              for name, fill in CELL_ARRAYS.items()}
    tol_t = float("nan")
    for flat, cell in enumerate(cells):
        if cell is None:
            continue
        idx = np.unravel_index(flat, shape)
        for name in CELL_ARRAYS:  # reference_min_tyre_force_n: the linear model's
            arrays[name][idx] = getattr(cell, name.replace("reference_min", "linear_min"))
        tol_t = cell.flight_time_tolerance_s
    sc = _scenario(config.map_speeds[0], config.map_depths[0], config.map_lengths[0])
    return AgreementMap(tuple(config.vehicles), np.asarray(config.map_lengths, float),
                        np.asarray(config.map_depths, float), np.asarray(config.map_speeds, float),
                        tolerance=sc.tolerance, integrator=sc.integrator, flight_time_tolerance_s=tol_t,
                        stops=stops, **arrays)


@dataclass(frozen=True)
class StopCell:
    """One car on one StopCase: run (None: diverged); reference_engagements ((stop, count), ...);
    *_max_travel_m ((stop, m), ...): the largest travel past each clearance (negative: not reached)."""

    vehicle: str
    case: StopCase
    run: CellRun | None
    reference_engagements: tuple
    reference_max_travel_m: tuple
    engine_max_travel_m: tuple

    @property
    def engaged(self) -> bool:
        return any(n > 0 for _, n in self.reference_engagements)

    @property
    def label(self) -> str:
        c = self.case
        return (f"{self.vehicle.upper()} pothole {100 * c.depth_m:g} cm x {100 * c.length_m:g} cm at "
                f"{c.speed_m_s:g} m/s, stops at -{1e3 * c.bump_clearance_m:g}/"
                f"+{1e3 * c.rebound_clearance_m:g} mm, {c.k_stop_n_m:g} N/m")


def _travel(susp_defl: np.ndarray, params) -> tuple:
    """Largest travel past each clearance of a suspension deflection (N,) [m] (extension positive)."""
    return (("bump", float(np.max(-susp_defl)) - params.bump_clearance),
            ("rebound", float(np.max(susp_defl)) - params.rebound_clearance))


def _stop_reduce(res: runner.RunResult) -> tuple:
    counts = tuple((s, sum(1 for c in res.reference.stop_contacts if c.stop == s)) for s in STOPS)
    ref_travel = _travel(np.asarray(res.reference["susp_defl"]), res.params)
    return measure(res), counts, ref_travel, _travel(np.asarray(res.engine.channels["susp_defl"]), res.params)


def stop_cells(config: Config, *, log: RunLog | None = None) -> tuple:
    """A StopCell per case of config.map_stops and car (cases first)."""
    log = RunLog() if log is None else log
    cases = [(case, v) for case in config.map_stops for v in config.vehicles]
    jobs = [GradedJob(v, _scenario(c.speed_m_s, c.depth_m, c.length_m), f"stops {v} v={c.speed_m_s:g} m/s "
                      f"depth={c.depth_m:g} m length={c.length_m:g} m", runner.resolve_params(v, c.overrides))
            for c, v in cases]
    rows = run_graded(jobs, _stop_reduce, log)
    return tuple(StopCell(v, case, None, (), (), ()) if row is None else StopCell(v, case, *row)
                 for (case, v), row in zip(cases, rows))


def stops_work(config: Config) -> int:
    return len(config.vehicles) * sum(cell_work(_scenario(c.speed_m_s, c.depth_m, c.length_m))
                                      for c in config.map_stops)
