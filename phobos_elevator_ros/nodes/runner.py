"""The one `main` of every node executable (rclpy 7.1 style: no try_shutdown).

rclpy's own signal handlers shut the context down under a running callback; instead SIGINT
and SIGTERM set a flag that the spin loop checks between callbacks, so a node always stops
between two messages and closes down with its context still valid.
"""

import signal
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.signals import SignalHandlerOptions

from ..core.errors import ElevatorError


def run(node_class, args=None, until=None) -> int:
    """Spin a `node_class()` until SIGINT/SIGTERM, or until `until(node)` holds.

    A bad parameter at start-up is one line on stderr and exit status 2.
    """
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda number, frame: stop.append(number))
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = node_class()
        while rclpy.ok() and not stop and not (until is not None and until(node)):
            rclpy.spin_once(node, timeout_sec=0.1)
        if until is not None and not stop:
            for _ in range(10):           # let latched data reach late readers
                rclpy.spin_once(node, timeout_sec=0.05)
    except ExternalShutdownException:
        pass
    except ElevatorError as exc:
        print(f'{node_class.__name__}: error: {exc}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0
