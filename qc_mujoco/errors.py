"""The package's exceptions: a QcError is a user-facing problem (one line, exit 2; anything else
is a bug). The linear reference's errors are subclassed, so that both ``except qc.QcError`` and
``except linear_ref.ParameterError`` catch them."""

from linear_ref.params import ParameterError as _Parameter
from linear_ref.params import UnknownNameError as _UnknownName


class QcError(Exception):
    """A problem with the user's input or environment, reported in one line."""


class ParameterError(QcError, _Parameter):
    """A non-physical or malformed QuarterCarParams field; the message gives its allowed range."""


class UnknownNameError(QcError, _UnknownName):
    """An unknown vehicle, scenario, channel or integrator; the message lists those that exist."""


class DivergenceError(QcError):
    """MuJoCo's simulation blew up (bad accelerations): the timestep is too large."""
