"""The validation matrix behind ``qc-mujoco validate``: numerics, typed results, grading.

One part per module, each a function of a :class:`Config` returning a frozen dataclass:

- :mod:`.convergence`: kinematic road_step and chirp with every integrator at a ladder of
  timesteps; the error against the exact reference and the fitted order per integrator.
- :mod:`.modes`: MuJoCo's own one-step linearisation (``mjd_transitionFD``) of the
  kinematic model at rest, as continuous-time modes, against ``linear_ref.modes``.
- :mod:`.frequency`: transfer functions estimated from an engine run on a periodic
  multisine road (Welch cross-spectra), against the analytic ones.
- :mod:`.agreement`: the pothole over speed x depth x length at its default settings, every
  cell graded against the exact contact reference (NRMSE, flights), and the linear model's
  own error against it; :mod:`.stops` adds cells with bump and rebound stops.
- :mod:`.contact_convergence`: terrain runs (the tyre free to leave the road) at a ladder
  of timesteps against the exact contact reference, ``linear_ref.simulate_contact``.
- :mod:`.sanity`: static equilibrium, static tyre deflection, determinism.

:mod:`.matrix` splits them into tasks (one per convergence batch, per row of pothole cells,
and per other part) on the one executor (qc_mujoco.pipeline.executor: cached, resumable,
local Dask cluster or ``scheduler``), runs them all (:func:`run_matrix`) and :mod:`.grading` grades them
(:class:`Check`; no MuJoCo warning may appear in any run); :mod:`.export` gives the JSON,
:mod:`.text` the summary and the report's prose, :mod:`.plots` the figures (matplotlib,
imported only when drawing). :mod:`.config` holds :class:`Config`, :data:`QUICK` and
:data:`FULL`; :mod:`.runs` what the parts share (the run log and a task's Logged share of it,
progress units).

Example::

    from qc_mujoco.analyses import validation
    result = validation.run_matrix(validation.QUICK.replace(vehicles=("ice",)))
    print(result.passed, result.failed)
"""

from qc_mujoco.analyses.validation.agreement import AgreementMap, AgreementSummary, CellRun, agreement_map, agreement_summary
from qc_mujoco.analyses.validation.config import FULL, INTEGRATORS, QUICK, VEHICLES, Config, ContactCase, StopCase
from qc_mujoco.analyses.validation.contact_convergence import (ContactConvergence, ContactSeries, contact_convergence,
                                                      largest_timestep_meeting)
from qc_mujoco.analyses.validation.convergence import (ROUNDOFF_FLOOR, Convergence, ConvergenceCase, IntegratorOrders,
                                              OrderFit, convergence, fit_order, relative_error)
from qc_mujoco.analyses.validation.export import methods, to_dict
from qc_mujoco.analyses.validation.frequency import (BODE_OUTPUTS, FrequencyCheck, Transfer, TransferEstimate,
                                            estimate_transfer, frequency_response, multisine)
from qc_mujoco.analyses.validation.grading import Check
from qc_mujoco.analyses.validation.matrix import Validation, grade, run_matrix, work
from qc_mujoco.analyses.validation.modes import (FD_EPS, ModeRow, ModeTable, linearised_modes, mode_table,
                                        modes_of_transition, transition_by_steps, transition_fd, vertical_block)
from qc_mujoco.analyses.validation.runs import RunLog, no_progress
from qc_mujoco.analyses.validation.sanity import (STATIC_SECONDS, Sanity, StaticDrift, TyreDeflection, sanity,
                                         static_tyre_deflection)
from qc_mujoco.analyses.validation.stops import StopCell, stop_cells
from qc_mujoco.analyses.validation.text import format_summary, write_report

__all__ = [
    "BODE_OUTPUTS", "FD_EPS", "FULL", "INTEGRATORS", "QUICK", "ROUNDOFF_FLOOR", "STATIC_SECONDS", "VEHICLES",
    "AgreementMap", "AgreementSummary", "CellRun", "Check", "Config", "ContactCase", "ContactConvergence",
    "ContactSeries", "Convergence", "ConvergenceCase", "FrequencyCheck", "IntegratorOrders", "ModeRow", "ModeTable",
    "OrderFit", "RunLog", "Sanity", "StaticDrift", "StopCase", "StopCell", "Transfer", "TransferEstimate",
    "TyreDeflection", "Validation",
    "agreement_map", "agreement_summary", "contact_convergence", "convergence", "estimate_transfer",
    "fit_order", "format_summary", "frequency_response", "grade", "largest_timestep_meeting",
    "linearised_modes", "methods", "mode_table", "modes_of_transition", "multisine", "no_progress",
    "relative_error", "run_matrix", "sanity", "static_tyre_deflection", "stop_cells", "to_dict",
    "transition_by_steps", "transition_fd", "vertical_block", "work", "write_report",
]
