"""The package's exception base: anything raised as a QcError is a user-facing problem.

The command line turns a QcError (and a linear_ref.ParameterError) into one
line on stderr and exit status 2; everything else is a bug and keeps its traceback.

The linear reference keeps its own errors (linear_ref.ParameterError, a ValueError, and
linear_ref.UnknownNameError); where qc_mujoco passes them on they are re-raised as the
subclasses below, which are both a QcError and the linear reference's error, so that
``except qc.QcError`` and an older ``except linear_ref.ParameterError`` both catch them.
"""

from linear_ref.errors import ParameterError as _Parameter
from linear_ref.errors import UnknownNameError as _UnknownName


class QcError(Exception):
    """A problem with the user's input or environment, reported in one line."""


class ParameterError(QcError, _Parameter):
    """A non-physical or malformed QuarterCarParams field (the linear reference's error of
    the same name, made a QcError); the message names the field and its allowed range."""


class UnknownNameError(QcError, _UnknownName):
    """An unknown vehicle, scenario, channel or integrator name; the message lists the
    names that exist (the linear reference's error of the same name, made a QcError)."""


class DivergenceError(QcError):
    """MuJoCo's simulation blew up (bad accelerations): the timestep is too large."""
