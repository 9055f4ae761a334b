"""Quarter-car parameters: one frozen dataclass in SI units, the paper's presets, derived constants,
and the linear reference's exceptions (one base for bad input, one for unknown names).

Kulkarni, Ranjha, Kapoor, "A quarter-car suspension model for dynamic evaluations of an in-wheel
electric vehicle", Proc IMechE Part D, 2017 (DOI 10.1177/0954407017727165). Table 2 gives every
value except the tyre damping (the paper has none) and the wheel radius (an assumption)."""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass

__all__ = ["GRAVITY", "FIELD_UNITS", "QuarterCarParams", "ICE", "EV", "PRESETS", "coil_spring_rate",
           "paper_eq4_damping", "sprung_damping_from_table", "ParameterError", "UnknownNameError"]

GRAVITY = 9.81  # [m/s^2] MuJoCo's default |gravity|, which the MJCF keeps, so both sides agree.

# field -> SI unit; also the order of the dataclass fields.
FIELD_UNITS = {
    "m_seat": "kg", "m_body": "kg", "m_wheel": "kg",
    "k_seat": "N/m", "k_susp": "N/m", "k_tyre": "N/m",
    "c_seat": "N s/m", "c_susp": "N s/m", "c_tyre": "N s/m",
    "wheel_radius": "m",
    "bump_clearance": "m", "rebound_clearance": "m", "k_stop": "N/m",
}
_NONNEGATIVE = frozenset({"c_seat", "c_susp", "c_tyre", "k_stop"})  # may be 0; the others > 0
_MAY_BE_INFINITE = frozenset({"bump_clearance", "rebound_clearance"})  # inf: no stop on that side


class ParameterError(ValueError):
    """A non-physical or malformed parameter, time grid or input; the message says which."""


class UnknownNameError(ParameterError, KeyError):
    """An unknown state, input, output, force or field name; the message lists the valid ones."""

    def __init__(self, kind: str, name, available):
        self.kind, self.name, self.available = kind, name, tuple(available)
        super().__init__(f"unknown {kind} {name!r}; available: {', '.join(self.available)}")

    def __str__(self) -> str:  # KeyError would quote the whole message
        return self.args[0]


def is_real_number(value) -> bool:
    """A real number and not a bool (bool is an int; numpy.bool_ is not Real)."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def _check_physical(name: str, value, unit: str = "") -> float:
    """``value`` as a float, or ParameterError naming it, the allowed range and the value."""
    nonnegative, may_be_infinite = name in _NONNEGATIVE, name in _MAY_BE_INFINITE
    if not (is_real_number(value) and not math.isnan(value) and (may_be_infinite or math.isfinite(value))
            and (value >= 0 if nonnegative else value > 0)):
        suffix = " (inf: no stop)" if may_be_infinite else ""
        raise ParameterError(f"{name} must be a {'' if may_be_infinite else 'finite '}number "
                             f"{'>= 0' if nonnegative else '> 0'}{f' {unit}' if unit else ''}{suffix}, "
                             f"got {repr(float(value)) if is_real_number(value) else repr(value)}")
    return float(value)


@dataclass(frozen=True)
class QuarterCarParams:
    """A 3-DOF quarter car: seat (driver + seat) on body (sprung mass) on wheel (unsprung mass),
    springs and dampers seat-body, body-wheel, wheel-road; SI units (FIELD_UNITS). The paper
    has no stops, so the presets have none; a finite clearance needs k_stop > 0."""

    m_seat: float  # masses > 0
    m_body: float
    m_wheel: float
    k_seat: float  # stiffnesses > 0
    k_susp: float
    k_tyre: float
    c_seat: float  # viscous dampings >= 0
    c_susp: float
    c_tyre: float = 0.0  # zero in the paper
    wheel_radius: float = 0.29  # loaded radius: MJCF geometry only, not the linear model
    # Suspension compression / extension from static before that stop engages (inf: no stop).
    bump_clearance: float = math.inf
    rebound_clearance: float = math.inf
    k_stop: float = 0.0  # both stops' rate: k_stop x (travel past the clearance), undamped

    def __post_init__(self):
        for name, unit in FIELD_UNITS.items():
            object.__setattr__(self, name, _check_physical(name, getattr(self, name), unit))
        if self.k_stop == 0 and self.has_stops:
            raise ParameterError(
                f"a finite bump_clearance or rebound_clearance needs k_stop > 0 N/m, got k_stop = 0 "
                f"(bump_clearance {self.bump_clearance!r}, rebound_clearance {self.rebound_clearance!r})")

    @property
    def has_stops(self) -> bool:
        return math.isfinite(self.bump_clearance) or math.isfinite(self.rebound_clearance)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        return tuple(f.name for f in dataclasses.fields(cls))

    def replace(self, **changes) -> "QuarterCarParams":
        """A copy with some fields changed (validated again); unknown names raise ParameterError."""
        if unknown := [name for name in changes if name not in FIELD_UNITS]:
            raise UnknownNameError("parameter", unknown[0], self.field_names())
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in self.field_names()}

    @property
    def total_mass(self) -> float:
        return self.m_seat + self.m_body + self.m_wheel

    @property
    def static_tyre_load(self) -> float:
        return self.total_mass * GRAVITY

    @property
    def static_deflections(self) -> dict[str, float]:
        """Static compressions [m] of "seat", "susp", "tyre": each carries the weight above it."""
        return {"seat": self.m_seat * GRAVITY / self.k_seat,
                "susp": (self.m_seat + self.m_body) * GRAVITY / self.k_susp,
                "tyre": self.total_mass * GRAVITY / self.k_tyre}


# Table 2. ASSUMED wheel radius (the paper gives none): the ICE car (Holden Barina Spark) runs
# 155/70 R14 tyres, about 0.29 m loaded.
ICE = QuarterCarParams(
    m_seat=90.0, m_body=110.0, m_wheel=40.0,
    k_seat=176_280.0, k_susp=44_070.0, k_tyre=125_000.0,
    c_seat=8372.0, c_susp=2969.0, c_tyre=0.0,
    wheel_radius=0.29,
)
# Table 2, EV: body 130 kg, unsprung 80 kg (40 kg in-wheel SRM + 25 kg 17-inch wheel and tyre
# + 15 kg brake), k_susp 44,071 N/m as printed. ASSUMED radius: e.g. 205/45 R17, ~0.31 m loaded.
EV = ICE.replace(m_body=130.0, m_wheel=80.0, k_susp=44_071.0, wheel_radius=0.31)

PRESETS = {"ice": ICE, "ev": EV}


def coil_spring_rate(wire_diameter, coil_radius, n_coils, shear_modulus) -> float:
    """Rate [N/m] of a helical coil spring, the paper's eqs 1-3, from wire diameter d [m],
    mean coil radius r [m], active coils n and shear modulus G [Pa]. Eq 1: load at shear stress
    tau, F = pi d^3 tau / (16 r); eq 2: deflection f = 64 n r^3 F / (d^4 G); eq 3: K = F / f =
    G d^4 / (64 n r^3). The paper's d = 14 mm, r = 60 mm, n = 5, G = 79.3 GPa give 44,074 N/m
    (Table 2: 44,070)."""
    d, r, n, g = (_check_physical(name, value) for name, value in (
        ("wire_diameter", wire_diameter), ("coil_radius", coil_radius), ("n_coils", n_coils),
        ("shear_modulus", shear_modulus)))
    tau = 1.0  # [Pa] any shear stress: it cancels in K = F / f
    force = math.pi * d**3 * tau / (16.0 * r)  # eq 1
    deflection = 64.0 * n * r**3 * force / (d**4 * g)  # eq 2
    return force / deflection  # eq 3


def paper_eq4_damping(k_susp, m_body) -> float:
    """Eq 4 as printed, sqrt(Ks Ms) / sqrt(2) [N s/m]: a MISPRINT, ~1557 N s/m for the ICE,
    where Table 2 (what the paper simulated) has 2969 = sqrt(Ks (Ms + Mds)); kept to document it."""
    return math.sqrt(_check_physical("k_susp", k_susp) * _check_physical("m_body", m_body)) / math.sqrt(2.0)


def sprung_damping_from_table(k_susp, m_body, m_seat) -> float:
    """sqrt(Ks (Ms + Mds)) [N s/m], the reading of eq 4 that gives Table 2's value: ICE
    sqrt(44,070 x 200) = 2968.8; the paper keeps 2969 for the EV, where this gives 3113.8."""
    return math.sqrt(_check_physical("k_susp", k_susp)
                     * (_check_physical("m_body", m_body) + _check_physical("m_seat", m_seat)))


def check_params(params) -> QuarterCarParams:
    """``params`` if it is a QuarterCarParams, else ParameterError naming the type."""
    if not isinstance(params, QuarterCarParams):
        raise ParameterError(f"params must be a QuarterCarParams, got {type(params).__name__}")
    return params
