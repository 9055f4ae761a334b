"""Springs too stiff for the integrator at the run's timestep, refused before anything is built
(``--set k_tyre=1e300`` took 20-30 s to end in "MuJoCo diverged").

For each spring and mass it pulls on, omega = sqrt(k / m) [rad/s] bounds the highest natural
frequency from below (the Rayleigh quotient of that mass alone); the integrator is stable on the
pair only while dt omega stays within its limit: RK4, 2.96 (2 sqrt(2) on the imaginary axis);
Euler, implicit, implicitfast, (dt omega)^2 < 4 + 2 dt c / m (c the damping on the mass);
discrete, none. Measured (EV, bisection on k_tyre): divergence from dt omega = 3.09 (kinematic)
and 2.93 (terrain) with RK4, 2.00-2.04 with the others. The stiffest pair, k_tyre on the 0.1 kg
tread: 1118 rad/s (RK4 to 2.65 ms, others 1.79 ms); kinematic, the ICE wheel: 56 rad/s (RK4 53 ms).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from linear_ref import QuarterCarParams
from qc_mujoco.errors import QcError
from qc_mujoco.sim.mjcf_params import TREAD_MASS

__all__ = ["RK4_LIMIT", "SpringMass", "pairs", "largest_timestep", "check_stiffness"]

RK4_LIMIT = 2.96  # the largest |dt lambda| in RK4's stability region (2.83 on the imaginary axis)
SEMI_IMPLICIT = ("Euler", "implicit", "implicitfast")  # dt omega < 2 sqrt(1 + dt c / (2 m))


@dataclass(frozen=True)
class SpringMass:
    """One spring and one mass it pulls on."""

    spring: str  # its parameter(s): 'k_tyre', 'k_susp + k_stop'
    k: float  # N/m
    mass: str  # 'm_seat', 'the tread'
    m: float  # kg
    c: float  # N s/m: every damper attached to the mass

    @property
    def omega(self) -> float:
        """sqrt(k / m) [rad/s], as sqrt(k) / sqrt(m): no overflow for k near the float maximum."""
        return math.sqrt(self.k) / math.sqrt(self.m)


def pairs(params: QuarterCarParams, *, kinematic: bool, tread_mass: float = TREAD_MASS) -> tuple[SpringMass, ...]:
    """The spring-mass pairs (the wheel less the tread on terrain), those of positive mass."""
    p = params
    wheel = p.m_wheel if kinematic else p.m_wheel - tread_mass
    c_wheel = p.c_susp + p.c_tyre
    out = [SpringMass("k_seat", p.k_seat, "m_seat", p.m_seat, p.c_seat),
           SpringMass("k_seat", p.k_seat, "m_body", p.m_body, p.c_seat + p.c_susp),
           SpringMass("k_susp", p.k_susp, "m_body", p.m_body, p.c_seat + p.c_susp),
           SpringMass("k_susp", p.k_susp, "m_wheel", wheel, c_wheel),
           SpringMass("k_tyre", p.k_tyre, "m_wheel", wheel, c_wheel)]
    if p.has_stops and p.k_stop > 0:
        out += [SpringMass("k_susp + k_stop", p.k_susp + p.k_stop, "m_body", p.m_body, p.c_seat + p.c_susp),
                SpringMass("k_susp + k_stop", p.k_susp + p.k_stop, "m_wheel", wheel, c_wheel)]
    if not kinematic:
        out.append(SpringMass("k_tyre", p.k_tyre, "the tread", tread_mass, p.c_tyre))
    return tuple(pair for pair in out if pair.m > 0 and math.isfinite(pair.k))


def largest_timestep(pair: SpringMass, integrator: str) -> float:
    """The largest timestep [s] at which ``integrator`` can be stable on ``pair`` (inf: discrete)."""
    w = pair.omega
    if integrator == "RK4":
        return RK4_LIMIT / w
    if integrator in SEMI_IMPLICIT:
        # (dt w)^2 < 4 + 2 dt c/m  <=>  dt < (c/m + sqrt((c/m)^2 + 4 w^2)) / w^2, written
        # without squaring w (no overflow): with r = (c/m) / w, dt < (r + sqrt(r^2 + 4)) / w.
        r = (pair.c / pair.m) / w
        return (r + math.sqrt(r * r + 4.0)) / w
    return math.inf


def check_stiffness(params: QuarterCarParams, *, integrator: str, timestep: float, kinematic: bool,
                    duration: float | None = None, tread_mass: float = TREAD_MASS) -> None:
    """QcError naming the spring, mass and the timestep needed where ``integrator`` is unstable."""
    from qc_mujoco.scenario.scenarios import MAX_STEPS

    found = [(largest_timestep(p, integrator), i, p)
             for i, p in enumerate(pairs(params, kinematic=kinematic, tread_mass=tread_mass))]
    worst_dt, _, worst = min(found, default=(math.inf, 0, None))
    if worst is None or timestep < worst_dt:
        return
    if duration is not None and worst_dt <= duration / MAX_STEPS:
        heavier = f" or a heavier {worst.mass}" if worst.mass.startswith("m_") else ""
        fix = (f", smaller than the testbed allows for {duration:g} s (at most {MAX_STEPS:.0e} steps): use a softer "
               f"{worst.spring}{heavier}")
    else:
        fix = " (--timestep)"
    raise QcError(
        f"{worst.spring} = {worst.k:g} N/m on {worst.mass} ({worst.m:g} kg) has a natural period of "
        f"{2.0 * math.pi / worst.omega:.3g} s (2 pi sqrt(m/k)): {integrator} cannot be stable at timestep "
        f"{timestep:g} s (timestep x omega = {timestep * worst.omega:.3g}); it needs a timestep below "
        f"{worst_dt:.3g} s{fix}")
