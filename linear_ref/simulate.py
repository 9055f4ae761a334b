"""Exact time responses of the linear quarter car to sampled road and force inputs: for inputs
that really are piecewise linear ("foh") or constant ("zoh") between the samples, the states at
the samples are exact to rounding (one matrix exponential, then a blocked linear recurrence;
leading dimensions of A, B, phi, gamma and x0 are batch dimensions); and step-response metrics
(peak, overshoot, settling time) with their criterion spelled out."""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from linear_ref.blas import one_blas_thread
from linear_ref.params import ParameterError, QuarterCarParams, UnknownNameError, check_params, is_real_number
from linear_ref.statespace import INPUT_NAMES, OUTPUT_NAMES, STATE_NAMES, state_space

__all__ = ["HOLDS", "FORCE_NAMES", "STEP_INPUTS", "Response", "BatchResponse", "discretise",
           "forced_recurrence", "simulate", "simulate_batch", "step_response", "StepMetrics", "step_metrics",
           "step_metrics_table"]

HOLDS = ("foh", "zoh")

# forces= keys -> input names; forces act upward on that mass [N].
FORCE_NAMES = {"seat": "seat_force", "body": "body_force", "wheel": "wheel_force"}
STEP_INPUTS = ("road_disp", "seat_force", "body_force", "wheel_force")
_ROAD_DISP, _ROAD_VEL = INPUT_NAMES.index("road_disp"), INPUT_NAMES.index("road_vel")
_UNIFORM_RTOL = 1e-9  # largest accepted relative deviation of a time step from the mean step
_ZERO_FINAL = 1e-3  # |final| <= this * |peak| counts as a response that returns to zero
_DIRECT_STEPS = 16  # below this many steps the plain loop is as fast as blocking


@dataclass(frozen=True)
class Response:
    """t (N,) [s], states (N x 6), outputs (N x 13), inputs (N x 5), units as their names say.
    inputs: what the model sees at each sample ("foh": road_vel is the slope of the interval
    starting there; "zoh": 0)."""

    t: np.ndarray
    states: np.ndarray
    outputs: np.ndarray
    inputs: np.ndarray
    state_names: tuple[str, ...] = STATE_NAMES
    output_names: tuple[str, ...] = OUTPUT_NAMES
    input_names: tuple[str, ...] = INPUT_NAMES

    def __getitem__(self, name: str) -> np.ndarray:
        """The column (N,) of an output, else a state, else an input called ``name``."""
        for names, values in ((self.output_names, self.outputs), (self.state_names, self.states),
                              (self.input_names, self.inputs)):
            if name in names:
                return values[:, names.index(name)]
        raise UnknownNameError("output", name, dict.fromkeys(self.output_names + self.input_names))

    def __contains__(self, name: str) -> bool:
        return name in self.output_names or name in self.state_names or name in self.input_names

    def keys(self) -> tuple[str, ...]:
        """The output names (so that ``dict(response)`` maps outputs to columns (N,))."""
        return self.output_names


@dataclass(frozen=True)
class BatchResponse:
    """nbatch parameter sets, the same inputs: t (N,) [s], states (nbatch x N x 6), outputs
    (nbatch x N x p) of the p ``output_names`` asked for, inputs (N x 5), params (nbatch,)."""

    t: np.ndarray
    states: np.ndarray
    outputs: np.ndarray
    inputs: np.ndarray
    params: tuple[QuarterCarParams, ...]
    output_names: tuple[str, ...]
    state_names: tuple[str, ...] = STATE_NAMES
    input_names: tuple[str, ...] = INPUT_NAMES

    def __len__(self) -> int:
        return len(self.params)

    def __getitem__(self, name: str) -> np.ndarray:
        """(nbatch x N) of an output asked for, else of a state."""
        if name in self.output_names:
            return self.outputs[..., self.output_names.index(name)]
        if name in self.state_names:
            return self.states[..., self.state_names.index(name)]
        raise UnknownNameError("output", name, dict.fromkeys(self.output_names + self.state_names))


def _check_time_grid(t) -> tuple[np.ndarray, float]:
    """t as a float array (N,) and its step [s]; uniform, increasing, finite, N >= 2."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise ParameterError(f"t must be a 1-D time grid with at least 2 samples, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise ParameterError("t must be finite, got nan or inf")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0:
        raise ParameterError(f"t must be increasing, got t[0] = {t[0]} and t[-1] = {t[-1]}")
    deviation = np.max(np.abs(np.diff(t) - dt)) / dt
    if deviation > _UNIFORM_RTOL:
        raise ParameterError(f"t must be uniformly spaced (relative step deviation <= {_UNIFORM_RTOL:g}), "
                             f"got {deviation:.3g}")
    return t, float(dt)


def _check_samples(name: str, value, n: int) -> np.ndarray:
    """A scalar or (n,) finite signal as an (n,) float array."""
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        array = np.full(n, float(array))
    if array.shape != (n,):
        raise ParameterError(f"{name} must be a scalar or have shape ({n},) like t, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be finite, got nan or inf")
    return array


def _check_state(name: str, value, batch: tuple[int, ...] = ()) -> np.ndarray:
    n = len(STATE_NAMES)
    if value is None:
        return np.zeros(n)
    array = np.asarray(value, dtype=float)
    if array.shape not in ((n,), batch + (n,)):
        expected = f"({n},)" if not batch else f"({n},) or {batch + (n,)}"
        raise ParameterError(f"{name} must have shape {expected}, got shape {array.shape}")
    if not np.all(np.isfinite(array)):
        raise ParameterError(f"{name} must be finite, got nan or inf")
    return array


def _input_samples(t: np.ndarray, dt: float, road, forces, hold: str) -> np.ndarray:
    """The model inputs at the samples (N x 5); road_vel as the chosen hold defines it."""
    if hold not in HOLDS:
        raise UnknownNameError("hold", hold, HOLDS)
    n = t.size
    inputs = np.zeros((n, len(INPUT_NAMES)))
    if road is not None:
        inputs[:, _ROAD_DISP] = _check_samples("road", road, n)
        if hold == "foh":  # slope of the interval starting at each sample; the last repeats
            slopes = np.diff(inputs[:, _ROAD_DISP]) / dt
            inputs[:-1, _ROAD_VEL], inputs[-1, _ROAD_VEL] = slopes, slopes[-1]
    if forces is not None:
        if not isinstance(forces, Mapping):
            raise ParameterError(f"forces must be a mapping like {{'body': 100.0}}, "
                                 f"got {type(forces).__name__}")
        for key, value in forces.items():
            if key not in FORCE_NAMES:
                raise UnknownNameError("force", key, FORCE_NAMES)
            inputs[:, INPUT_NAMES.index(FORCE_NAMES[key])] = _check_samples(f"forces[{key!r}]", value, n)
    return inputs


@one_blas_thread
def discretise(a, b, dt: float, *, hold: str = "foh"):
    """(phi, gamma0, gamma1) of A (... x n x n), B (... x n x m) over a step dt [s] > 0:
    "foh" (u linear between samples): x[k+1] = phi x[k] + gamma0 u[k] + gamma1 (u[k+1] - u[k]);
    "zoh" (u held at u[k]): gamma1 None. One expm of [[A dt, B dt, 0], [0, 0, I], [0, 0, 0]],
    as scipy.signal.lsim builds it."""
    if hold not in HOLDS:
        raise UnknownNameError("hold", hold, HOLDS)
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    n, m = b.shape[-2:]
    batch = np.broadcast_shapes(a.shape[:-2], b.shape[:-2])
    size = n + (2 * m if hold == "foh" else m)
    aug = np.zeros(batch + (size, size))
    aug[..., :n, :n], aug[..., :n, n:n + m] = a * dt, b * dt
    if hold == "foh":
        aug[..., n:n + m, n + m:] = np.eye(m)
    import scipy.linalg  # here: unpickling a Response needs no SciPy (qc_mujoco's recording writer)

    expm = scipy.linalg.expm(aug)
    return expm[..., :n, :n], expm[..., :n, n:n + m], (expm[..., :n, n + m:] if hold == "foh" else None)


def _powers(a, count: int) -> np.ndarray:
    """a^0 .. a^(count - 1) (count x ... x n x n, read only) of a (... x n x n), doubling:
    p[f:2f-1] = p[1:f] a^(f-1). Cached by a's bytes and count (_cached_powers): the contact
    reference asks for the same powers of the same modes call after call (~0.2 ms of 5 ms)."""
    a = np.ascontiguousarray(a, dtype=float)
    if count * a.size > _POWERS_CACHE_NUMBERS:
        return _powers_of(a, count)
    return _cached_powers(a.tobytes(), a.shape, count)


_POWERS_CACHE_ENTRIES, _POWERS_CACHE_NUMBERS = 64, 20_000  # entries of <= 20,000 numbers (160 kB): <= 10 MB
_cached_powers = functools.lru_cache(maxsize=_POWERS_CACHE_ENTRIES)(
    lambda data, shape, count: _powers_of(np.frombuffer(data).reshape(shape), count))


def _powers_of(a: np.ndarray, count: int) -> np.ndarray:
    out = np.empty((count,) + a.shape)
    out[0], out[1:2] = np.eye(a.shape[-1]), a
    done = 2
    while done < count:
        take = min(done - 1, count - done)
        np.matmul(out[1:take + 1], out[done - 1], out=out[done:done + take])
        done += take
    out.flags.writeable = False
    return out


@one_blas_thread
def forced_recurrence(phi, gamma, u, x0) -> np.ndarray:
    """x (... x (K+1) x n): x[0] = x0 (... x n), x[k+1] = phi x[k] + gamma u[k]; phi (... x n x n),
    gamma (... x n x m), u (K x m) shared or (... x K x m); a batch member by member, each
    by the blocked recurrence (_blocked)."""
    phi, gamma = np.asarray(phi, dtype=float), np.asarray(gamma, dtype=float)
    u, x0 = np.asarray(u, dtype=float), np.asarray(x0, dtype=float)
    n, m = gamma.shape[-2:]
    nsteps = u.shape[-2]
    batch = np.broadcast_shapes(phi.shape[:-2], gamma.shape[:-2], u.shape[:-2], x0.shape[:-1])
    # Row-vector form x[k+1] = x[k] phi^T + u[k] gamma^T; contiguous, so matmul uses BLAS.
    phi_t = np.ascontiguousarray(np.broadcast_to(np.swapaxes(phi, -1, -2), batch + (n, n)))
    gamma_t = np.ascontiguousarray(np.broadcast_to(np.swapaxes(gamma, -1, -2), batch + (m, n)))
    if batch:  # member by member: the same products as one run, and no (K x batch x n) temporaries
        x = np.empty(batch + (nsteps + 1, n))
        u, x0 = np.broadcast_to(u, batch + (nsteps, m)), np.broadcast_to(x0, batch + (n,))
        for i in np.ndindex(batch):
            x[i] = forced_recurrence(phi_t[i].T, gamma_t[i].T, u[i], x0[i])
        return x
    return _blocked(phi_t, gamma_t, u, x0)


def _blocked(phi_t, gamma_t, u, x0) -> np.ndarray:
    """forced_recurrence in row form, x[k+1] = x[k] phi_t + u[k] gamma_t, from contiguous
    phi_t (n x n), gamma_t (m x n) or None (u (K x n) is the forcing itself), x0 (n,).
    Blocks of L ~ K^(1/3) steps: all blocks' zero-state responses at once, their starts by the
    same recurrence with phi^L (forced by each block's end: gamma None), then each filled in with
    phi^1 .. phi^L: ~3 K^(1/3) vectorised operations instead of K, equal to the plain loop to
    rounding (stable phi: bounded powers). No checks, no BLAS limit at the inner levels."""
    nsteps, n = u.shape[0], phi_t.shape[0]
    if nsteps <= _DIRECT_STEPS:
        x = np.empty((nsteps + 1, n))
        x[0] = x0
        for k in range(nsteps):
            x[k + 1] = x[k] @ phi_t + (u[k] if gamma_t is None else u[k] @ gamma_t)
        return x
    block = max(2, round(nsteps ** (1 / 3)))  # 18,000 steps: 1.1 ms; sqrt(K), strided: 3.0 ms (loaded)
    nblocks, full = -(-nsteps // block), nsteps // block
    # The forcing of step i of every block at steps[i], contiguous (L x nblocks x n): all blocks'
    # zero-state responses, x[b L + i + 1] from 0 at x[b L], step by step.
    steps = np.empty((block, nblocks, n))
    rest = nsteps - full * block  # steps in the last, incomplete block (zero forcing after them)
    if gamma_t is None:
        steps[:, :full] = u[:full * block].reshape(full, block, n).swapaxes(0, 1)
        steps[:rest, -1] = u[full * block:]
    else:
        np.matmul(u[:full * block].reshape(full, block, -1).swapaxes(0, 1), gamma_t, out=steps[:, :full])
        np.matmul(u[full * block:], gamma_t, out=steps[:rest, -1])
    steps[rest:, full:] = 0.0
    for i in range(1, block):
        steps[i] += steps[i - 1] @ phi_t
    # Block start states x[b L]: the same recurrence with phi^L, driven by each block's end.
    pow_t = _powers(phi_t, block + 1)  # (phi^T)^j, j = 0 .. L
    starts = _blocked(pow_t[block], None, steps[-1], x0)[:nblocks]  # x[b L], b < nblocks
    # Add the free response from each block's start, all steps in one product with the powers
    # side by side (n x L n): x[b L + i + 1] = zero-state + starts[b] phi^(i+1). The zero-state
    # part is copied in first, a state (n floats) as one item: adding the strided steps runs an
    # inner loop of n, ~2x slower. One product: BLAS may take another path for a 1-row slab.
    x = np.empty((nblocks * block + 1, n))
    x[0] = x0
    blocks = x[1:].reshape(nblocks, block, n)  # blocks[b, i] is x[b L + i + 1]
    _copy_rows(blocks, steps.swapaxes(0, 1))
    flat = blocks.reshape(nblocks, block * n)
    flat += starts @ pow_t[1:].transpose(1, 0, 2).reshape(n, block * n)
    return x[:nsteps + 1]


def _copy_rows(dst: np.ndarray, src: np.ndarray) -> None:
    """dst[...] = src (float arrays alike in shape, each's last axis contiguous), a row of the last
    axis copied as one item: numpy copies strided rows of a few floats with an inner loop of that
    few, ~2x slower."""
    row = np.dtype((np.void, src.shape[-1] * src.itemsize))
    dst.view(row)[..., 0] = src.view(row)[..., 0]


def _propagate(a, b, dt: float, inputs: np.ndarray, x0, hold: str) -> np.ndarray:
    """States (... x N x 6) for inputs (N x 5) held as ``hold`` says; A, B may be stacked."""
    phi, gamma0, gamma1 = discretise(a, b, dt, hold=hold)
    if hold == "zoh":
        return forced_recurrence(phi, gamma0, inputs[:-1], x0)
    # First-order hold for all inputs but road_vel, which is constant (the slope) on each interval.
    change = np.diff(inputs, axis=0)
    change[:, _ROAD_VEL] = 0.0
    gamma = np.concatenate([gamma0, gamma1], axis=-1)
    return forced_recurrence(phi, gamma, np.hstack([inputs[:-1], change]), x0)


@one_blas_thread
def simulate(params: QuarterCarParams, t, *, road=None, forces=None, initial_state=None,
             hold: str = "foh") -> Response:
    """Exact Response on a uniform grid t (N,) [s], N >= 2, to road displacement samples (N,)
    [m] (None: flat) and forces {"seat" | "body" | "wheel": scalar or (N,) [N]} upward on that
    mass, from initial_state (6,) [m, m/s] (default equilibrium). hold "foh": inputs linear
    between samples, the tyre damper seeing the slope (r[k+1] - r[k]) / dt; "zoh": inputs held
    at their left sample, road_vel = 0: a road that jumps between samples, as a MuJoCo mocap
    body does."""
    ss = state_space(check_params(params))
    t, dt = _check_time_grid(t)
    inputs = _input_samples(t, dt, road, forces, hold)
    states = _propagate(ss.A, ss.B, dt, inputs, _check_state("initial_state", initial_state), hold)
    return Response(t=t, states=states, outputs=states @ ss.C.T + inputs @ ss.D.T, inputs=inputs)


@one_blas_thread
def simulate_batch(params_list: Sequence[QuarterCarParams], t, *, road=None, forces=None,
                   initial_state=None, hold: str = "foh", outputs: Sequence[str] | None = None
                   ) -> BatchResponse:
    """``simulate`` vectorised over nbatch QuarterCarParams; initial_state (6,) or (nbatch x 6);
    outputs: the names to compute (default all 13; at 1000 x 10,001 samples each costs 80 MB)."""
    params_list = tuple(check_params(p) for p in params_list)
    if not params_list:
        raise ParameterError("params_list must hold at least one QuarterCarParams, got none")
    names = OUTPUT_NAMES if outputs is None else tuple(outputs)
    if unknown := [name for name in names if name not in OUTPUT_NAMES]:
        raise UnknownNameError("output", unknown[0], OUTPUT_NAMES)
    rows = [OUTPUT_NAMES.index(name) for name in names]
    models = [state_space(p) for p in params_list]
    a, b = np.stack([m.A for m in models]), np.stack([m.B for m in models])
    c_t = np.stack([m.C[rows].T for m in models])  # (nbatch x 6 x p)
    d_t = np.stack([m.D[rows].T for m in models])  # (nbatch x 5 x p)
    t, dt = _check_time_grid(t)
    inputs = _input_samples(t, dt, road, forces, hold)
    x0 = _check_state("initial_state", initial_state, (len(models),))
    states = np.ascontiguousarray(_propagate(a, b, dt, inputs, x0, hold))  # from time-major storage
    values = np.matmul(states, c_t)
    active = np.flatnonzero(np.any(inputs != 0, axis=0))  # inputs that are not all zero
    active_inputs = inputs[:, active]
    for i in range(len(models)):  # member by member: no second (nbatch x N x p) temporary
        values[i] += active_inputs @ d_t[i, active]
    return BatchResponse(t=t, states=states, outputs=values, inputs=inputs, params=params_list,
                         output_names=names)


@one_blas_thread
def step_response(params: QuarterCarParams, t, *, input: str = "road_disp",  # noqa: A002
                  amplitude: float = 1.0) -> Response:
    """Exact response from equilibrium to a step of ``input`` (a STEP_INPUTS name, [m] or [N])
    of height amplitude at t[0] on a uniform grid t (N,) [s]. A road step has r' = amplitude
    delta(t): with c_tyre > 0 the state jumps to x(0+) = B[:, road_vel] amplitude (the wheel
    velocity c_tyre amplitude / m_wheel), applied exactly; the first sample holds 0+."""
    if input not in STEP_INPUTS:
        raise UnknownNameError("step input", input, STEP_INPUTS)
    ss = state_space(check_params(params))
    t, dt = _check_time_grid(t)
    if not is_real_number(amplitude) or not math.isfinite(amplitude):
        raise ParameterError(f"amplitude must be a finite number, got {amplitude!r}")
    amplitude = float(amplitude)
    inputs = np.zeros((t.size, len(INPUT_NAMES)))
    inputs[:, INPUT_NAMES.index(input)] = amplitude
    x0 = ss.B[:, _ROAD_VEL] * amplitude if input == "road_disp" else np.zeros(len(STATE_NAMES))
    states = _propagate(ss.A, ss.B, dt, inputs, x0, "zoh")  # constant input: any hold is exact
    return Response(t=t, states=states, outputs=states @ ss.C.T + inputs @ ss.D.T, inputs=inputs)


@dataclass(frozen=True)
class StepMetrics:
    """Metrics of one step response y(t); values in y's unit, times [s]."""

    peak: float  # the value farthest from y[0], signed
    peak_time: float
    overshoot: float  # (peak - final) / final; nan for a zero final value
    # The last time |y - final| exceeds band * (|final|, or |peak| for a zero final: a velocity),
    # interpolated; 0 if y never leaves the band, nan if it is still outside at the end.
    settling_time: float
    final_value: float
    band: float
    criterion: str  # the rule in words, e.g. "within 2% of final value 1"


def step_metrics(t, y, *, band: float = 0.02, final_value: float | None = None) -> StepMetrics:
    """StepMetrics of y (N,) on increasing t (N,) [s]; band: a fraction in (0, 1) (0.02: 2%);
    final_value: e.g. the analytic DC gain, default y[-1]; |final| <= 1e-3 |peak| counts as zero."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    if t.ndim != 1 or t.size < 2 or y.shape != t.shape:
        raise ParameterError(f"t and y must be 1-D of the same length >= 2, "
                             f"got shapes {t.shape} and {y.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ParameterError("t and y must be finite, got nan or inf")
    if np.any(np.diff(t) <= 0):
        raise ParameterError("t must be strictly increasing")
    if not is_real_number(band) or not 0.0 < band < 1.0:
        raise ParameterError(f"band must be a fraction in (0, 1), e.g. 0.02 for 2%, got {band!r}")
    band = float(band)
    final = float(y[-1]) if final_value is None else float(final_value)
    if not math.isfinite(final):
        raise ParameterError(f"final_value must be finite, got {final_value!r}")
    i_peak = int(np.argmax(np.abs(y - y[0])))
    peak, peak_time = float(y[i_peak]), float(t[i_peak])
    if abs(final) <= _ZERO_FINAL * abs(peak):
        overshoot, tolerance = math.nan, band * abs(peak)
        criterion = f"within {band:.0%} of peak {peak:.4g} (final value {final:.4g})"
    else:
        overshoot, tolerance = (peak - final) / final, band * abs(final)
        criterion = f"within {band:.0%} of final value {final:.4g}"
    outside = np.flatnonzero(np.abs(y - final) > tolerance)
    if outside.size == 0:
        settling = 0.0
    elif outside[-1] == y.size - 1:
        settling = math.nan
        criterion = f"not settled {criterion} by t = {t[-1]:.4g}"
    else:  # where |y - final| falls to the tolerance after the last sample outside
        k = outside[-1]
        e0, e1 = abs(y[k] - final), abs(y[k + 1] - final)
        settling = float(t[k] + (t[k + 1] - t[k]) * (e0 - tolerance) / (e0 - e1))
    return StepMetrics(peak=peak, peak_time=peak_time, overshoot=overshoot, settling_time=settling,
                       final_value=final, band=band, criterion=criterion)


def step_metrics_table(response, names: Sequence[str], *, band: float = 0.02,
                       final_values: Mapping[str, float] | None = None) -> dict[str, StepMetrics]:
    """name -> step_metrics of that column of a Response; final_values: name -> final (else y[-1])."""
    return {name: step_metrics(response.t, response[name], band=band,
                               final_value=(final_values or {}).get(name)) for name in names}
