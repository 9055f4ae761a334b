"""The paper's analysis, ICE against EV, in the exact references and in MuJoCo.

Kulkarni, Ranjha, Kapoor, Proc IMechE Part D, 2017 (DOI 10.1177/0954407017727165); see the
project's paper notes for the clean form of its model, Table 2 and its claims.

``analyse(config)`` runs every part and returns a :class:`PaperAnalysis` of typed results;
``write_report(analysis, out_dir)`` lays it out as a report folder. Modules, one part each:
  config      PaperConfig, FULL, QUICK
  constants   Table 2, the coil spring (eqs 1-3), the eq 4 damping misprint, the modes
  steps       road step and a step force on each mass, MuJoCo and reference (Figs 5-10)
  claims      every settling-time claim against a documented set of criteria
  bands       the paper's ride-comfort bands
  bode        the frequency response of Figure 11 and the paper's Bode claims
  sines       MuJoCo's own Bode points from kinematic sine runs
  roads       ISO 2631-1 comfort, road holding, working space on ISO 8608 roads (MuJoCo graded
              against the exact contact reference; the linear model beside them)
  workers     worker processes that end with their parent
  sweep       the same metrics over the unsprung mass (the paper's question)
  conclusion  "EV slightly harsher but within the comfortable range", with numbers
  analysis    analyse: all of the above
  progress    the progress callback the long parts report to
  (numbers    moved to qc_mujoco.fileio.formatting: the one number formatter of every report)
  text, sections, plots, report   the terminal summary, the report's prose, figures, folder
"""

from qc_mujoco.fileio.jsonable import to_json
from qc_mujoco.analyses.paper.analysis import PaperAnalysis, WallTimes, analyse
from qc_mujoco.analyses.paper.bands import COMFORT_BAND_HZ, PAPER_BANDS_HZ, paper_band
from qc_mujoco.analyses.paper.bode import (
    BODE_OUTPUT, BODE_OUTPUTS, MAGNITUDE_LIMIT_DB, SLIGHT_DB, SLIGHT_PHASE_DEG, BodeChecks, BodeClaims,
    BodeDifference, BodeLine, BodeVehicleCheck, VehicleBode, bode, bode_checks, bode_grid,
)
from qc_mujoco.analyses.paper.claims import (
    BANDS, CHANGE_ROUNDING_PCT, CLAIMS, PRIMARY_BAND, RELATIVE_TO, TIME_RESOLUTION_S, Claim, ClaimResult,
    Criterion, CriterionResult, candidate_criteria, change_of_ev, change_of_ice, change_tolerance_pct,
    check_claim, check_claims, evaluate, settling_time,
)
from qc_mujoco.analyses.paper.conclusion import AwRatios, Conclusion, EvReaction, RoadKey, conclusion_checks
from qc_mujoco.analyses.paper.config import FULL, QUICK, PaperConfig
from qc_mujoco.analyses.paper.constants import DerivedConstants, derived_constants
from qc_mujoco.analyses.paper.progress import ProgressCallback
from qc_mujoco.analyses.paper.roads import (
    ROAD_TAPER_M, RoadCase, RoadCaseSpec, RoadMetrics, engine_lift_off_time, linear_pull_time, reference_lift_off_time,
    road_grid, road_metrics, road_window_start, run_road_case, run_road_cases,
)
from qc_mujoco.analyses.paper.sines import SineGains, fit_sine, sine_gains
from qc_mujoco.analyses.paper.steps import MASS_NAMES, STEP_INPUTS, StepRun, step_runs
from qc_mujoco.analyses.paper.sweep import SWEEP_METRICS, SweepLine, SweepResult, mass_sweep
from qc_mujoco.analyses.paper.text import format_summary, summary_points
from qc_mujoco.analyses.paper.workers import map_in_processes

_REPORT = ("write_report", "report_data")  # imported on first use: they bring in matplotlib


def __getattr__(name: str):
    if name in _REPORT:
        from qc_mujoco.analyses.paper import report

        return getattr(report, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "AwRatios", "BANDS", "BODE_OUTPUT", "BODE_OUTPUTS", "BodeChecks", "BodeClaims", "BodeDifference", "BodeLine",
    "BodeVehicleCheck", "CHANGE_ROUNDING_PCT", "CLAIMS", "COMFORT_BAND_HZ", "Claim", "ClaimResult", "Conclusion",
    "Criterion", "CriterionResult", "DerivedConstants", "EvReaction", "FULL", "MAGNITUDE_LIMIT_DB", "MASS_NAMES",
    "PAPER_BANDS_HZ", "PRIMARY_BAND", "PaperAnalysis", "PaperConfig", "ProgressCallback", "QUICK", "RELATIVE_TO",
    "ROAD_TAPER_M", "RoadCase", "RoadCaseSpec", "RoadKey", "RoadMetrics", "SLIGHT_DB", "SLIGHT_PHASE_DEG",
    "STEP_INPUTS", "SWEEP_METRICS", "SineGains", "StepRun", "SweepLine", "SweepResult", "TIME_RESOLUTION_S",
    "VehicleBode", "WallTimes", "analyse", "bode", "bode_checks", "bode_grid", "candidate_criteria", "change_of_ev",
    "change_of_ice", "change_tolerance_pct", "check_claim", "check_claims", "conclusion_checks", "derived_constants",
    "engine_lift_off_time", "evaluate", "fit_sine", "format_summary", "linear_pull_time", "map_in_processes",
    "mass_sweep", "paper_band", "reference_lift_off_time", "report_data", "road_grid", "road_metrics", "road_window_start", "run_road_case",
    "run_road_cases", "settling_time", "sine_gains", "step_runs", "summary_points", "to_json", "write_report",
]
