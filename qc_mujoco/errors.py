"""The package's exception base: anything raised as a QcError is a user-facing problem.

The command line turns a QcError (and a linear_ref.ParameterError) into one
line on stderr and exit status 2; everything else is a bug and keeps its traceback.
"""

from linear_ref.errors import UnknownNameError as _UnknownName


class QcError(Exception):
    """A problem with the user's input or environment, reported in one line."""


class UnknownNameError(QcError, _UnknownName):
    """An unknown vehicle, scenario, channel or integrator name; the message lists the
    names that exist (the linear reference's error of the same name, made a QcError)."""


class DivergenceError(QcError):
    """MuJoCo's simulation blew up (bad accelerations): the timestep is too large."""
