"""DiagnosticStatus and DiagnosticArray as the nodes publish them.

Serialized by hand (`cdr`), one status with its key values (each value as str()), hardware_id
empty.
"""

from diagnostic_msgs.msg import DiagnosticStatus

from . import cdr

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR
_EMPTY = cdr.string('')


def _write_status(w: cdr.Writer, name: str, level: bytes, message: str, values: dict) -> None:
    w.put(level)                       # a `byte`: no alignment
    for text in (name, message):
        w.align(4)
        w.put(cdr.string(text))
    w.align(4)
    w.put(_EMPTY)                      # hardware_id
    w.u32(len(values))
    for key, value in values.items():
        for text in (key, str(value)):
            w.align(4)
            w.put(cdr.string(text))


def status(name: str, level: bytes, message: str, /, **values) -> bytes:
    """Serialize a diagnostic_msgs/DiagnosticStatus (any key, `name` too, may be a value's)."""
    w = cdr.Writer()
    _write_status(w, name, level, message, values)
    return w.value()


def array(stamp_ns: int, name: str, level: bytes, message: str, /, **values) -> bytes:
    """Return a serialized diagnostic_msgs/DiagnosticArray stamped stamp_ns holding one status."""
    w = cdr.Writer()
    cdr.header(w, stamp_ns, _EMPTY)
    w.u32(1)
    _write_status(w, name, level, message, values)
    return w.value()
