"""The package's exceptions: one base class and a subclass per kind of failure."""

SHOWN_CHARS = 256     # the longest value a message repeats whole


class ElevatorError(Exception):
    """Base class of every error raised by phobos_elevator_ros."""


class ConfigurationError(ElevatorError, ValueError):
    """A parameter is missing, of the wrong type or outside its allowed range."""

    def __init__(self, parameter: str, value, allowed: str):
        self.parameter = parameter
        self.value = value
        self.allowed = allowed
        shown = repr(value)
        if len(shown) > SHOWN_CHARS:            # a long value is not echoed whole
            shown = shown[:SHOWN_CHARS - 16] + '...'
        super().__init__(f'{parameter} = {shown}: {allowed}')


class IntegrationError(ElevatorError):
    """The integrator failed (step size collapse, non-finite state)."""


class OutputError(ElevatorError):
    """A command's outputs could not be written (a full disk, an I/O error): exit status 1."""

    def __init__(self, parameter: str, value, reason: str):
        super().__init__(f'{parameter} = {value!r}: {reason}')
