"""The validation matrix behind ``qc-mujoco validate``: numerics only, plain data out.

Five parts, each a function returning a frozen dataclass; :func:`run_matrix` runs them all
and grades them (:class:`Check`), :func:`to_dict` turns the result into JSON-ready data.

1. :func:`convergence`: kinematic road_step and chirp with every integrator at a ladder of
   timesteps; the error against the exact reference and the fitted order per integrator.
2. :func:`mode_table`: MuJoCo's own one-step linearisation (``mjd_transitionFD``) of the
   kinematic model at rest, as continuous-time modes, against ``linear_ref.modes``.
3. :func:`frequency_response`: transfer functions estimated from an engine run on a
   periodic multisine road (Welch cross-spectra), against the analytic ones.
4. :func:`agreement_map`: the pothole over speed x depth x length: NRMSE, and lift-off in
   the engine and in the reference's tyre force.
5. :func:`sanity`: static equilibrium, static tyre deflection, determinism.
No MuJoCo warning may appear in any of these runs (the sixth check).

Kinematic runs hold the road constant over each step and the reference does the same
(zero-order hold), so there the difference is integration error alone.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import mujoco
import numpy as np
from scipy import signal

import linear_ref
from linear_ref import GRAVITY, PRESETS
from qc_mujoco import compare, engine, model, runner, scenarios, terrain
from qc_mujoco.errors import DivergenceError, QcError
from qc_mujoco.report import to_jsonable

INTEGRATORS = tuple(model.INTEGRATORS)
VEHICLES = model.VEHICLES
DISPLACEMENTS = compare.DISPLACEMENTS
BODE_OUTPUTS = {"seat_disp": "m/m", "body_disp": "m/m", "wheel_disp": "m/m", "seat_acc": "(m/s^2)/m"}

# Round-off threshold of the order fit: relative errors at or below this are left out.
# Measured: RK4's error falls as dt^4 down to 7e-13 (road step, 62.5 us) and flattens at
# 2.5e-13 below 31 us, where the engine's and the reference's rounding meet; 1e-11 stays
# 40x above that floor.
ROUNDOFF_FLOOR = 1e-11
MIN_FIT_POINTS = 3  # fewer points above the floor than this: no order is fitted (nan)

FD_EPS = 1e-6  # state perturbation of the finite-difference linearisation [m, m/s]
# Relative mode errors below this count as converged: the finite differences resolve the
# eigenvalues to ~2e-7 at 0.01 ms (round-off 1e-16 / FD_EPS on entries of size dt lambda).
MODE_NOISE = 1e-6

STATIC_SECONDS = 1.0  # s on a flat road for the static-equilibrium check
SETTLE_STEPS = 8000  # 8 s at 1 ms: the tyre-deflection drop settles (see static_tyre_deflection)
SETTLE_DAMPING = 5000.0  # N s/m on each mass while settling; no effect on the statics


@dataclass(frozen=True)
class Config:
    """What the matrix runs and the bounds it is graded against (SI units).

    Attributes:
      name: 'quick' or 'full' (for the report).
      vehicles: which Table 2 cars.
      convergence_scenarios: kinematic scenarios run at every timestep.
      convergence_timesteps: the ladder [s], largest first.
      mode_timesteps: timesteps of the linearisations [s].
      mode_check_timesteps: the ones graded: errors must fall along them, and meet
        mode_tolerance at the last.
      fr_period_s, fr_periods: multisine period (= Welch segment) [s] and how many periods
        are analysed after one discarded for the transient.
      fr_band_hz, fr_coherence_min, fr_rms_m: band, coherence threshold, road RMS [m].
      fr_integrator, fr_timestep: engine settings of the frequency-response run.
      map_speeds, map_depths, map_lengths: pothole grid [m/s, m, m].
      rk4_min_order, euler_order_range, mode_tolerance, bode_tolerance_db,
      static_drift_m, tyre_deflection_rtol: the bounds of the checks.
    """

    name: str
    convergence_timesteps: tuple
    map_speeds: tuple
    map_depths: tuple
    map_lengths: tuple
    fr_period_s: float
    fr_periods: int
    vehicles: tuple = VEHICLES
    convergence_scenarios: tuple = ("road_step", "chirp")
    mode_timesteps: tuple = (2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5)
    mode_check_timesteps: tuple = (1e-3, 1e-4, 1e-5)
    fr_band_hz: tuple = (0.5, 20.0)
    fr_coherence_min: float = 0.95
    fr_rms_m: float = 0.005
    fr_integrator: str = runner.DEFAULT_INTEGRATOR
    fr_timestep: float = 1e-3
    rk4_min_order: float = 3.5
    euler_order_range: tuple = (0.8, 1.2)
    mode_tolerance: float = 0.002
    bode_tolerance_db: float = 0.5
    static_drift_m: float = 1e-6
    tyre_deflection_rtol: float = 0.005

    def replace(self, **changes) -> "Config":
        return replace(self, **changes)


# --quick: under 2 minutes on 2 cores (about 40 s measured); full: a few minutes.
QUICK = Config(
    name="quick",
    convergence_timesteps=tuple(2e-3 / 2**k for k in range(5)),  # 2 ms .. 0.125 ms
    map_speeds=(0.5, 1.0, 2.0, 5.0, 10.0), map_depths=(0.01, 0.03, 0.1), map_lengths=(0.3, 1.0),
    fr_period_s=10.0, fr_periods=2,  # 0.1 Hz lines
)
FULL = Config(
    name="full",
    convergence_timesteps=tuple(2e-3 / 2**k for k in range(7)),  # 2 ms .. 31.25 us
    map_speeds=(0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0),
    map_depths=(0.005, 0.01, 0.02, 0.03, 0.05, 0.075, 0.1), map_lengths=(0.3, 0.6, 1.2),
    fr_period_s=20.0, fr_periods=4,  # 0.05 Hz lines
)


def _noop(what: str, n: int = 1) -> None:
    pass


class _Runs:
    """Every engine run of the matrix, for the no-warnings check: label -> warnings."""

    def __init__(self):
        self.count = 0
        self.warned: dict = {}

    def add(self, label: str, result: engine.EngineResult | None, error: str | None = None) -> None:
        self.count += 1
        found = dict(result.warnings) if result is not None else {}
        if error:
            found["diverged"] = 1
        if found:
            self.warned[label] = found


def _steps(duration: float, timestep: float) -> int:
    return int(round(duration / timestep))


# Progress units: one unit ~ one step of a cheap integrator on the kinematic road (~1 us of
# a core). Measured costs relative to that: a terrain step through the runner (RK4,
# contact, reference, kinematic twin) ~5 units; a linearisation (build + differences) ~3000.
_COST_TERRAIN_STEP = 5
_COST_LINEARISATION = 3000


def _run_batch(runs: list, labels: list, log: _Runs) -> list:
    """engine.run_batch, but a run that diverges gives None instead of failing the batch."""
    try:
        results = engine.run_batch(runs)
    except DivergenceError:
        results = []
        for r in runs:
            try:
                results.append(engine.run_batch([r], nthread=1)[0])
            except DivergenceError:
                results.append(None)
    for label, res in zip(labels, results):
        log.add(label, res, None if res is not None else "diverged")
    return results


# --------------------------------------------------------------------------------------
# 1. Integrator convergence


@dataclass(frozen=True)
class OrderFit:
    """Least-squares line log10(error) = order log10(dt) + log10_constant over the points
    with error > floor (``used``); order nan when fewer than MIN_FIT_POINTS qualify."""

    order: float
    log10_constant: float
    used: np.ndarray  # (K,) bool
    floor: float


def fit_order(timesteps, errors, *, floor: float = ROUNDOFF_FLOOR) -> OrderFit:
    """Order of convergence from errors (K,) at timesteps (K,) [s] (see OrderFit)."""
    dt = np.asarray(timesteps, dtype=float)
    err = np.asarray(errors, dtype=float)
    if dt.shape != err.shape or dt.ndim != 1:
        raise ValueError(f"timesteps and errors must be 1-D of one length, got {dt.shape} and {err.shape}")
    used = np.isfinite(err) & (err > floor) & (dt > 0)
    if used.sum() < MIN_FIT_POINTS:
        return OrderFit(float("nan"), float("nan"), used, floor)
    order, constant = np.polyfit(np.log10(dt[used]), np.log10(err[used]), 1)
    return OrderFit(float(order), float(constant), used, floor)


def relative_error(channels: dict, reference: dict) -> float:
    """Largest |engine - reference| over the three displacements, each over its reference
    peak |value| (dimensionless)."""
    worst = 0.0
    for name in DISPLACEMENTS:
        ref = np.asarray(reference[name])
        worst = max(worst, float(np.max(np.abs(channels[name] - ref)) / np.max(np.abs(ref))))
    return worst


@dataclass(frozen=True)
class Convergence:
    """Errors and fitted orders.

    timesteps: (K,) [s]. errors[(integrator, vehicle, scenario)]: (K,) relative errors (see
    relative_error; nan where the run diverged). fits: same keys -> OrderFit.
    orders[integrator]: (lowest, highest) fitted order over that integrator's cases.
    """

    timesteps: np.ndarray
    errors: dict
    fits: dict
    orders: dict


def convergence(config: Config, *, progress=_noop, log: _Runs | None = None) -> Convergence:
    log = _Runs() if log is None else log
    dts = np.asarray(config.convergence_timesteps, dtype=float)
    errors = {(i, v, s): np.full(dts.size, np.nan)
              for i in INTEGRATORS for v in config.vehicles for s in config.convergence_scenarios}
    for vehicle in config.vehicles:
        params = PRESETS[vehicle]
        for name in config.convergence_scenarios:
            sc = scenarios.make(name)
            for k, dt in enumerate(dts):
                t = sc.time_grid(dt)
                inputs = sc.inputs(t, params.wheel_radius)
                runs = [engine.EngineRun(model.build(vehicle, params, kinematic=True, integrator=i, timestep=dt),
                                         inputs) for i in INTEGRATORS]
                results = _run_batch(runs, [f"convergence {vehicle} {name} {i} {dt:g} s" for i in INTEGRATORS], log)
                ref = linear_ref.simulate(params, t, road=inputs.road, hold=sc.hold)
                reference = {n: np.asarray(ref[n]) for n in DISPLACEMENTS}
                for i, res in zip(INTEGRATORS, results):
                    if res is not None:
                        errors[(i, vehicle, name)][k] = relative_error(res.channels, reference)
                del results, runs
                progress(f"convergence {vehicle} {name} {dt * 1e3:g} ms", len(INTEGRATORS) * _steps(sc.duration, dt))
    fits = {key: fit_order(dts, err) for key, err in errors.items()}
    orders = {}
    for i in INTEGRATORS:
        found = [fits[key].order for key in fits if key[0] == i]
        orders[i] = (float(np.min(found)), float(np.max(found))) if np.all(np.isfinite(found)) else (
            float("nan"), float("nan"))
    return Convergence(dts, errors, fits, orders)


def _convergence_work(config: Config) -> int:
    return sum(len(INTEGRATORS) * _steps(scenarios.make(s).duration, dt)
               for _ in config.vehicles for s in config.convergence_scenarios for dt in config.convergence_timesteps)


# --------------------------------------------------------------------------------------
# 2. Modes of MuJoCo's linearisation


def _at_rest(built: model.BuiltModel) -> mujoco.MjData:
    data = mujoco.MjData(built.model)
    data.qpos[:] = built.qpos_eq
    data.qvel[:] = 0.0
    mujoco.mj_forward(built.model, data)
    return data


def transition_fd(built: model.BuiltModel, *, eps: float = FD_EPS) -> np.ndarray:
    """MuJoCo's one-step transition matrix A (2nv x 2nv) at the static equilibrium, from
    ``mjd_transitionFD`` (centred differences). Raises mujoco.FatalError for RK4, which it
    does not support."""
    m = built.model
    if m.na:
        raise QcError(f"the linearisation expects a model without actuator activations, got na = {m.na}")
    a = np.zeros((2 * m.nv, 2 * m.nv))
    mujoco.mjd_transitionFD(m, _at_rest(built), eps, True, a, None, None, None)
    return a


def transition_by_steps(built: model.BuiltModel, *, eps: float = FD_EPS) -> np.ndarray:
    """The same matrix as :func:`transition_fd`, by centred differences of ``mj_step``
    itself (what mjd_transitionFD does, written out): works for every integrator, RK4
    included. Columns: perturbations of the tangent position (nv) then of the velocity (nv)."""
    m = built.model
    nv = m.nv
    data = _at_rest(built)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    saved = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, data, saved, spec)

    def step(dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        mujoco.mj_setState(m, data, saved, spec)
        qpos = data.qpos.copy()
        mujoco.mj_integratePos(m, qpos, dx[:nv], 1.0)
        data.qpos[:] = qpos
        data.qvel[:] += dx[nv:]
        mujoco.mj_step(m, data)
        return data.qpos.copy(), data.qvel.copy()

    a = np.zeros((2 * nv, 2 * nv))
    dq = np.zeros(nv)
    for col in range(2 * nv):
        dx = np.zeros(2 * nv)
        dx[col] = eps
        qp, vp = step(dx)
        qm, vm = step(-dx)
        mujoco.mj_differentiatePos(m, dq, 1.0, qm, qp)  # qp - qm in tangent space
        a[:nv, col] = dq / (2 * eps)
        a[nv:, col] = (vp - vm) / (2 * eps)
    return a


def vertical_block(built: model.BuiltModel, a: np.ndarray) -> np.ndarray:
    """The 6 x 6 block of a (2nv x 2nv) transition matrix on (seat, body, wheel)
    displacement then velocity: the carriage's x DOF (no stiffness) dropped."""
    dofs = [built.joint_dof(f"{m}_z") for m in model.MASSES]
    keep = dofs + [built.model.nv + d for d in dofs]
    return a[np.ix_(keep, keep)]


def modes_of_transition(a: np.ndarray, timestep: float, params) -> linear_ref.Modes:
    """Continuous-time modes of a 6 x 6 one-step transition matrix: log(eig) / timestep."""
    eigenvalues, eigenvectors = np.linalg.eig(a)
    return linear_ref.modes_from_eigenvalues(np.log(eigenvalues.astype(complex)) / timestep, eigenvectors,
                                             spring_rates=(params.k_seat, params.k_susp, params.k_tyre))


@dataclass(frozen=True)
class ModeRow:
    """One linearisation: a vehicle, an integrator, a timestep; per mode, in the
    reference's order (labels): frequencies [Hz], damping ratios, relative errors."""

    vehicle: str
    integrator: str
    timestep: float
    method: str  # 'mjd_transitionFD' or 'mj_step differences'
    labels: tuple
    freqs_hz: np.ndarray
    reference_freqs_hz: np.ndarray
    damping: np.ndarray
    reference_damping: np.ndarray

    @property
    def freq_rel_error(self) -> np.ndarray:
        return self.freqs_hz / self.reference_freqs_hz - 1.0

    @property
    def damping_rel_error(self) -> np.ndarray:
        return self.damping / self.reference_damping - 1.0


@dataclass(frozen=True)
class ModeTable:
    """rows: every (vehicle, integrator, timestep). excluded: integrator -> why
    mjd_transitionFD cannot linearise it (its rows then come from mj_step differences and
    are shown, not graded)."""

    rows: tuple
    excluded: dict
    reference: dict  # vehicle -> linear_ref.Modes


def linearised_modes(built: model.BuiltModel) -> tuple[linear_ref.Modes, str, str]:
    """Modes of MuJoCo's linearisation of ``built``, the method used (mjd_transitionFD, or
    differences of mj_step where it refuses the integrator) and, then, its refusal."""
    refusal = ""
    try:
        a, method = transition_fd(built), "mjd_transitionFD"
    except mujoco.FatalError as exc:
        a, method, refusal = transition_by_steps(built), "mj_step differences", str(exc).strip()
    return modes_of_transition(vertical_block(built, a), built.timestep, built.params), method, refusal


def mode_table(config: Config, *, progress=_noop) -> ModeTable:
    rows, excluded, reference = [], {}, {}
    for vehicle in config.vehicles:
        params = PRESETS[vehicle]
        ref = linear_ref.modes(params)
        reference[vehicle] = ref
        for integ in INTEGRATORS:
            for dt in config.mode_timesteps:
                built = model.build(vehicle, params, kinematic=True, integrator=integ, timestep=dt)
                found, method, refusal = linearised_modes(built)
                if refusal:
                    excluded[integ] = refusal
                order = _match(found.labels, ref.labels)
                rows.append(ModeRow(vehicle, integ, float(dt), method, ref.labels,
                                    found.freqs_hz[order], ref.freqs_hz, found.damping_ratios[order],
                                    ref.damping_ratios))
            progress(f"modes {vehicle} {integ}", _COST_LINEARISATION * len(config.mode_timesteps))
    return ModeTable(tuple(rows), excluded, reference)


def _match(labels: tuple, reference_labels: tuple) -> list[int]:
    """Indices putting ``labels`` in the order of ``reference_labels``; by frequency rank
    when the two label sets differ."""
    if sorted(labels) == sorted(reference_labels):
        return [labels.index(name) for name in reference_labels]
    return list(range(len(reference_labels)))


def _modes_work(config: Config) -> int:
    return len(config.vehicles) * len(INTEGRATORS) * _COST_LINEARISATION * len(config.mode_timesteps)


# --------------------------------------------------------------------------------------
# 3. Frequency response measured from the engine


def multisine(*, period_s: float, periods: int, timestep: float, band_hz: tuple, rms_m: float,
              seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A road with equal amplitude on every DFT line of the period inside band_hz, random
    phases, periodic in period_s; periods + 1 periods long (the first one for the transient).

    Returns t (N,) [s], road (N,) [m] scaled to rms_m, and the excited lines (L,) [Hz].
    """
    n_period = _steps(period_s, timestep)
    if abs(n_period * timestep - period_s) > 1e-9 * period_s:
        raise QcError(f"the multisine period {period_s} s must be a whole number of {timestep} s steps")
    freqs = np.arange(1, n_period // 2) / period_s
    lines = freqs[(freqs >= band_hz[0] - 1e-9) & (freqs <= band_hz[1] + 1e-9)]
    phases = np.random.default_rng(seed).uniform(0.0, 2.0 * np.pi, lines.size)
    t = np.arange(n_period * (periods + 1) + 1) * timestep
    road = np.zeros_like(t)
    for f, phi in zip(lines, phases):
        road += np.cos(2.0 * np.pi * f * t + phi)
    return t, road * (rms_m / np.std(road[:n_period])), lines


@dataclass(frozen=True)
class TransferEstimate:
    """H = Pxy / Pxx and the coherence, per output, on the Welch grid freqs_hz (F,) [Hz]."""

    freqs_hz: np.ndarray
    H: dict  # output -> (F,) complex
    coherence: dict  # output -> (F,)


def estimate_transfer(u: np.ndarray, outputs: dict, *, fs: float, nperseg: int, window: str = "boxcar",
                      noverlap: int = 0) -> TransferEstimate:
    """Welch estimate of the transfer functions from u (N,) to each output (N,).

    Defaults suit a periodic input whose period is nperseg samples: with a rectangular
    window and whole periods per segment there is no leakage, so the estimate is exact at
    the excited lines. Means are kept (detrend=False): the road has none.
    """
    kw = dict(fs=fs, window=window, nperseg=nperseg, noverlap=noverlap, detrend=False)
    freqs, pxx = signal.welch(u, **kw)
    h, coh = {}, {}
    for name, y in outputs.items():
        _, pxy = signal.csd(u, y, **kw)
        with np.errstate(divide="ignore", invalid="ignore"):
            h[name] = pxy / pxx
        with np.errstate(divide="ignore", invalid="ignore"):  # 0 / 0 on lines without excitation
            _, coh[name] = signal.coherence(u, y, **kw)
    return TransferEstimate(freqs, h, coh)


@dataclass(frozen=True)
class FrequencyCheck:
    """Engine against analytic transfer functions from road displacement.

    freqs_hz (F,) the Welch grid inside band; per vehicle and output: estimate (F,)
    complex, reference (F,) complex, coherence (F,), error_db (F,) = 20 log10 |est / ref|,
    nan where the coherence is below the threshold. max_error_db: the largest |error_db|.
    hold_db (F,): what the road's zero-order hold alone accounts for, 20 log10 sinc(f dt)
    (the engine sees the road held over each step; the analytic response sees it smooth).
    """

    freqs_hz: np.ndarray
    estimate: dict  # vehicle -> output -> (F,)
    reference: dict
    coherence: dict
    error_db: dict
    max_error_db: float
    max_error_at: tuple  # (vehicle, output, freq_hz)
    hold_db: np.ndarray
    band_hz: tuple
    coherence_min: float
    integrator: str
    timestep: float
    lines: int
    period_s: float
    periods: int


def frequency_response(config: Config, *, progress=_noop, log: _Runs | None = None) -> FrequencyCheck:
    log = _Runs() if log is None else log
    dt = config.fr_timestep
    t, road, lines = multisine(period_s=config.fr_period_s, periods=config.fr_periods, timestep=dt,
                               band_hz=config.fr_band_hz, rms_m=config.fr_rms_m)
    inputs = scenarios.Inputs(t=t, road=road, forces={}, x=np.full(t.size, np.nan))
    runs = [engine.EngineRun(model.build(v, kinematic=True, integrator=config.fr_integrator, timestep=dt), inputs)
            for v in config.vehicles]
    results = _run_batch(runs, [f"frequency response {v}" for v in config.vehicles], log)
    n_period = _steps(config.fr_period_s, dt)
    lo, hi = config.fr_band_hz
    est, ref, coh, err = {}, {}, {}, {}
    worst, worst_at = 0.0, ("", "", float("nan"))
    freqs = None
    for vehicle, res in zip(config.vehicles, results):
        if res is None:
            raise QcError(f"the frequency-response run of {vehicle} diverged at {dt:g} s")
        # Steady state only: the first period carries the transient; drop t_N so that
        # whole periods remain.
        seg = slice(n_period, n_period * (config.fr_periods + 1))
        tf = estimate_transfer(road[seg], {n: res.channels[n][seg] for n in BODE_OUTPUTS}, fs=1.0 / dt,
                               nperseg=n_period)
        band = (tf.freqs_hz >= lo - 1e-9) & (tf.freqs_hz <= hi + 1e-9)
        freqs = tf.freqs_hz[band]
        analytic = linear_ref.frequency_response(PRESETS[vehicle], freqs, input="road_disp")
        est[vehicle], ref[vehicle], coh[vehicle], err[vehicle] = {}, {}, {}, {}
        for name in BODE_OUTPUTS:
            h, c = tf.H[name][band], tf.coherence[name][band]
            e = 20.0 * np.log10(np.abs(h) / np.abs(analytic[name]))
            e = np.where(c > config.fr_coherence_min, e, np.nan)
            est[vehicle][name], ref[vehicle][name], coh[vehicle][name], err[vehicle][name] = h, analytic[name], c, e
            if np.any(np.isfinite(e)):
                k = int(np.nanargmax(np.abs(e)))
                if abs(e[k]) >= worst:
                    worst, worst_at = float(abs(e[k])), (vehicle, name, float(freqs[k]))
        progress(f"frequency response {vehicle}", _steps(t[-1], dt))
    coherent = any(np.any(np.isfinite(e)) for per in err.values() for e in per.values())
    return FrequencyCheck(freqs, est, ref, coh, err, worst if coherent else float("nan"), worst_at,
                          20.0 * np.log10(np.sinc(freqs * dt)), tuple(config.fr_band_hz), config.fr_coherence_min, config.fr_integrator, dt,
                          int(lines.size), config.fr_period_s, config.fr_periods)


def _frequency_work(config: Config) -> int:
    return len(config.vehicles) * _steps(config.fr_period_s * (config.fr_periods + 1), config.fr_timestep)


# --------------------------------------------------------------------------------------
# 4. Agreement map over the pothole


@dataclass(frozen=True)
class AgreementMap:
    """The pothole grid. Arrays are (vehicle x length x depth x speed), in the orders of
    vehicles, lengths_m, depths_m, speeds_m_s.

    nrmse: largest displacement NRMSE of the cell (nan if it diverged); integration_nrmse:
    the part of it a kinematic twin attributes to integration (runner's error budget; the
    rest is contact, the tread and the rolling-wheel input); verdict: 'pass',
    'fail', 'nonlinear' or 'diverged'; lift_off: the engine's tyre left the road;
    reference_lift_off: the reference's tyre force goes below minus the static load;
    min_tyre_force_n / reference_min_tyre_force_n: smallest contact force in the engine
    and static load plus smallest dynamic tyre force in the reference [N].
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


def agreement_map(config: Config, *, progress=_noop, log: _Runs | None = None) -> AgreementMap:
    log = _Runs() if log is None else log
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
                            integration[cell] = max(c.budget[n]["integration"] for n in DISPLACEMENTS)
                        worst[cell], verdict[cell] = c.worst_displacement, c.verdict
                        lift[cell], ref_lift[cell] = c.contact.lift_off, c.contact.reference_predicts_lift_off
                        fmin[cell], ref_fmin[cell] = c.contact.min_tyre_force_n, c.contact.reference_min_tyre_force_n
                    progress(f"pothole {vehicle} {speed:g} m/s {depth * 100:g} cm", _map_cell_work(sc))
    return AgreementMap(tuple(config.vehicles), np.asarray(config.map_lengths, float),
                        np.asarray(config.map_depths, float), np.asarray(config.map_speeds, float), nrmse,
                        integration, worst,
                        verdict, lift, ref_lift, fmin, ref_fmin, tolerance, runner.DEFAULT_INTEGRATOR, timestep)


def _map_cell_work(sc: scenarios.Scenario) -> int:
    return _COST_TERRAIN_STEP * _steps(sc.duration, sc.timestep)


def _map_work(config: Config) -> int:
    return len(config.vehicles) * sum(_map_cell_work(scenarios.make("pothole", speed=s, depth=d, length=length))
                                      for length in config.map_lengths for d in config.map_depths
                                      for s in config.map_speeds)


# --------------------------------------------------------------------------------------
# 5. Sanity checks


@dataclass(frozen=True)
class Sanity:
    """static_drift_m[(vehicle, road, integrator)]: largest displacement of any mass (and
    the tread) from equilibrium in STATIC_SECONDS on a flat road, road 'contact' or
    'kinematic' [m]. tyre_deflection[vehicle]: (measured hub sink, weight / k_tyre) [m].
    deterministic: repeated and threaded runs equal bit for bit; determinism_detail says
    what differed."""

    static_drift_m: dict
    tyre_deflection: dict
    deterministic: bool
    determinism_detail: str


def _static_drift(config: Config, log: _Runs) -> dict:
    t = np.arange(_steps(STATIC_SECONDS, 1e-3) + 1) * 1e-3
    flat = terrain.flat(-5.0, 5.0)
    keys, runs = [], []
    for vehicle in config.vehicles:
        for road in ("contact", "kinematic"):
            for integ in INTEGRATORS:
                built = model.build(vehicle, terrain=None if road == "kinematic" else flat,
                                    kinematic=road == "kinematic", integrator=integ, timestep=1e-3)
                keys.append((vehicle, road, integ))
                runs.append(engine.EngineRun(
                    built, scenarios.Inputs(t=t, road=np.zeros(t.size), forces={}, x=np.full(t.size, np.nan))))
    results = _run_batch(runs, [f"static {v} {r} {i}" for v, r, i in keys], log)
    drift = {}
    for key, res in zip(keys, results):
        if res is None:
            drift[key] = float("nan")
            continue
        moved = [np.abs(res.channels[f"{m}_disp"]).max() for m in model.MASSES]
        if key[1] == "contact":
            moved.append(np.abs(res.tread_disp).max())
        drift[key] = float(max(moved))
    return drift


def static_tyre_deflection(vehicle: str) -> tuple[float, float, float]:
    """Unload every spring (rest length = geometric length), drop the car onto a flat road
    and let it settle with extra damping on the masses: the hub sinks by weight / k_tyre
    if the contact adds no compliance of its own. Returns (sink, weight / k_tyre) [m] and
    the vertical force the road then carries [N]."""
    p = PRESETS[vehicle]
    spec = model.load_spec(vehicle)
    model.apply_params(spec, p)
    model.set_terrain(spec, terrain.flat(-5.0, 5.0))
    model.set_integrator(spec, runner.DEFAULT_INTEGRATOR, 1e-3)
    for name, (a, b) in {"seat_spring": ("seat_bottom", "body_top"), "suspension": ("body_bottom", "wheel_hub"),
                         "tyre": ("wheel_hub", "tread_patch")}.items():
        free = spec.site(a).pos[2] - spec.site(b).pos[2]
        spec.tendon(name).springlength = [free, free]
    m = spec.compile()
    for mass in model.MASSES:
        m.dof_damping[m.jnt_dofadr[m.joint(f"{mass}_z").id]] = SETTLE_DAMPING
    d = mujoco.MjData(m)
    for _ in range(SETTLE_STEPS):
        mujoco.mj_step(m, d)
    sink = -float(d.qpos[m.jnt_qposadr[m.joint("wheel_z").id]])
    force, road = np.zeros(6), 0.0
    for i in range(d.ncon):
        mujoco.mj_contactForce(m, d, i, force)
        road += abs(force[0] * d.contact[i].frame[2])  # normal force, its vertical share
    return sink, p.total_mass * GRAVITY / p.k_tyre, road


def _same(a: engine.EngineResult, b: engine.EngineResult) -> list[str]:
    return [n for n in a.channels if not np.array_equal(a.channels[n], b.channels[n])]


def _determinism(config: Config, log: _Runs) -> tuple[bool, str]:
    """The default pothole twice through the runner, and inside a threaded batch beside
    other runs: every channel equal bit for bit."""
    vehicle = config.vehicles[-1]
    sc = scenarios.make("pothole")
    first, second = runner.run(vehicle, sc), runner.run(vehicle, sc)
    log.add(f"determinism {vehicle} pothole (1)", first.engine)
    log.add(f"determinism {vehicle} pothole (2)", second.engine)
    diffs = [f"engine {n}" for n in _same(first.engine, second.engine)]
    diffs += [f"reference {n}" for n in first.reference.keys() if not np.array_equal(first.reference[n], second.reference[n])]
    # The same run inside a threaded batch, between two other runs.
    alone = runner.prepare(vehicle, sc)
    other = runner.prepare(vehicle, scenarios.make("pothole", speed=2.0 * sc.speed))
    batch = engine.run_batch([alone, other, alone], nthread=2)
    for j, res in enumerate(batch):
        log.add(f"determinism {vehicle} batch run {j}", res)
    diffs += [f"threaded batch {n}" for n in _same(first.engine, batch[0]) + _same(first.engine, batch[2])]
    if diffs:
        return False, "differ: " + ", ".join(diffs[:6])
    return True, f"{vehicle.upper()} pothole: two runner runs and two copies in a 2-thread batch, all channels identical"


def sanity(config: Config, *, progress=_noop, log: _Runs | None = None) -> Sanity:
    log = _Runs() if log is None else log
    drift = _static_drift(config, log)
    progress("static equilibrium", _sanity_parts(config)[0])
    deflection = {v: static_tyre_deflection(v)[:2] for v in config.vehicles}
    progress("static tyre deflection", _sanity_parts(config)[1])
    ok, detail = _determinism(config, log)
    progress("determinism", _sanity_parts(config)[2])
    return Sanity(drift, deflection, ok, detail)


def _sanity_parts(config: Config) -> tuple[int, int, int]:
    n = len(config.vehicles)
    pothole = scenarios.make("pothole")
    return (n * 2 * len(INTEGRATORS) * _steps(STATIC_SECONDS, 1e-3), n * _COST_TERRAIN_STEP * SETTLE_STEPS,
            4 * _COST_TERRAIN_STEP * _steps(pothole.duration, pothole.timestep))


# --------------------------------------------------------------------------------------
# Grading and the whole matrix


@dataclass(frozen=True)
class Check:
    name: str
    passed: bool
    detail: str


@dataclass(frozen=True)
class Validation:
    config: Config
    convergence: Convergence
    modes: ModeTable
    frequency: FrequencyCheck
    agreement: AgreementMap
    sanity: Sanity
    runs: int
    warned_runs: dict
    checks: tuple
    wall_time_s: float
    timings_s: dict = field(default_factory=dict)  # part -> seconds
    provenance: dict = field(default_factory=dict)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def failed(self) -> list[str]:
        return [c.name for c in self.checks if not c.passed]


def work(config: Config) -> int:
    """Total progress units of run_matrix (roughly proportional to time; see _COST_*)."""
    return (_convergence_work(config) + _modes_work(config) + _frequency_work(config) + _map_work(config)
            + sum(_sanity_parts(config)))


def run_matrix(config: Config = QUICK, *, progress=_noop) -> Validation:
    """Run the five parts and grade them. ``progress(what, n)`` is told of n more units
    done (see :func:`work`) after each piece."""
    start = time.perf_counter()
    log = _Runs()
    timings = {}

    def timed(name, fn, **kw):
        t0 = time.perf_counter()
        out = fn(config, progress=progress, **kw)
        timings[name] = time.perf_counter() - t0
        return out

    conv = timed("convergence", convergence, log=log)
    modes = timed("modes", mode_table)
    freq = timed("frequency_response", frequency_response, log=log)
    amap = timed("agreement_map", agreement_map, log=log)
    sane = timed("sanity", sanity, log=log)
    checks = grade(config, conv, modes, freq, sane, log)
    return Validation(config, conv, modes, freq, amap, sane, log.count, dict(log.warned), tuple(checks),
                      time.perf_counter() - start, timings, runner.provenance(config.vehicles[0]))


def grade(config: Config, conv: Convergence, modes: ModeTable, freq: FrequencyCheck, sane: Sanity,
          log: _Runs) -> list[Check]:
    """The checks whose failure makes ``qc-mujoco validate`` exit 1."""
    cases = f"{'/'.join(v.upper() for v in config.vehicles)} x {'/'.join(config.convergence_scenarios)}"
    checks = []
    lo, hi = conv.orders["RK4"]
    checks.append(Check(f"RK4 order of convergence >= {config.rk4_min_order:g}", bool(lo >= config.rk4_min_order),
                        f"fitted {lo:.2f} to {hi:.2f} over {cases}"))
    lo, hi = conv.orders["Euler"]
    a, b = config.euler_order_range
    checks.append(Check(f"Euler order of convergence in [{a:g}, {b:g}]", bool(a <= lo and hi <= b),
                        f"fitted {lo:.3f} to {hi:.3f} over {cases}"))
    checks += _grade_modes(config, modes)
    checks.append(_grade_bode(config, freq))
    worst = max(sane.static_drift_m, key=lambda k: np.nan_to_num(sane.static_drift_m[k], nan=np.inf))
    drift = float(np.nan_to_num(sane.static_drift_m[worst], nan=np.inf))  # a NaN (blown-up run) fails
    checks.append(Check(f"static equilibrium: no mass moves > {config.static_drift_m:g} m in {STATIC_SECONDS:g} s",
                        bool(drift <= config.static_drift_m),
                        f"largest {drift:.2g} m ({' '.join(worst)}), {len(sane.static_drift_m)} runs: "
                        f"{'/'.join(v.upper() for v in config.vehicles)} x contact/kinematic x 5 integrators"))
    errs = {v: s / w - 1.0 for v, (s, w) in sane.tyre_deflection.items()}
    checks.append(Check(f"static tyre deflection within {100 * config.tyre_deflection_rtol:g}% of weight / k_tyre",
                        bool(all(abs(e) <= config.tyre_deflection_rtol for e in errs.values())),
                        ", ".join(f"{v.upper()} {1e3 * sane.tyre_deflection[v][0]:.3f} mm vs "
                                  f"{1e3 * sane.tyre_deflection[v][1]:.3f} mm ({100 * e:+.3f}%)"
                                  for v, e in errs.items())))
    checks.append(Check("determinism: same run, same numbers, bit for bit", sane.deterministic,
                        sane.determinism_detail))
    warned = ", ".join(f"{k}: {v}" for k, v in list(log.warned.items())[:3])
    checks.append(Check("no MuJoCo warnings", not log.warned,
                        f"none in {log.count} runs" if not log.warned
                        else f"{len(log.warned)} of {log.count} runs warned, e.g. {warned}"))
    return checks


def _grade_modes(config: Config, modes: ModeTable) -> list[Check]:
    out = []
    checked = config.mode_check_timesteps
    for integ in INTEGRATORS:
        if integ in modes.excluded:
            continue
        worst_last, problems = 0.0, []
        for vehicle in config.vehicles:
            rows = {r.timestep: r for r in modes.rows if r.vehicle == vehicle and r.integrator == integ}
            missing = [dt for dt in checked if dt not in rows]
            if missing:
                problems.append(f"{vehicle.upper()}: no linearisation at {missing}")
                continue
            errs = np.array([np.abs(rows[dt].freq_rel_error) for dt in checked])  # (timesteps x modes)
            worst_last = max(worst_last, float(errs[-1].max()))
            if errs[-1].max() > config.mode_tolerance:
                problems.append(f"{vehicle.upper()} off by {100 * errs[-1].max():.3g}% at {checked[-1] * 1e3:g} ms")
            falling = np.all((errs[1:] < errs[:-1]) | (errs[1:] < MODE_NOISE), axis=0)
            for label, ok in zip(rows[checked[0]].labels, falling):
                if not ok:
                    problems.append(f"{vehicle.upper()} {label} mode does not converge")
        steps = ", ".join(f"{dt * 1e3:g}" for dt in checked)
        detail = (f"largest frequency error {100 * worst_last:.3g}% at {checked[-1] * 1e3:g} ms; errors fall "
                  f"along {steps} ms") if not problems else "; ".join(problems)
        out.append(Check(f"modes ({integ}) converge, within {100 * config.mode_tolerance:g}% at "
                         f"{checked[-1] * 1e3:g} ms", not problems, detail))
    return out


def _grade_bode(config: Config, freq: FrequencyCheck) -> Check:
    lo, hi = freq.band_hz
    name = (f"engine Bode magnitude within {config.bode_tolerance_db:g} dB "
            f"({lo:g}-{hi:g} Hz, coherence > {freq.coherence_min:g})")
    if not np.isfinite(freq.max_error_db):
        return Check(name, False, "no frequency with coherence above the threshold")
    v, out, f = freq.max_error_at
    return Check(name, bool(freq.max_error_db <= config.bode_tolerance_db),
                 f"largest {freq.max_error_db:.3g} dB ({v.upper()} {out} at {f:.2f} Hz), "
                 f"{freq.lines} lines, {freq.integrator} at {freq.timestep * 1e3:g} ms")


# --------------------------------------------------------------------------------------
# Plain data out


def _key(dt: float) -> str:
    return f"{dt:g}"


def convergence_dict(conv: Convergence, config: Config) -> dict:
    out = {}
    for integ in INTEGRATORS:
        cases = {f"{v}/{s}": {"order": conv.fits[(integ, v, s)].order,
                              "error": conv.errors[(integ, v, s)],
                              "fitted": conv.fits[(integ, v, s)].used}
                 for v in config.vehicles for s in config.convergence_scenarios}
        worst = np.nanmax(np.array([c["error"] for c in cases.values()]), axis=0)
        out[integ] = {"order": conv.orders[integ][0], "order_max": conv.orders[integ][1],
                      "timesteps_s": conv.timesteps, "error": worst, "cases": cases}
    return out


def modes_dict(modes: ModeTable) -> dict:
    out = {}
    for integ in INTEGRATORS:
        rows = [r for r in modes.rows if r.integrator == integ]
        entry = {"method": rows[0].method if rows else "", "graded": integ not in modes.excluded,
                 "by_timestep": {}}
        if integ in modes.excluded:
            entry["excluded_from_mjd_transitionFD"] = modes.excluded[integ]
        for r in rows:
            entry["by_timestep"].setdefault(_key(r.timestep), {})[r.vehicle] = {
                "labels": r.labels, "mujoco_freqs_hz": r.freqs_hz, "reference_freqs_hz": r.reference_freqs_hz,
                "freq_rel_error": r.freq_rel_error, "mujoco_damping_ratios": r.damping,
                "reference_damping_ratios": r.reference_damping, "damping_rel_error": r.damping_rel_error}
        out[integ] = entry
    return out


def frequency_dict(freq: FrequencyCheck) -> dict:
    per = {v: {n: float(np.nanmax(np.abs(e))) if np.any(np.isfinite(e)) else None for n, e in outs.items()}
           for v, outs in freq.error_db.items()}
    v, out, f = freq.max_error_at
    return {"max_error_db": freq.max_error_db, "at": {"vehicle": v, "output": out, "freq_hz": f},
            "zero_order_hold_db_at_band_edge": float(freq.hold_db[-1]),
            "band_hz": freq.band_hz, "coherence_threshold": freq.coherence_min,
            "min_coherence": min(float(np.min(c)) for outs in freq.coherence.values() for c in outs.values()),
            "max_error_db_by_output": per, "integrator": freq.integrator, "timestep_s": freq.timestep,
            "excitation": {"kind": "random-phase multisine on the kinematic road", "lines": freq.lines,
                           "period_s": freq.period_s, "periods_analysed": freq.periods,
                           "window": "rectangular, one period per segment"}}


def agreement_dict(amap: AgreementMap) -> dict:
    cells = []
    for iv, v in enumerate(amap.vehicles):
        for il, length in enumerate(amap.lengths_m):
            for idp, depth in enumerate(amap.depths_m):
                for isp, speed in enumerate(amap.speeds_m_s):
                    c = (iv, il, idp, isp)
                    cells.append({"vehicle": v, "length_m": length, "depth_m": depth, "speed_m_s": speed,
                                  "nrmse": amap.nrmse[c], "integration_nrmse": amap.integration_nrmse[c],
                                  "worst_channel": amap.worst_channel[c],
                                  "verdict": amap.verdict[c], "lift_off": amap.lift_off[c],
                                  "reference_predicts_lift_off": amap.reference_lift_off[c],
                                  "min_tyre_force_n": amap.min_tyre_force_n[c],
                                  "reference_min_tyre_force_n": amap.reference_min_tyre_force_n[c]})
    return {"speeds_m_s": amap.speeds_m_s, "depths_m": amap.depths_m, "lengths_m": amap.lengths_m,
            "vehicles": amap.vehicles, "tolerance_nrmse": amap.tolerance, "integrator": amap.integrator,
            "timestep_s": amap.timestep, "summary": agreement_summary(amap), "cells": cells}


def agreement_summary(amap: AgreementMap) -> dict:
    """Counts over the map: where engine and reference agree on lift-off, and how the
    linear-regime cells (no lift-off on either side) fare against the tolerance."""
    linear = ~amap.lift_off & ~amap.reference_lift_off & np.isfinite(amap.nrmse)
    worst = None
    if linear.any():
        idx = np.unravel_index(np.nanargmax(np.where(linear, amap.nrmse, np.nan)), amap.nrmse.shape)
        worst = {"vehicle": amap.vehicles[idx[0]], "length_m": amap.lengths_m[idx[1]],
                 "depth_m": amap.depths_m[idx[2]], "speed_m_s": amap.speeds_m_s[idx[3]], "nrmse": amap.nrmse[idx]}
    return {"cells": int(amap.nrmse.size), "engine_lift_off": int(amap.lift_off.sum()),
            "reference_predicts_lift_off": int(amap.reference_lift_off.sum()),
            "lift_off_agree": int((amap.lift_off == amap.reference_lift_off).sum()),
            "engine_only": int((amap.lift_off & ~amap.reference_lift_off).sum()),
            "reference_only": int((~amap.lift_off & amap.reference_lift_off).sum()),
            "linear_regime": int(linear.sum()),
            "linear_regime_above_tolerance": int((linear & (amap.nrmse > amap.tolerance)).sum()),
            "diverged": int((amap.verdict == "diverged").sum()), "worst_linear_cell": worst,
            "max_integration_nrmse": float(np.nanmax(amap.integration_nrmse))
            if np.any(np.isfinite(amap.integration_nrmse)) else None}


def to_dict(result: Validation) -> dict:
    """The whole validation as JSON-ready data (what ``--json`` prints)."""
    cfg = result.config
    return to_jsonable({
        "config": cfg.name,
        "passed": result.passed,
        "failed": result.failed,
        "checks": [{"name": c.name, "passed": c.passed, "detail": c.detail} for c in result.checks],
        "convergence": convergence_dict(result.convergence, cfg),
        "modes": modes_dict(result.modes),
        "frequency_response": frequency_dict(result.frequency),
        "agreement_map": agreement_dict(result.agreement),
        "sanity": {"static_drift_m": {" ".join(k): v for k, v in result.sanity.static_drift_m.items()},
                   "tyre_deflection_m": {v: {"measured": s, "expected": w, "rel_error": s / w - 1.0}
                                         for v, (s, w) in result.sanity.tyre_deflection.items()},
                   "deterministic": result.sanity.deterministic},
        "runs": result.runs,
        "warned_runs": result.warned_runs,
        "method": {
            "convergence_error": "largest |engine - reference| over seat, body and wheel displacement, each over "
                                 "its reference peak; kinematic road, zero-order hold on both sides",
            "order_fit": f"least-squares slope of log10(error) on log10(timestep) over the points with error > "
                         f"{ROUNDOFF_FLOOR:g} (round-off floor ~2.5e-13 measured); 'order' is the lowest over the "
                         f"cases, 'order_max' the highest",
            "modes": "mjd_transitionFD (centred, eps 1e-6) at the static equilibrium of the kinematic model, "
                     "carriage x rows/columns dropped, eigenvalues log(eig(A)) / timestep, matched to "
                     "linear_ref.modes by label; integrators it refuses are linearised by centred differences "
                     "of mj_step and not graded",
            "frequency_response": "H = Pxy / Pxx (scipy.signal.csd / welch), coherence by scipy.signal.coherence, "
                                  "one multisine period per segment, first period discarded",
        },
        "timing_s": {"total": result.wall_time_s, **result.timings_s},
        "provenance": result.provenance,
    })
