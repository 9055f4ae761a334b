"""The package's exception base: anything raised as a QcError is a user-facing problem.

The command line turns a QcError (and a ValueError from parameter validation) into one
line on stderr and exit status 2; everything else is a bug and keeps its traceback.
"""


class QcError(Exception):
    """A problem with the user's input or environment, reported in one line."""


class UnknownNameError(QcError, KeyError):
    """An unknown vehicle, scenario, channel or integrator name."""

    def __init__(self, kind: str, name: str, available):
        self.kind, self.name, self.available = kind, name, tuple(available)
        super().__init__(f"unknown {kind} {name!r}; available: {', '.join(self.available)}")

    def __str__(self) -> str:  # KeyError would quote the whole message
        return self.args[0]


class DivergenceError(QcError):
    """MuJoCo's simulation blew up (bad accelerations): the timestep is too large."""
