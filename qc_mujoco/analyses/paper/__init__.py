"""The paper's analysis, ICE against EV, in the exact references and in MuJoCo: Kulkarni, Ranjha,
Kapoor, Proc IMechE Part D, 2017 (DOI 10.1177/0954407017727165). ``analyse(config)`` runs every
part into a :class:`PaperAnalysis`; ``write_report(a, dir)`` lays it out as a report folder."""

from qc_mujoco.analyses.paper.analysis import PaperAnalysis, analyse
from qc_mujoco.analyses.paper.bode import (SLIGHT_DB, SLIGHT_PHASE_DEG, bode, bode_checks, fit_sine,
                                           paper_band, sine_gains)
from qc_mujoco.analyses.paper.claims import (
    BANDS, CHANGE_ROUNDING_PCT, CLAIMS, PRIMARY_BAND, RELATIVE_TO, STEP_INPUTS, TIME_RESOLUTION_S, Claim,
    Criterion, StepRun, candidate_criteria, change_of_ev, change_of_ice, change_tolerance_pct, check_claim,
    evaluate, settling_time, step_runs,
)
from qc_mujoco.analyses.paper.conclusion import conclusion_checks
from qc_mujoco.analyses.paper.config import FULL, QUICK, PaperConfig
from qc_mujoco.analyses.paper.constants import derived_constants
from qc_mujoco.analyses.paper.roads import (SWEEP_METRICS, RoadCase, RoadCaseSpec, engine_lift_off_time,
                                            reference_lift_off_time, run_road_case)
from qc_mujoco.analyses.paper.sections import report_data, write_report
from qc_mujoco.analyses.paper.text import format_summary

__all__ = [
    "BANDS", "CHANGE_ROUNDING_PCT", "CLAIMS", "FULL", "PRIMARY_BAND", "QUICK", "RELATIVE_TO", "SLIGHT_DB",
    "SLIGHT_PHASE_DEG", "STEP_INPUTS", "SWEEP_METRICS", "TIME_RESOLUTION_S", "Claim", "Criterion",
    "PaperAnalysis", "PaperConfig", "RoadCase", "RoadCaseSpec", "StepRun", "analyse", "bode", "bode_checks",
    "candidate_criteria", "change_of_ev", "change_of_ice", "change_tolerance_pct", "check_claim",
    "conclusion_checks", "derived_constants", "engine_lift_off_time", "evaluate", "fit_sine",
    "format_summary", "paper_band", "reference_lift_off_time", "report_data", "run_road_case",
    "settling_time", "sine_gains", "step_runs", "write_report",
]
