"""Exact time responses of the linear quarter car to sampled road and force inputs: for inputs
that really are piecewise linear ("foh") or constant ("zoh") between the samples, the states at
the samples are exact to rounding (one matrix exponential, then a vectorised recurrence)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from linear_ref.blas import one_blas_thread
from linear_ref.discrete import HOLDS, discretise, forced_recurrence
from linear_ref.errors import ParameterError, UnknownNameError
from linear_ref.params import QuarterCarParams, check_params, is_real_number
from linear_ref.statespace import INPUT_NAMES, OUTPUT_NAMES, STATE_NAMES, state_space

__all__ = ["FORCE_NAMES", "STEP_INPUTS", "Response", "BatchResponse", "simulate", "simulate_batch",
           "step_response"]

# forces= keys -> input names; forces act upward on that mass [N].
FORCE_NAMES = {"seat": "seat_force", "body": "body_force", "wheel": "wheel_force"}
STEP_INPUTS = ("road_disp", "seat_force", "body_force", "wheel_force")
_ROAD_DISP, _ROAD_VEL = INPUT_NAMES.index("road_disp"), INPUT_NAMES.index("road_vel")
_UNIFORM_RTOL = 1e-9  # largest accepted relative deviation of a time step from the mean step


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
        """The output names (so that ``dict(response)`` maps outputs to columns)."""
        return self.output_names

    def as_dict(self) -> dict[str, np.ndarray]:
        """Output name -> column (N,)."""
        return {name: self.outputs[:, i] for i, name in enumerate(self.output_names)}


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
