"""Springs too stiff for the integrator at the run's timestep: refused before anything is
built or simulated (``--set k_tyre=1e300`` took 20-30 s to end in "MuJoCo diverged").

The rule. For each spring of the engine's model and each mass it pulls on, the pair's
natural frequency omega = sqrt(k / m) [rad/s] (period 2 pi sqrt(m / k) [s]) is a lower bound
on the model's highest natural frequency: moving that mass alone, the Rayleigh quotient is
(the sum of its springs) / m >= k / m. An integrator at timestep dt is stable on a pair
only while dt x omega stays within its limit:

- RK4: its stability region R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24, |R| <= 1, reaches
  2 sqrt(2) = 2.83 on the imaginary axis (an undamped pair) and no point of it is further
  than 2.96 from 0 (computed on a grid). A damped pair's faster eigenvalue is at least
  omega in magnitude (the two multiply to k / m), so beyond dt omega = 2.96 no damping
  makes it stable: RK4_LIMIT.
- Euler, implicit, implicitfast: the springs are integrated semi-implicitly (the new
  velocity first, the position from it), stable while (dt omega)^2 < 4 + 2 dt c / m, where c
  is the damping on that mass taken implicitly (implicit, implicitfast; treated explicitly
  it only lowers the limit): dt omega < 2 sqrt(1 + dt c / (2 m)), 2 undamped.
- discrete: no limit (measured stable at dt omega = 1e8, where it fails the grade, quickly).

Measured with MuJoCo (EV; road_step for 0.5 s at 1 ms, k_tyre on m_wheel; pothole at 5 m/s
for 0.8 s at 0.25 ms, k_tyre on the 0.1 kg tread; bisection on k_tyre): the runs diverge
from dt omega = 3.09 (kinematic) and 2.93 (terrain) with RK4, 2.00-2.04 with Euler,
implicit and implicitfast, against the limits 2.96 and 2.0-2.02 here: a refused run could
only diverge (a weakly unstable one takes longer than 0.5 s to show it, whence 3.09).

The pairs (the engine's masses): k_seat on m_seat and on m_body; k_susp on m_body and on
the wheel; k_susp + k_stop (an engaged stop acts beside the suspension) on the same, with
stops; k_tyre on the wheel and, on terrain, on the tread (model.TREAD_MASS = 0.1 kg, taken
out of m_wheel), whose hop when airborne is the stiffest pair of the presets: 1118 rad/s,
178 Hz, period 5.6 ms; RK4 up to 2.65 ms and the others up to 1.79 ms (the terrain defaults
are 0.2-0.25 ms). On the kinematic road the presets' stiffest pair is k_tyre on the ICE's
40 kg wheel, 56 rad/s: RK4 up to 53 ms.

Where the timestep needed is below what the testbed allows (duration / scenarios.MAX_STEPS),
the message says so: no timestep can run it.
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
    """One spring and one mass it pulls on.

    Attributes:
      spring: the parameter(s) of the spring ('k_tyre', 'k_susp + k_stop').
      k: its stiffness [N/m].
      mass: what the mass is ('m_seat', 'the tread').
      m: the mass [kg].
      c: the damping on that mass [N s/m] (every damper attached to it).
    """

    spring: str
    k: float
    mass: str
    m: float
    c: float

    @property
    def omega(self) -> float:
        """sqrt(k / m) [rad/s] (as sqrt(k) / sqrt(m): no overflow for k near the float maximum)."""
        return math.sqrt(self.k) / math.sqrt(self.m)

    @property
    def period(self) -> float:
        """The natural period 2 pi sqrt(m / k) [s]."""
        return 2.0 * math.pi * math.sqrt(self.m) / math.sqrt(self.k)


def pairs(params: QuarterCarParams, *, kinematic: bool, tread_mass: float = TREAD_MASS) -> tuple[SpringMass, ...]:
    """The engine model's spring-mass pairs (see the module docstring). On terrain the wheel
    body is m_wheel less the tread; a pair whose mass is not positive is left out (the
    model refuses such an m_wheel with its own message)."""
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
    """The largest timestep [s] at which ``integrator`` can be stable on ``pair``; inf for
    an integrator without a limit (discrete)."""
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
    """QcError (one line) if ``integrator`` cannot be stable at ``timestep`` [s] on one of
    the model's spring-mass pairs: it names the spring and the mass, the pair's natural
    period and the timestep it needs; with ``duration`` [s], whether the testbed allows
    such a timestep at all (scenarios.MAX_STEPS)."""
    from qc_mujoco.scenario.scenarios import MAX_STEPS

    worst, worst_dt = None, math.inf
    for pair in pairs(params, kinematic=kinematic, tread_mass=tread_mass):
        dt = largest_timestep(pair, integrator)
        if dt < worst_dt:
            worst, worst_dt = pair, dt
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
        f"{worst.period:.3g} s (2 pi sqrt(m/k)): {integrator} cannot be stable at timestep {timestep:g} s "
        f"(timestep x omega = {timestep * worst.omega:.3g}); it needs a timestep below {worst_dt:.3g} s{fix}")
