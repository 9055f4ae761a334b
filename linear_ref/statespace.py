"""Continuous-time state-space models of the quarter car: x' = A x + B u, y = C x + D u.

The paper's eqs 5, 7, 9 with the misprints fixed; displacements from static equilibrium,
upward positive (gravity drops out); the tyre damper c_tyre (zero in the paper) acts between
wheel and road:

    m_seat  zs'' = -k_seat (zs - zb) - c_seat (vs - vb)                              + F_seat
    m_body  zb'' =  k_seat (zs - zb) + c_seat (vs - vb) - k_susp (zb - zw) - c_susp (vb - vw) + F_body
    m_wheel zw'' =  k_susp (zb - zw) + c_susp (vb - vw) - k_tyre (zw - r) - c_tyre (vw - r') + F_wheel"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from linear_ref.errors import ParameterError, UnknownNameError
from linear_ref.params import QuarterCarParams, check_params

__all__ = ["STATE_NAMES", "INPUT_NAMES", "OUTPUT_NAMES", "PAPER_STATE_NAMES", "PAPER_INPUT_NAMES",
           "PAPER_OUTPUT_NAMES", "StateSpace", "state_space", "paper_state_space"]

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
    d_defl = np.zeros((4, 5))
    d_defl[2, 0] = -1.0
    d_defl[3, :2] = (p.k_tyre, p.c_tyre)
    c = np.vstack([np.eye(6), a[3:], c_defl])
    d = np.vstack([np.zeros((6, 5)), b[3:], d_defl])
    return StateSpace(a, b, c, d, STATE_NAMES, INPUT_NAMES, OUTPUT_NAMES)


def paper_state_space(params: QuarterCarParams) -> StateSpace:
    """The paper's own state choice (eqs 11-18), corrected: PAPER_STATE_NAMES; the natural road
    input is then its velocity (x6' = Xr' - Xu'), so inputs PAPER_INPUT_NAMES, B (6 x 4); the
    outputs PAPER_OUTPUT_NAMES (C 10 x 6, D 10 x 4) are defined as in OUTPUT_NAMES. Its transfer
    functions equal ``state_space``'s with road_vel = s road_disp.

    Misprints corrected: eq 7 writes Ms Xds'' for Ms Xs''; several A entries have wrong signs
    or masses (e.g. Cs/Mu in the sprung-mass row, which can only involve 1/Ms);
    B = [0 0 0 0 0 Kt/Mu]^T fits neither road input (the road velocity enters x6' with gain 1,
    the wheel row only through a tyre damper, c_tyre/Mu); eq 18 selects x1 (a velocity) as
    Xds and adds u."""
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
