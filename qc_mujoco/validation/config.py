"""What ``qc-mujoco validate`` runs and the bounds it is graded against: :class:`Config`,
and its two shipped sizes, :data:`QUICK` (``--quick``) and :data:`FULL` (the default).

A caller may build its own (``QUICK.replace(vehicles=("ice",), ...)``) and pass it to
:func:`qc_mujoco.validation.run_matrix`, or to ``qc_mujoco.commands.validate.execute``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from qc_mujoco import model, runner

INTEGRATORS = tuple(model.INTEGRATORS)
VEHICLES = model.VEHICLES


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
      fr_band_hz, fr_coherence_min, fr_rms_m: band [Hz], coherence threshold [-], road RMS [m].
      fr_integrator, fr_timestep: engine settings of the frequency-response run [-, s].
      map_speeds, map_depths, map_lengths: pothole grid [m/s, m, m].
      rk4_min_order, euler_order_range, mode_tolerance [-], bode_tolerance_db [dB],
      static_drift_m [m], tyre_deflection_rtol [-]: the bounds of the checks.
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
        """A copy with ``changes`` (field -> value)."""
        return replace(self, **changes)


# --quick: a smaller matrix for a first look; the full one is the default.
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
