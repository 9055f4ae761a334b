"""What ``qc-mujoco validate`` runs and the bounds it is graded against: :class:`Config`,
:data:`QUICK` (``--quick``) and :data:`FULL` (the default); ``QUICK.replace(...)`` makes others.
And what the parts share: the log of engine runs (for the no-warnings check), batches that survive
a diverging run, and cost units (one ~ a cheap integrator's step on the kinematic road, ~1 us of
a core), in which each part's ``*_work`` gives its progress."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from qc_mujoco.errors import DivergenceError
from qc_mujoco.pipeline import forked
from qc_mujoco.scenario import defaults
from qc_mujoco.scenario.scenarios import OPTION_UNITS
from qc_mujoco.sim import engine, model

INTEGRATORS = tuple(model.INTEGRATORS)


@dataclass(frozen=True)
class ContactCase:
    """One contact-convergence case (``name``: its key in the report and JSON): a scenario of
    scenarios.make with its options at ``timesteps`` [s], largest first."""

    name: str
    scenario: str
    options: tuple  # ((option, value), ...): hashable, in the order given
    timesteps: tuple

    @property
    def label(self) -> str:
        """The scenario and its options in words, with units."""
        words = [f"{k} {v:g} {OPTION_UNITS.get(k, '')}".rstrip() if isinstance(v, (int, float)) else f"{k} {v}"
                 for k, v in self.options]
        return f"{self.scenario}: {', '.join(words)}"


# The cases of issue 9: a pothole deep and long enough for the tyre to leave the road, a
# shallow sharp one at speed that stays on it, and a rough road at highway speed.
CONTACT_TIMESTEPS = (1e-3, 5e-4, 2.5e-4, 1e-4)  # s
LIFT_OFF_POTHOLE = ContactCase("lift_off_pothole", "pothole", (("speed", 5.0), ("depth", 0.1), ("length", 0.6)),
                               CONTACT_TIMESTEPS)
SHALLOW_POTHOLE = ContactCase("shallow_pothole", "pothole", (("speed", 10.0), ("depth", 0.01), ("length", 0.3)),
                              CONTACT_TIMESTEPS)
ISO_ROAD_C = ContactCase("iso_road_c", "iso_road", (("speed", 20.0), ("road_class", "C")),
                         (1e-3, 5e-4, 2.5e-4, 2e-4, 1e-4))


@dataclass(frozen=True)
class StopCase:
    """A pothole cell run on the preset with bump and rebound stops: clearances from static
    before each stop engages [m] and the stops' rate [N/m]."""

    speed_m_s: float
    depth_m: float
    length_m: float
    bump_clearance_m: float
    rebound_clearance_m: float
    k_stop_n_m: float

    @property
    def overrides(self) -> dict:
        return {"bump_clearance": self.bump_clearance_m, "rebound_clearance": self.rebound_clearance_m,
                "k_stop": self.k_stop_n_m}


# Stops that the deep pothole reaches: the presets' suspension travels -32..+29 mm (ICE) and
# -36..+30 mm (EV) over 0.1 m x 0.6 m at 5 m/s, so 20 mm clearances engage both stops on
# both cars (measured with linear_ref.simulate_contact(...).stop_contacts); at 2 m/s the
# wheel drops into the pothole and both stops engage three times each; at 10 m/s the wheel
# flies over the pothole and reaches neither. 2e5 N/m is ~4.5x the suspension spring, a
# stiff rubber stop.
STOP_CLEARANCE_M = 0.02
K_STOP_N_M = 2e5
STOPS_5_M_S = StopCase(5.0, 0.1, 0.6, STOP_CLEARANCE_M, STOP_CLEARANCE_M, K_STOP_N_M)
STOPS_2_M_S = StopCase(2.0, 0.1, 0.6, STOP_CLEARANCE_M, STOP_CLEARANCE_M, K_STOP_N_M)


@dataclass(frozen=True)
class Config:
    """What the matrix runs and its bounds (SI units; timesteps [s] largest first).
    mode_check_timesteps: the graded ones (errors fall along them, meet mode_tolerance at the
    last); fr_period_s: multisine period = Welch segment, fr_periods analysed after one
    discarded; contact_vehicles None: all of vehicles. contact_min_order: RK4's fourth order
    does not survive contact: the tyre force jumps inside a step (edges, lift-off, landing),
    an O(dt^2) local error at a fixed number of events, a global order ~2 (measured on the
    0.1 m potholes); 1.5 leaves 0.5 for a fit over four timesteps not all asymptotic. Only
    contact_graded_case is graded."""

    name: str
    convergence_timesteps: tuple
    map_speeds: tuple
    map_depths: tuple
    map_lengths: tuple
    fr_period_s: float
    fr_periods: int
    vehicles: tuple = model.VEHICLES
    convergence_scenarios: tuple = ("road_step", "chirp")
    # (scenario, s), else its own. Measured (full): the road step errs as over 3 s to 1e-12 (RK4's to 1e-4; all
    # errors and peaks by 0.2 s); the 5 s chirp within 5.5% of the 20 s one, orders within 0.007, at 1/4 the cost.
    convergence_durations: tuple = (("road_step", 1.0), ("chirp", 5.0))
    mode_timesteps: tuple = (2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5)
    mode_check_timesteps: tuple = (1e-3, 1e-4, 1e-5)
    fr_band_hz: tuple = (0.5, 20.0)
    fr_coherence_min: float = 0.95
    fr_rms_m: float = 0.005
    fr_integrator: str = defaults.KINEMATIC_INTEGRATOR
    fr_timestep: float = 1e-3
    map_stops: tuple = (STOPS_5_M_S,)
    contact_cases: tuple = (LIFT_OFF_POTHOLE, SHALLOW_POTHOLE, ISO_ROAD_C)
    contact_vehicles: tuple | None = None
    contact_levels: tuple = (0.02, 0.005, 0.001)  # NRMSE levels whose largest timestep is reported
    contact_min_order: float = 1.5
    contact_graded_case: str = LIFT_OFF_POTHOLE.name
    rk4_min_order: float = 3.5
    euler_order_range: tuple = (0.8, 1.2)
    mode_tolerance: float = 0.002
    bode_tolerance_db: float = 0.5
    static_drift_m: float = 1e-6
    tyre_deflection_rtol: float = 0.005

    def replace(self, **changes) -> "Config":
        return replace(self, **changes)

    @property
    def contact_cars(self) -> tuple:
        return self.vehicles if self.contact_vehicles is None else self.contact_vehicles


# The map's grids are sized to the time budgets (quick < 1 min, full < 5 min on 2 cores):
# quick the corners and middle of the range, full the range (0.5-10 m/s, depths 0.01-0.1 m,
# lengths 0.3-1.0 m) at its edges and inside.
QUICK = Config(
    name="quick",
    convergence_timesteps=tuple(2e-3 / 2**k for k in range(5)),  # 2 ms .. 0.125 ms
    map_speeds=(1.0, 2.0, 5.0, 10.0), map_depths=(0.01, 0.1), map_lengths=(0.3, 1.0),
    fr_period_s=10.0, fr_periods=2,  # 0.1 Hz lines
    # The two potholes (the ISO road at 0.1 ms is the costliest run of the matrix).
    contact_cases=(LIFT_OFF_POTHOLE, SHALLOW_POTHOLE),
)
FULL = Config(
    name="full",
    convergence_timesteps=tuple(2e-3 / 2**k for k in range(7)),  # 2 ms .. 31.25 us
    map_speeds=(0.5, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0),
    map_depths=(0.01, 0.03, 0.05, 0.1), map_lengths=(0.3, 0.6, 1.0),
    map_stops=(STOPS_2_M_S, STOPS_5_M_S),
    fr_period_s=20.0, fr_periods=4,  # 0.05 Hz lines
)


# Measured costs relative to one unit: a terrain step through the runner (RK4, contact,
# reference, kinematic twin) ~5 units; a linearisation (build + differences) ~3000.
COST_TERRAIN_STEP = 5
COST_LINEARISATION = 3000


def steps(duration: float, timestep: float) -> int:
    return int(round(duration / timestep))


@dataclass
class RunLog:
    """Runs made, and label -> {MuJoCo warning (or 'diverged'): count} of those that warned."""

    count: int = 0
    warned: dict = field(default_factory=dict)

    def add(self, label: str, warnings, diverged: bool = False) -> None:
        """Count one run with its ``warnings`` ({name: count} or its items)."""
        self.count += 1
        if found := {**dict(warnings), **({"diverged": 1} if diverged else {})}:
            self.warned[label] = found


@dataclass(frozen=True)
class Logged:
    """What one task returns: its ``value`` and its share of the RunLog, merged in task order."""

    value: object
    runs: int = 0
    warned: dict = field(default_factory=dict)


def run_batch(runs: list, labels: list, log: RunLog) -> list:
    """engine.run_isolated, each run logged under its label: None where one diverged; any
    other error is raised (a bug). One thread in a forked worker (forked.in_worker), else one per core;
    the results do not depend on it (sanity's determinism check)."""
    threads = 1 if forked.in_worker() else None
    results = [None if isinstance(res, DivergenceError) else res
               for res in engine.run_isolated(runs, nthread=threads)]
    for label, res in zip(labels, results):
        if isinstance(res, Exception):
            raise res
        log.add(label, {} if res is None else res.warnings, diverged=res is None)
    return results
