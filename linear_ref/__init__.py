"""linear_ref: the exact linear reference for the 3-DOF quarter car (seat on body on wheel):
params, statespace, discrete, simulate, switching and contact (the exact piecewise-linear
reference across lift-off and stops), frequency, metrics, blas (one BLAS thread)."""

from linear_ref.errors import ParameterError, UnknownNameError
from linear_ref.params import (EV, FIELD_UNITS, GRAVITY, ICE, PRESETS, QuarterCarParams, coil_spring_rate,
                               paper_eq4_damping, sprung_damping_from_table)
from linear_ref.statespace import (INPUT_NAMES, OUTPUT_NAMES, PAPER_INPUT_NAMES, PAPER_OUTPUT_NAMES,
                                   PAPER_STATE_NAMES, STATE_NAMES, StateSpace, paper_state_space, state_space)
from linear_ref.discrete import discretise, forced_recurrence
from linear_ref.simulate import (FORCE_NAMES, STEP_INPUTS, BatchResponse, Response, simulate, simulate_batch,
                                 step_response)
from linear_ref.contact import ContactResponse, Flight, StopContact, simulate_contact
from linear_ref.frequency import (FrequencyResponse, Modes, frequency_response, modes, modes_from_eigenvalues,
                                  transfer_matrix)
from linear_ref.metrics import StepMetrics, step_metrics, step_metrics_table

__all__ = [
    "ParameterError", "UnknownNameError", "EV", "FIELD_UNITS", "GRAVITY", "ICE", "PRESETS",
    "QuarterCarParams", "coil_spring_rate", "paper_eq4_damping", "sprung_damping_from_table", "INPUT_NAMES",
    "OUTPUT_NAMES", "PAPER_INPUT_NAMES", "PAPER_OUTPUT_NAMES", "PAPER_STATE_NAMES", "STATE_NAMES",
    "StateSpace", "paper_state_space", "state_space", "discretise", "forced_recurrence", "FORCE_NAMES",
    "STEP_INPUTS", "BatchResponse", "Response", "simulate", "simulate_batch", "step_response",
    "ContactResponse", "Flight", "StopContact", "simulate_contact", "FrequencyResponse", "Modes",
    "frequency_response", "modes", "modes_from_eigenvalues", "transfer_matrix", "StepMetrics",
    "step_metrics", "step_metrics_table",
]
