"""Table 2 and the numbers derived from it: the coil spring of eqs 1-3, the eq 4 damping as
printed and as Table 2 used it, the seat constants, and the vibration modes."""

from __future__ import annotations

import math
from dataclasses import dataclass

from linear_ref import PRESETS, coil_spring_rate, modes, paper_eq4_damping, sprung_damping_from_table
from qc_mujoco.sim.model import VEHICLES

# The paper's coil spring: wire diameter and coil radius [m], active coils, shear modulus [Pa].
COIL = {"wire_diameter": 0.014, "coil_radius": 0.060, "n_coils": 5, "shear_modulus": 79.3e9}


@dataclass(frozen=True)
class CoilSpring:
    """K = G d^4 / (64 n r^3) (eqs 1-3) from COIL: k_eqs_1_3 [N/m], beside Table 2's Ks (ICE)."""

    wire_diameter: float
    coil_radius: float
    n_coils: int
    shear_modulus: float
    k_eqs_1_3: float
    k_table2: float


@dataclass(frozen=True)
class Damping:
    """One car's suspension damping [N s/m]: eq 4 as printed, sqrt(Ks Ms) / sqrt(2); the reading
    that gives Table 2, sqrt(Ks (Ms + Mds)); Table 2's Cs, and as a damping ratio on Ms + Mds."""

    eq4_printed: float
    sqrt_ks_ms_plus_mds: float
    table2: float
    zeta_table2: float


@dataclass(frozen=True)
class SeatConstants:
    """Kds / Ks, and Cds as a damping ratio of the seat mass on its cushion (body held still)."""

    k_seat_over_k_susp: float
    zeta_seat_on_body: float


@dataclass(frozen=True)
class Mode:
    """One vibration mode of the linear model: freq_hz [Hz], damping_ratio [-]."""

    label: str
    freq_hz: float
    damping_ratio: float


@dataclass(frozen=True)
class DerivedConstants:
    """table2, damping, modes: vehicle -> ...; seat: the ICE's (the seat is the same in both)."""

    table2: dict
    coil: CoilSpring
    damping: dict
    seat: SeatConstants
    modes: dict


def derived_constants() -> DerivedConstants:
    ice, found = PRESETS["ice"], {v: modes(PRESETS[v]) for v in VEHICLES}
    # c = sqrt(k m) is zeta = 0.5 on m = Ms + Mds; the printed eq 4 is zeta = 0.35 on Ms.
    damping = {v: Damping(eq4_printed=paper_eq4_damping(p.k_susp, p.m_body),
                          sqrt_ks_ms_plus_mds=sprung_damping_from_table(p.k_susp, p.m_body, p.m_seat),
                          table2=p.c_susp,
                          zeta_table2=p.c_susp / (2.0 * math.sqrt(p.k_susp * (p.m_body + p.m_seat))))
               for v in VEHICLES for p in [PRESETS[v]]}
    return DerivedConstants(
        table2=dict(PRESETS),
        coil=CoilSpring(**COIL, k_eqs_1_3=coil_spring_rate(**COIL), k_table2=ice.k_susp),
        damping=damping,
        seat=SeatConstants(k_seat_over_k_susp=ice.k_seat / ice.k_susp,
                           zeta_seat_on_body=ice.c_seat / (2.0 * math.sqrt(ice.k_seat * ice.m_seat))),
        modes={v: tuple(map(Mode, m.labels, map(float, m.freqs_hz), map(float, m.damping_ratios)))
               for v, m in found.items()},
    )
