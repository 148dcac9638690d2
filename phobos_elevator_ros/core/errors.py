"""The package's exceptions: one base class and a subclass per kind of failure."""


class ElevatorError(Exception):
    """Base class of every error raised by phobos_elevator_ros."""


class ConfigurationError(ElevatorError, ValueError):
    """A parameter is missing, of the wrong type or outside its allowed range."""

    def __init__(self, parameter: str, value, allowed: str):
        self.parameter = parameter
        self.value = value
        self.allowed = allowed
        super().__init__(f'{parameter} = {value!r}: {allowed}')


class IntegrationError(ElevatorError):
    """The integrator failed (step size collapse, non-finite state)."""


class OutputError(ElevatorError):
    """A command's outputs could not be written (a full disk, an I/O error): exit status 1."""

    def __init__(self, parameter: str, value, reason: str):
        super().__init__(f'{parameter} = {value!r}: {reason}')
