"""The one `main` of every node executable (rclpy 7.1 style: no try_shutdown)."""

import sys

import rclpy
from rclpy.executors import ExternalShutdownException

from ..core.errors import ElevatorError


def run(node_class, args=None, until=None) -> int:
    """Spin a `node_class()` until Ctrl-C/SIGTERM, or until `until(node)` holds.

    A bad parameter at start-up is one line on stderr and exit status 2.
    """
    rclpy.init(args=args)
    node = None
    try:
        node = node_class()
        if until is None:
            rclpy.spin(node)
        else:
            while rclpy.ok() and not until(node):
                rclpy.spin_once(node, timeout_sec=0.1)
            for _ in range(10):           # let latched data reach late readers
                rclpy.spin_once(node, timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ElevatorError as exc:
        print(f'{node_class.__name__}: error: {exc}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            try:
                node.destroy_node()
            except KeyboardInterrupt:      # a second Ctrl-C while closing down
                pass
        if rclpy.ok():
            rclpy.shutdown()
    return 0
