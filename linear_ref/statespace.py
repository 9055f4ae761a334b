"""Continuous-time state-space models of the quarter car: x' = A x + B u, y = C x + D u.

The paper's eqs 5, 7, 9 with the misprints fixed; displacements from static equilibrium,
upward positive (gravity drops out); the tyre damper c_tyre (zero in the paper) acts between
wheel and road:

    m_seat  zs'' = -k_seat (zs - zb) - c_seat (vs - vb)                              + F_seat
    m_body  zb'' =  k_seat (zs - zb) + c_seat (vs - vb) - k_susp (zb - zw) - c_susp (vb - vw) + F_body
    m_wheel zw'' =  k_susp (zb - zw) + c_susp (vb - vw) - k_tyre (zw - r) - c_tyre (vw - r') + F_wheel

and what follows from them: transfer matrices, frequency responses, step final values and the modes."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from linear_ref.params import ParameterError, QuarterCarParams, UnknownNameError, check_params

__all__ = ["STATE_NAMES", "INPUT_NAMES", "OUTPUT_NAMES", "PAPER_STATE_NAMES", "PAPER_INPUT_NAMES",
           "PAPER_OUTPUT_NAMES", "StateSpace", "state_space", "paper_state_space", "DOF_NAMES",
           "FrequencyResponse", "Modes", "transfer_matrix", "frequency_response", "modes",
           "modes_from_eigenvalues", "final_values"]

# Displacements [m] from static equilibrium and velocities [m/s], upward positive.
STATE_NAMES = ("seat_disp", "body_disp", "wheel_disp", "seat_vel", "body_vel", "wheel_vel")
# Road displacement [m] and velocity [m/s]; forces [N] on that mass, upward positive.
INPUT_NAMES = ("road_disp", "road_vel", "seat_force", "body_force", "wheel_force")
# The states, accelerations [m/s^2], spring deflections [m] (seat - body, body - wheel,
# wheel - road: positive = extended) and the dynamic tyre force on the wheel [N], upward
# positive: k_tyre (road - wheel) + c_tyre (road_vel - wheel_vel).
OUTPUT_NAMES = STATE_NAMES + ("seat_acc", "body_acc", "wheel_acc", "seat_defl", "susp_defl", "tyre_defl",
                              "tyre_force")
# The paper's states (eqs 11-16): x1 = Xds', x2 = Xs - Xds, x3 = Xs', x4 = Xu - Xs, x5 = Xu', x6 = Xr - Xu.
PAPER_STATE_NAMES = ("seat_vel", "body_minus_seat", "body_vel", "wheel_minus_body", "wheel_vel",
                     "road_minus_wheel")
PAPER_INPUT_NAMES = ("road_vel", "seat_force", "body_force", "wheel_force")
# Without the road displacement as an input, absolute displacements are not outputs.
PAPER_OUTPUT_NAMES = OUTPUT_NAMES[3:]

_KINDS = ("state", "input", "output")
DOF_NAMES = ("seat", "body", "wheel")
_REAL_TOL = 1e-9  # |Im(lambda)| <= this * |lambda| counts as a real eigenvalue
# The DC solve leaves ~1e-14 of rounding where a gain is exactly 0 (velocities,
# accelerations, the deflections of a road step); real gains here are >= 1e-6 per unit.
_ZERO_GAIN = 1e-9


@dataclass(frozen=True)
class StateSpace:
    """x' = A x + B u, y = C x + D u with named states, inputs and outputs; arrays read-only.
    ``state_space``: A (6 x 6), B (6 x 5), C (13 x 6), D (13 x 5); units: see the name tuples."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]

    def __post_init__(self):
        for name in ("state_names", "input_names", "output_names"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        n, m, p = len(self.state_names), len(self.input_names), len(self.output_names)
        for name, shape in {"A": (n, n), "B": (n, m), "C": (p, n), "D": (p, m)}.items():
            array = np.array(getattr(self, name), dtype=float)
            array.setflags(write=False)
            object.__setattr__(self, name, array)
            if array.shape != shape:
                raise ParameterError(f"{name} must have shape {shape} to match the names, got {array.shape}")

    def index(self, name: str, kind: str | None = None) -> int:
        """Index of a state, input or output ``name``; kind ("state", "input", "output") says where
        to look, and is needed for a name at different indices in different kinds (the paper
        form's "body_vel": state 2, output 1). UnknownNameError lists the names available."""
        if kind is not None and kind not in _KINDS:
            raise UnknownNameError("name kind", kind, _KINDS)
        kinds = _KINDS if kind is None else (kind,)
        found = {k: getattr(self, f"{k}_names").index(name)
                 for k in kinds if name in getattr(self, f"{k}_names")}
        if not found:
            available = dict.fromkeys(n for k in kinds for n in getattr(self, f"{k}_names"))
            raise UnknownNameError(" or ".join(kinds), name, available)
        if len(set(found.values())) > 1:
            raise ParameterError(f"{name!r} is a {' and a '.join(found)} at different indices "
                                 f"{tuple(found.values())}; pass kind=")
        return next(iter(found.values()))


def _chain(seat: float, susp: float, tyre: float) -> np.ndarray:
    """The 3 x 3 matrix (seat, body, wheel) of three springs or dampers in series to the road."""
    return np.array([[seat, -seat, 0.0], [-seat, seat + susp, -susp], [0.0, -susp, susp + tyre]])


def state_space(params: QuarterCarParams) -> StateSpace:
    """The displacement/velocity model (STATE_NAMES, INPUT_NAMES, OUTPUT_NAMES). The road enters
    through road_disp (tyre spring) and road_vel (tyre damper); for a physical road road_vel is
    road_disp's derivative (``frequency_response`` and ``simulate`` see to that)."""
    p = check_params(params)
    minv = np.diag(1.0 / np.array([p.m_seat, p.m_body, p.m_wheel]))
    stiffness = _chain(p.k_seat, p.k_susp, p.k_tyre)
    damping = _chain(p.c_seat, p.c_susp, p.c_tyre)
    # Generalised forces from the inputs (3 x 5): tyre spring/damper from the road, the forces.
    forcing = np.hstack([np.zeros((3, 2)), np.eye(3)])
    forcing[2, :2] = p.k_tyre, p.c_tyre
    a = np.block([[np.zeros((3, 3)), np.eye(3)], [-minv @ stiffness, -minv @ damping]])
    b = np.vstack([np.zeros((3, 5)), minv @ forcing])
    c_defl = np.array([
        [1.0, -1.0, 0.0, 0.0, 0.0, 0.0],  # seat_defl = seat - body
        [0.0, 1.0, -1.0, 0.0, 0.0, 0.0],  # susp_defl = body - wheel
        [0.0, 0.0, 1.0, 0.0, 0.0, 0.0],   # tyre_defl = wheel - road
        [0.0, 0.0, -p.k_tyre, 0.0, 0.0, -p.c_tyre],  # tyre_force
    ])
    d_defl = np.zeros((4, 5))  # tyre_defl less the road, tyre_force from it
    d_defl[2, 0], d_defl[3, :2] = -1.0, (p.k_tyre, p.c_tyre)
    c = np.vstack([np.eye(6), a[3:], c_defl])
    d = np.vstack([np.zeros((6, 5)), b[3:], d_defl])
    return StateSpace(a, b, c, d, STATE_NAMES, INPUT_NAMES, OUTPUT_NAMES)


def paper_state_space(params: QuarterCarParams) -> StateSpace:
    """The paper's own state choice (eqs 11-18), corrected: PAPER_STATE_NAMES; the natural road
    input is then its velocity (x6' = Xr' - Xu'), so inputs PAPER_INPUT_NAMES, B (6 x 4); the
    outputs PAPER_OUTPUT_NAMES (C 10 x 6, D 10 x 4) are defined as in OUTPUT_NAMES. Its transfer
    functions equal ``state_space``'s with road_vel = s road_disp. Misprints corrected: eq 7
    writes Ms Xds'' for Ms Xs''; several A entries have wrong signs or masses (e.g. Cs/Mu in the
    sprung-mass row, which can only involve 1/Ms); B = [0 0 0 0 0 Kt/Mu]^T fits neither road
    input (the road velocity enters x6' with gain 1, the wheel row only through a tyre damper,
    c_tyre/Mu); eq 18 selects x1 (a velocity) as Xds and adds u."""
    p = check_params(params)
    ms, mb, mw = p.m_seat, p.m_body, p.m_wheel
    a = np.array([
        [-p.c_seat / ms, p.k_seat / ms, p.c_seat / ms, 0.0, 0.0, 0.0],
        [-1.0, 0.0, 1.0, 0.0, 0.0, 0.0],
        [p.c_seat / mb, -p.k_seat / mb, -(p.c_seat + p.c_susp) / mb, p.k_susp / mb, p.c_susp / mb, 0.0],
        [0.0, 0.0, -1.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, p.c_susp / mw, -p.k_susp / mw, -(p.c_susp + p.c_tyre) / mw, p.k_tyre / mw],
        [0.0, 0.0, 0.0, 0.0, -1.0, 0.0],
    ])
    b = np.zeros((6, 4))  # the forces into x1', x3', x5'; road_vel into x5' (tyre damper) and x6'
    b[0, 1], b[2, 2], b[4, 0], b[4, 3], b[5, 0] = 1.0 / ms, 1.0 / mb, p.c_tyre / mw, 1.0 / mw, 1.0
    c_rest = np.array([
        [0.0, -1.0, 0.0, 0.0, 0.0, 0.0],  # seat_defl = Xds - Xs = -x2
        [0.0, 0.0, 0.0, -1.0, 0.0, 0.0],  # susp_defl = Xs - Xu = -x4
        [0.0, 0.0, 0.0, 0.0, 0.0, -1.0],  # tyre_defl = Xu - Xr = -x6
        [0.0, 0.0, 0.0, 0.0, -p.c_tyre, p.k_tyre],  # tyre_force = Kt x6 + Ct (Xr' - x5)
    ])
    d_rest = np.zeros((4, 4))
    d_rest[3, 0] = p.c_tyre
    velocity_rows = [0, 2, 4]
    c = np.vstack([np.eye(6)[velocity_rows], a[velocity_rows], c_rest])
    d = np.vstack([np.zeros((3, 4)), b[velocity_rows], d_rest])
    return StateSpace(a, b, c, d, PAPER_STATE_NAMES, PAPER_INPUT_NAMES, PAPER_OUTPUT_NAMES)


@dataclass(frozen=True)
class FrequencyResponse:
    """Complex gains H (F x 13) of every output per unit ``input`` at freqs_hz (F,) [Hz], e.g.
    (m/s^2) per m of road for seat_acc."""

    freqs_hz: np.ndarray
    H: np.ndarray
    input: str
    output_names: tuple[str, ...] = OUTPUT_NAMES

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self.output_names:
            raise UnknownNameError("output", name, self.output_names)
        return self.H[:, self.output_names.index(name)]

    def magnitude_db(self, name: str) -> np.ndarray:
        """20 log10 |H| (F,) [dB]; -inf where the gain is exactly zero."""
        with np.errstate(divide="ignore"):
            return 20.0 * np.log10(np.abs(self[name]))

    def phase_deg(self, name: str) -> np.ndarray:
        """Phase (F,) [deg], unwrapped along the grid (which must be fine enough)."""
        return np.degrees(np.unwrap(np.angle(self[name])))


def transfer_matrix(ss: StateSpace, s) -> np.ndarray:
    """H(s) = C (s I - A)^-1 B + D at complex frequencies s (F,) [rad/s]: (F x p x m)."""
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    pencil = s[:, None, None] * np.eye(ss.A.shape[0]) - ss.A
    resolvent_b = np.linalg.solve(pencil, np.broadcast_to(ss.B, s.shape + ss.B.shape))
    return ss.C @ resolvent_b + ss.D


def frequency_response(params: QuarterCarParams, freqs_hz, *, input: str = "road_disp"  # noqa: A002
                       ) -> FrequencyResponse:
    """Steady-state gains of the 13 outputs at freqs_hz (F,) [Hz] >= 0 per unit ``input``:
    "road_disp" the physical road per m (road_vel = j omega road_disp too), "road_vel" that
    input alone per m/s, a force per N."""
    if input not in INPUT_NAMES:
        raise UnknownNameError("input", input, INPUT_NAMES)
    ss = state_space(params)
    freqs = np.atleast_1d(np.asarray(freqs_hz, dtype=float))
    if freqs.ndim != 1 or not np.all(np.isfinite(freqs)) or np.any(freqs < 0):
        raise ParameterError(f"freqs_hz must be a 1-D array of finite frequencies >= 0 Hz, got {freqs_hz!r}")
    s = 2j * np.pi * freqs
    h = transfer_matrix(ss, s)
    gains = h[:, :, INPUT_NAMES.index(input)]
    if input == "road_disp":
        gains = gains + s[:, None] * h[:, :, INPUT_NAMES.index("road_vel")]
    return FrequencyResponse(freqs_hz=freqs, H=gains, input=input)


def final_values(params: QuarterCarParams, *, input: str = "road_disp", amplitude: float = 1.0  # noqa: A002
                 ) -> dict[str, float]:
    """Output -> the value it settles to after a step of ``amplitude`` on ``input``: the DC gain
    x amplitude, exactly 0.0 where the gain is zero (below _ZERO_GAIN)."""
    dc = frequency_response(params, [0.0], input=input)
    return {out: 0.0 if abs(g) < _ZERO_GAIN else float(g) * amplitude
            for out, g in zip(dc.output_names, dc.H[0].real)}


@dataclass(frozen=True)
class Modes:
    """k vibration modes (3 for the quarter car), sorted by natural frequency."""

    freqs_hz: np.ndarray  # (k,) omega_n / (2 pi) [Hz]
    damping_ratios: np.ndarray  # (k,) zeta; >= 1 for an overdamped (real-pair) mode
    damped_freqs_hz: np.ndarray  # (k,) |Im lambda| / (2 pi) [Hz]; 0 overdamped
    eigenvalues: np.ndarray  # (2k,) [1/s] each mode's pair adjacent (Im > 0, or the slower, first)
    shapes: np.ndarray  # (k x 3) complex seat, body, wheel displacements, largest 1; nan without vectors
    labels: tuple[str, ...]  # the mass that dominates each mode


def _pair_reals(index: list[int], lam: np.ndarray, dominant: np.ndarray | None) -> list[tuple[int, int]]:
    """Pair real eigenvalues (indices into lam) into overdamped modes; see modes_from_eigenvalues."""
    if len(index) % 2:
        raise ParameterError(f"an odd number ({len(index)}) of real eigenvalues cannot be paired into modes")
    by_speed = sorted(index, key=lambda i: abs(lam[i]))
    pairs, leftovers = [], by_speed
    if dominant is not None and len(index) > 2:
        leftovers = []
        for dof in dict.fromkeys(dominant[i] for i in by_speed):
            group = [i for i in by_speed if dominant[i] == dof]
            pairs += list(zip(group[0:-1:2], group[1::2]))
            leftovers += group[-1:] if len(group) % 2 else []
        leftovers.sort(key=lambda i: abs(lam[i]))
    pairs += list(zip(leftovers[0::2], leftovers[1::2]))
    return pairs


def _dominance(shapes: np.ndarray, spring_rates: np.ndarray | None) -> np.ndarray:
    """(k x 3) weights of seat, body, wheel in each shape: the strain energy k |deflection|^2
    of the spring each carries (seat - body, body - wheel, wheel - road), or without spring
    rates the cruder displacement magnitudes (body bounce moves the seat slightly more)."""
    if spring_rates is None:
        return np.abs(shapes)
    deflections = shapes - np.concatenate([shapes[:, 1:], np.zeros((shapes.shape[0], 1))], axis=1)
    energy = spring_rates * np.abs(deflections) ** 2
    return energy / energy.sum(axis=1, keepdims=True)


def _assign_labels(weight: np.ndarray) -> tuple[str, ...]:
    """One mass per mode when there are 3 modes (largest total weight), else each mode's largest."""
    if weight.shape[0] != len(DOF_NAMES):
        return tuple(DOF_NAMES[i] for i in np.argmax(weight, axis=1))
    best = max(itertools.permutations(range(len(DOF_NAMES))),
               key=lambda perm: sum(weight[mode, dof] for mode, dof in enumerate(perm)))
    return tuple(DOF_NAMES[dof] for dof in best)


def modes_from_eigenvalues(eigenvalues, eigenvectors=None, *, spring_rates=None) -> Modes:
    """Modes from eigenvalues (n,) [1/s] of a real continuous-time system (of a MuJoCo
    linearisation: log(eig(A_discrete)) / timestep), optional eigenvectors (n x n, columns as
    np.linalg.eig gives them, rows 0-2 the seat, body, wheel displacements) and spring_rates
    (k_seat, k_susp, k_tyre) [N/m] for the labels. A complex lambda with Im > 0 and its
    conjugate: omega_n = |lambda|, zeta = -Re / |lambda|. Reals (|Im| <= 1e-9 |lambda|) pair into
    overdamped modes, omega_n = sqrt(l1 l2), zeta = -(l1 + l2) / (2 omega_n): with more than two
    and eigenvectors, those dominated by the same mass first (slowest with next), the rest by
    |lambda|; the shape is the slower one's. Labels: the mass carried by the spring storing most
    strain energy (with spring_rates), else the largest displacement; three modes get the
    one-to-one assignment of largest total weight; without eigenvectors "mode1", "mode2", ...
    and nan shapes."""
    lam = np.asarray(eigenvalues, dtype=complex).ravel()
    d = len(DOF_NAMES)
    rates = None if spring_rates is None else np.asarray(spring_rates, dtype=float)
    if rates is not None and (rates.shape != (d,) or not np.all(np.isfinite(rates)) or np.any(rates <= 0)):
        raise ParameterError(f"spring_rates must be 3 finite stiffnesses > 0 N/m (k_seat, k_susp, k_tyre), "
                             f"got {spring_rates!r}")
    if eigenvectors is None:
        shapes_all, dominant = np.full((lam.size, d), np.nan + 0j), None
    else:
        if np.shape(eigenvectors) != (lam.size, lam.size) or lam.size < d:
            raise ParameterError(f"eigenvectors must have shape {(lam.size, lam.size)} with at least {d} "
                                 f"rows, got {np.shape(eigenvectors)}")
        top = np.asarray(eigenvectors, dtype=complex)[:d]
        shapes_all = (top / top[np.argmax(np.abs(top), axis=0), np.arange(lam.size)]).T  # largest 1
        dominant = np.argmax(_dominance(shapes_all, rates), axis=1)
    is_real = np.abs(lam.imag) <= _REAL_TOL * np.abs(lam)
    upper, lower = (np.flatnonzero(~is_real & (sign * lam.imag > 0)) for sign in (1.0, -1.0))
    if upper.size != lower.size:
        raise ParameterError(f"complex eigenvalues must come in conjugate pairs, got {upper.size} "
                             f"with Im > 0 and {lower.size} with Im < 0")
    rows = [(abs(lam[i]), -lam[i].real / abs(lam[i]), lam[i].imag, (lam[i], np.conj(lam[i])), shapes_all[i])
            for i in upper]  # (omega_n, zeta, damped omega, (lambda_a, lambda_b), shape)
    for i, j in _pair_reals(np.flatnonzero(is_real).tolist(), lam, dominant):  # i is the slower
        l1, l2 = lam[i].real, lam[j].real
        omega = np.sqrt(abs(l1 * l2))
        with np.errstate(divide="ignore", invalid="ignore"):
            zeta = -(l1 + l2) / (2.0 * omega)
        rows.append((omega, zeta, 0.0, (complex(l1), complex(l2)), shapes_all[i].real + 0j))
    rows.sort(key=lambda row: row[0])

    shapes = np.array([row[4] for row in rows]).reshape(len(rows), d)
    labels = (tuple(f"mode{k + 1}" for k in range(len(rows))) if eigenvectors is None
              else _assign_labels(_dominance(shapes, rates)))
    column = [np.array([row[k] for row in rows]) for k in range(3)]
    return Modes(freqs_hz=column[0] / (2.0 * np.pi), damping_ratios=column[1],
                 damped_freqs_hz=column[2] / (2.0 * np.pi), shapes=shapes, labels=labels,
                 eigenvalues=np.array([value for row in rows for value in row[3]]))


def modes(params: QuarterCarParams) -> Modes:
    """The three modes of the quarter car from eig(A), labelled by strain energy."""
    eigenvalues, eigenvectors = np.linalg.eig(state_space(params).A)
    return modes_from_eigenvalues(eigenvalues, eigenvectors,
                                  spring_rates=(params.k_seat, params.k_susp, params.k_tyre))
