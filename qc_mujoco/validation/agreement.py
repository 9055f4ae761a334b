"""The agreement map: the pothole over speed x depth x length through the runner: NRMSE,
its integration share, and lift-off in the engine and in the reference's tyre force.
A finding, not a graded check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from qc_mujoco import compare, runner, scenarios
from qc_mujoco.errors import DivergenceError
from qc_mujoco.validation.config import Config
from qc_mujoco.validation.runs import COST_TERRAIN_STEP, RunLog, no_progress, steps

DISPLACEMENTS = compare.DISPLACEMENTS


@dataclass(frozen=True)
class AgreementMap:
    """The pothole grid. Arrays are (vehicle x length x depth x speed), in the orders of
    vehicles, lengths_m [m], depths_m [m], speeds_m_s [m/s].

    nrmse: largest displacement NRMSE of the cell [-] (nan if it diverged);
    integration_nrmse: the part of it a kinematic twin attributes to integration [-]
    (runner's error budget; the rest is contact, the tread and the rolling-wheel input);
    worst_channel: the displacement with the largest NRMSE; verdict: 'pass', 'fail',
    'nonlinear' or 'diverged'; lift_off: the engine's tyre left the road;
    reference_lift_off: the reference's tyre force goes below minus the static load;
    min_tyre_force_n / reference_min_tyre_force_n: smallest contact force in the engine
    and static load plus smallest dynamic tyre force in the reference [N].
    tolerance: the scenario's NRMSE bound [-]; integrator, timestep [s]: engine settings.
    """

    vehicles: tuple
    lengths_m: np.ndarray
    depths_m: np.ndarray
    speeds_m_s: np.ndarray
    nrmse: np.ndarray
    integration_nrmse: np.ndarray
    worst_channel: np.ndarray
    verdict: np.ndarray
    lift_off: np.ndarray
    reference_lift_off: np.ndarray
    min_tyre_force_n: np.ndarray
    reference_min_tyre_force_n: np.ndarray
    tolerance: float
    integrator: str
    timestep: float


@dataclass(frozen=True)
class Cell:
    """One pothole cell: vehicle, length [m], depth [m], speed [m/s], its NRMSE [-]."""

    vehicle: str
    length_m: float
    depth_m: float
    speed_m_s: float
    nrmse: float


@dataclass(frozen=True)
class AgreementSummary:
    """Counts over the map (cells): where engine and reference agree on lift-off, and how
    the linear-regime cells (no lift-off on either side) fare against the tolerance.

    Attributes:
      cells, engine_lift_off, reference_predicts_lift_off, lift_off_agree, engine_only,
      reference_only, linear_regime, linear_regime_above_tolerance, diverged: counts.
      worst_linear_cell: the linear-regime cell of largest NRMSE (None if there is none).
      max_integration_nrmse: the largest integration share of any cell [-] (None if none).
      max_integration_fraction: the largest integration share over its cell's NRMSE,
        over the cells above the tolerance [-] (None if no cell is above it).
    """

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


def _cell(amap: AgreementMap, idx: tuple) -> Cell:
    return Cell(amap.vehicles[idx[0]], float(amap.lengths_m[idx[1]]), float(amap.depths_m[idx[2]]),
                float(amap.speeds_m_s[idx[3]]), float(amap.nrmse[idx]))


def agreement_summary(amap: AgreementMap) -> AgreementSummary:
    """The counts of :class:`AgreementSummary` over ``amap``."""
    linear = ~amap.lift_off & ~amap.reference_lift_off & np.isfinite(amap.nrmse)
    worst = None
    if linear.any():
        worst = _cell(amap, np.unravel_index(np.nanargmax(np.where(linear, amap.nrmse, np.nan)), amap.nrmse.shape))
    finite = np.isfinite(amap.integration_nrmse)
    above = finite & np.isfinite(amap.nrmse) & (amap.nrmse > amap.tolerance)
    return AgreementSummary(
        cells=int(amap.nrmse.size), engine_lift_off=int(amap.lift_off.sum()),
        reference_predicts_lift_off=int(amap.reference_lift_off.sum()),
        lift_off_agree=int((amap.lift_off == amap.reference_lift_off).sum()),
        engine_only=int((amap.lift_off & ~amap.reference_lift_off).sum()),
        reference_only=int((~amap.lift_off & amap.reference_lift_off).sum()),
        linear_regime=int(linear.sum()),
        linear_regime_above_tolerance=int((linear & (amap.nrmse > amap.tolerance)).sum()),
        diverged=int((amap.verdict == "diverged").sum()), worst_linear_cell=worst,
        max_integration_nrmse=float(np.nanmax(amap.integration_nrmse)) if finite.any() else None,
        max_integration_fraction=float(np.max(amap.integration_nrmse[above] / amap.nrmse[above]))
        if above.any() else None)


def agreement_map(config: Config, *, progress=no_progress, log: RunLog | None = None) -> AgreementMap:
    """Every pothole cell of config (map_lengths x map_depths x map_speeds) for every car
    of config.vehicles, through :func:`qc_mujoco.runner.run` at the scenario's defaults."""
    log = RunLog() if log is None else log
    shape = (len(config.vehicles), len(config.map_lengths), len(config.map_depths), len(config.map_speeds))
    nrmse, integration = np.full(shape, np.nan), np.full(shape, np.nan)
    worst = np.full(shape, "", dtype=object)
    verdict = np.full(shape, "diverged", dtype=object)
    lift, ref_lift = np.zeros(shape, bool), np.zeros(shape, bool)
    fmin, ref_fmin = np.full(shape, np.nan), np.full(shape, np.nan)
    tolerance, timestep = float("nan"), float("nan")
    for iv, vehicle in enumerate(config.vehicles):
        for il, length in enumerate(config.map_lengths):
            for idp, depth in enumerate(config.map_depths):
                for isp, speed in enumerate(config.map_speeds):
                    sc = scenarios.make("pothole", speed=speed, depth=depth, length=length)
                    label = f"pothole {vehicle} v={speed:g} m/s depth={depth:g} m length={length:g} m"
                    tolerance, timestep = sc.tolerance, sc.timestep
                    try:
                        res = runner.run(vehicle, sc)
                    except DivergenceError:
                        log.add(label, None, "diverged")
                    else:
                        log.add(label, res.engine)
                        c = res.comparison
                        cell = (iv, il, idp, isp)
                        nrmse[cell] = max(c.channels[n].nrmse for n in DISPLACEMENTS)
                        if c.budget:
                            integration[cell] = max(c.budget[n].integration for n in DISPLACEMENTS)
                        worst[cell], verdict[cell] = c.worst_displacement, c.verdict
                        lift[cell], ref_lift[cell] = c.contact.lift_off, c.contact.reference_predicts_lift_off
                        fmin[cell], ref_fmin[cell] = c.contact.min_tyre_force_n, c.contact.reference_min_tyre_force_n
                    progress(f"pothole {vehicle} {speed:g} m/s {depth * 100:g} cm", _cell_work(sc))
    return AgreementMap(tuple(config.vehicles), np.asarray(config.map_lengths, float),
                        np.asarray(config.map_depths, float), np.asarray(config.map_speeds, float), nrmse,
                        integration, worst, verdict, lift, ref_lift, fmin, ref_fmin, tolerance,
                        runner.DEFAULT_INTEGRATOR, timestep)


def _cell_work(sc: scenarios.Scenario) -> int:
    return COST_TERRAIN_STEP * steps(sc.duration, sc.timestep)


def map_work(config: Config) -> int:
    """Progress units of :func:`agreement_map`."""
    return len(config.vehicles) * sum(_cell_work(scenarios.make("pothole", speed=s, depth=d, length=length))
                                      for length in config.map_lengths for d in config.map_depths
                                      for s in config.map_speeds)
