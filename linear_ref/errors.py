"""Exceptions of the linear reference: one base for bad input, one for unknown names."""


class ParameterError(ValueError):
    """A non-physical or malformed parameter, time grid or input; the message says which."""


class UnknownNameError(ParameterError, KeyError):
    """An unknown state, input, output, force or field name; the message lists the valid ones."""

    def __init__(self, kind: str, name, available):
        self.kind, self.name, self.available = kind, name, tuple(available)
        super().__init__(f"unknown {kind} {name!r}; available: {', '.join(self.available)}")

    def __str__(self) -> str:  # KeyError would quote the whole message
        return self.args[0]
