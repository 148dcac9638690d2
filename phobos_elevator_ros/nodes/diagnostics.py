"""DiagnosticStatus helpers shared by the nodes."""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from ..conversions import to_time

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def status(name: str, level: int, message: str, **values) -> DiagnosticStatus:
    return DiagnosticStatus(level=level, name=name, message=message, hardware_id='',
                            values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])


def array(stamp_ns: int, *statuses) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = to_time(stamp_ns)
    msg.status = list(statuses)
    return msg


def values(msg: DiagnosticStatus) -> dict:
    return {kv.key: kv.value for kv in msg.values}
