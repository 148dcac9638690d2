"""The package's exceptions: one base class and a subclass per kind of failure."""

import reprlib

SHOWN_CHARS = 256     # the longest value a message repeats whole
_SHORT = reprlib.Repr()        # containers: a few items of a few levels, never the whole
_SHORT.maxlist = _SHORT.maxtuple = _SHORT.maxdict = _SHORT.maxset = 16
_SHORT.maxstring = _SHORT.maxother = SHOWN_CHARS


def shown(value) -> str:
    """Return repr(value) cut to SHOWN_CHARS characters, made from a bounded part of `value`."""
    text = repr(value[:SHOWN_CHARS]) if isinstance(value, str) else _SHORT.repr(value)
    return text if len(text) <= SHOWN_CHARS else text[:SHOWN_CHARS - 16] + '...'


class ElevatorError(Exception):
    """Base class of every error raised by phobos_elevator_ros."""


class ConfigurationError(ElevatorError, ValueError):
    """A parameter is missing, of the wrong type or outside its allowed range."""

    def __init__(self, parameter: str, value, allowed: str):
        self.parameter = parameter
        self.value = value
        self.allowed = allowed
        super().__init__(f'{parameter} = {shown(value)}: {allowed}')


class IntegrationError(ElevatorError):
    """The integrator failed (step size collapse, non-finite state)."""


class OutputError(ElevatorError):
    """A command's outputs could not be written (a full disk, an I/O error): exit status 1."""

    def __init__(self, parameter: str, value, reason: str):
        super().__init__(f'{parameter} = {value!r}: {reason}')
