"""Table 2 and the numbers derived from it: the coil spring of eqs 1-3, the eq 4 damping as
printed and as Table 2 used it, the seat constants, and the vibration modes."""

from __future__ import annotations

import math
from dataclasses import dataclass

from linear_ref import PRESETS, QuarterCarParams, coil_spring_rate, modes, paper_eq4_damping, sprung_damping_from_table
from qc_mujoco.sim.model import VEHICLES

# Coil spring of eqs 1-3 (the paper's numbers): wire diameter and coil radius [m], active
# coils, shear modulus [Pa].
COIL = {"wire_diameter": 0.014, "coil_radius": 0.060, "n_coils": 5, "shear_modulus": 79.3e9}


@dataclass(frozen=True)
class CoilSpring:
    """The suspension spring from eqs 1-3, K = G d^4 / (64 n r^3).

    wire_diameter d, coil_radius r [m]; n_coils n; shear_modulus G [Pa]; k_eqs_1_3: the
    rate they give [N/m]; k_table2: Table 2's Ks (the ICE's) [N/m].
    """

    wire_diameter: float
    coil_radius: float
    n_coils: int
    shear_modulus: float
    k_eqs_1_3: float
    k_table2: float


@dataclass(frozen=True)
class Damping:
    """One car's suspension damping [N s/m]: eq4_printed, sqrt(Ks Ms) / sqrt(2) as the paper
    prints eq 4; sqrt_ks_ms_plus_mds, sqrt(Ks (Ms + Mds)), the reading that gives Table 2;
    table2, Table 2's Cs; zeta_table2 [-], Table 2's Cs as a damping ratio on Ms + Mds."""

    eq4_printed: float
    sqrt_ks_ms_plus_mds: float
    table2: float
    zeta_table2: float


@dataclass(frozen=True)
class SeatConstants:
    """k_seat_over_k_susp [-]: Kds / Ks; zeta_seat_on_body [-]: Cds as a damping ratio of the
    seat mass on its cushion, the body held still."""

    k_seat_over_k_susp: float
    zeta_seat_on_body: float


@dataclass(frozen=True)
class Mode:
    """One vibration mode of the linear model: label, freq_hz [Hz], damping_ratio [-]."""

    label: str
    freq_hz: float
    damping_ratio: float


@dataclass(frozen=True)
class DerivedConstants:
    """table2: vehicle -> its Table 2 parameters; coil: CoilSpring; damping: vehicle ->
    Damping; seat: SeatConstants (the ICE's; the seat is the same in both); modes: vehicle ->
    its Modes, in linear_ref.modes' order."""

    table2: dict
    coil: CoilSpring
    damping: dict
    seat: SeatConstants
    modes: dict

    def mode(self, vehicle: str, label: str) -> Mode:
        """The mode called ``label`` ("body", "wheel", "seat") of ``vehicle``."""
        return next(m for m in self.modes[vehicle] if m.label == label)


def _damping(p: QuarterCarParams) -> Damping:
    return Damping(
        eq4_printed=paper_eq4_damping(p.k_susp, p.m_body),
        sqrt_ks_ms_plus_mds=sprung_damping_from_table(p.k_susp, p.m_body, p.m_seat),
        table2=p.c_susp,
        # c = sqrt(k m) is zeta = 0.5 on m = Ms + Mds; the printed eq 4 is zeta = 0.35 on Ms.
        zeta_table2=p.c_susp / (2.0 * math.sqrt(p.k_susp * (p.m_body + p.m_seat))))


def derived_constants() -> DerivedConstants:
    """Table 2 and the numbers derived from it (see the module docstring)."""
    ice = PRESETS["ice"]
    found = {v: modes(PRESETS[v]) for v in VEHICLES}
    return DerivedConstants(
        table2={name: p for name, p in PRESETS.items()},
        coil=CoilSpring(**COIL, k_eqs_1_3=coil_spring_rate(**COIL), k_table2=ice.k_susp),
        damping={v: _damping(PRESETS[v]) for v in VEHICLES},
        seat=SeatConstants(k_seat_over_k_susp=ice.k_seat / ice.k_susp,
                           zeta_seat_on_body=ice.c_seat / (2.0 * math.sqrt(ice.k_seat * ice.m_seat))),
        modes={v: tuple(Mode(lab, float(f), float(z)) for lab, f, z in zip(m.labels, m.freqs_hz, m.damping_ratios))
               for v, m in found.items()},
    )
