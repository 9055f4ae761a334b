"""linear_ref: the exact linear reference for the 3-DOF quarter car (seat on body on wheel):
params, statespace (with frequency responses and modes), simulate (discretisation, responses,
step metrics), switching and contact (the exact piecewise-linear reference across lift-off and
stops), blas."""

from linear_ref.params import (EV, FIELD_UNITS, GRAVITY, ICE, PRESETS, ParameterError, QuarterCarParams,
                               UnknownNameError, coil_spring_rate, paper_eq4_damping,
                               sprung_damping_from_table)
from linear_ref.statespace import (INPUT_NAMES, OUTPUT_NAMES, PAPER_INPUT_NAMES, PAPER_OUTPUT_NAMES,
                                   PAPER_STATE_NAMES, STATE_NAMES, FrequencyResponse, Modes, StateSpace,
                                   final_values, frequency_response, modes, modes_from_eigenvalues,
                                   paper_state_space, state_space, transfer_matrix)
from linear_ref.simulate import (FORCE_NAMES, STEP_INPUTS, BatchResponse, Response, StepMetrics,
                                 discretise, forced_recurrence, simulate, simulate_batch, step_metrics,
                                 step_metrics_table, step_response)
from linear_ref.contact import ContactResponse, Flight, StopContact, simulate_contact

__all__ = [
    "ParameterError", "UnknownNameError", "EV", "FIELD_UNITS", "GRAVITY", "ICE", "PRESETS",
    "QuarterCarParams", "coil_spring_rate", "paper_eq4_damping", "sprung_damping_from_table", "INPUT_NAMES",
    "OUTPUT_NAMES", "PAPER_INPUT_NAMES", "PAPER_OUTPUT_NAMES", "PAPER_STATE_NAMES", "STATE_NAMES",
    "StateSpace", "paper_state_space", "state_space", "discretise", "forced_recurrence", "FORCE_NAMES",
    "STEP_INPUTS", "BatchResponse", "Response", "simulate", "simulate_batch", "step_response",
    "ContactResponse", "Flight", "StopContact", "simulate_contact", "FrequencyResponse", "Modes",
    "frequency_response", "modes", "modes_from_eigenvalues", "transfer_matrix", "StepMetrics",
    "step_metrics", "step_metrics_table", "final_values",
]
