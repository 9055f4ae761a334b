"""The validation matrix behind ``qc-mujoco validate``: each part a function of a :class:`Config`
returning a frozen dataclass (:mod:`.convergence`, integrator and contact; :mod:`.linear`, modes
and frequency response; :mod:`.agreement` with the stops cells; :mod:`.sanity`); :mod:`.matrix`
runs them as executor tasks, grades them (:mod:`.grading`) and gives the JSON; :mod:`.text` the
words, :mod:`.plots` the figures. Example:
``validation.run_matrix(validation.QUICK.replace(vehicles=("ice",))).failed``."""

from qc_mujoco.analyses.validation.agreement import agreement_summary
from qc_mujoco.analyses.validation.config import FULL, QUICK, Config
from qc_mujoco.analyses.validation.convergence import contact_convergence, fit_order, largest_timestep_meeting
from qc_mujoco.analyses.validation.linear import (BODE_OUTPUTS, estimate_transfer, frequency_response,
                                                  multisine)
from qc_mujoco.analyses.validation.matrix import Validation, run_matrix, to_dict
from qc_mujoco.analyses.validation.text import format_summary, write_report

__all__ = ["BODE_OUTPUTS", "FULL", "QUICK", "Config", "Validation", "agreement_summary", "contact_convergence",
           "estimate_transfer", "fit_order", "format_summary", "frequency_response", "largest_timestep_meeting",
           "multisine", "run_matrix", "to_dict", "write_report"]
