"""The validation matrix behind ``qc-mujoco validate``: numerics, typed results, grading.

One part per module, each a function of a :class:`Config` returning a frozen dataclass:

- :mod:`.convergence`: kinematic road_step and chirp with every integrator at a ladder of
  timesteps; the error against the exact reference and the fitted order per integrator.
- :mod:`.modes`: MuJoCo's own one-step linearisation (qc_mujoco.sim.linearise) of the
  kinematic model at rest, as continuous-time modes, against ``linear_ref.modes``.
- :mod:`.frequency`: transfer functions estimated from an engine run on a periodic
  multisine road (Welch cross-spectra), against the analytic ones.
- :mod:`.agreement`: the pothole over speed x depth x length at its default settings, every
  cell graded against the exact contact reference (NRMSE, flights), and the linear model's
  own error against it; :mod:`.stops` adds cells with bump and rebound stops.
- :mod:`.contact_convergence`: terrain runs (the tyre free to leave the road) at a ladder
  of timesteps against the exact contact reference, ``linear_ref.simulate_contact``.
- :mod:`.sanity`: static equilibrium, static tyre deflection (qc_mujoco.sim.statics),
  determinism.

:mod:`.matrix` splits them into tasks (one per convergence batch, per row of pothole cells,
and per other part) on the one executor (qc_mujoco.pipeline.executor: cached, resumable,
local Dask cluster or ``scheduler``), runs them all (:func:`run_matrix`) and :mod:`.grading` grades them
(:class:`Check`; no MuJoCo warning may appear in any run); :mod:`.export` gives the JSON,
:mod:`.text` the summary, the report's prose and its figures' list, :mod:`.plots` draws them
(matplotlib, imported only when a figure is not in the cache: qc_mujoco.analyses.figures).
:mod:`.config` holds :class:`Config`, :data:`QUICK` and :data:`FULL`; :mod:`.runs` what the
parts share (the run log and a task's Logged share of it, cost units).

Example::

    from qc_mujoco.analyses import validation
    result = validation.run_matrix(validation.QUICK.replace(vehicles=("ice",)))
    print(result.passed, result.failed)
"""


from qc_mujoco.analyses.validation.agreement import agreement_summary
from qc_mujoco.analyses.validation.config import FULL, QUICK, Config
from qc_mujoco.analyses.validation.contact_convergence import contact_convergence, largest_timestep_meeting
from qc_mujoco.analyses.validation.convergence import fit_order
from qc_mujoco.analyses.validation.export import to_dict
from qc_mujoco.analyses.validation.frequency import BODE_OUTPUTS, estimate_transfer, frequency_response, multisine
from qc_mujoco.analyses.validation.matrix import Validation, run_matrix
from qc_mujoco.analyses.validation.text import format_summary, write_report

__all__ = ["BODE_OUTPUTS", "FULL", "QUICK", "Config", "Validation", "agreement_summary", "contact_convergence",
           "estimate_transfer", "fit_order", "format_summary", "frequency_response", "largest_timestep_meeting",
           "multisine", "run_matrix", "to_dict", "write_report"]
