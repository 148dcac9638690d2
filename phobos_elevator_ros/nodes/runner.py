"""The one `main` of every node executable (rclpy 7.1 style: no try_shutdown).

rclpy's own signal handlers shut the context down under a running callback; instead SIGINT
and SIGTERM set a flag that the spin loop checks between callbacks, so a node always stops
between two messages and closes down with its context still valid.

Nodes spin on rclpy's EventsExecutor (C++, in rclpy.experimental since Jazzy): the
SingleThreadedExecutor rebuilds its wait set from Python at every spin_once, ~0.1 ms per
callback, which made it the largest cost of a lockstep run. The EventsExecutor cannot call
subscription callbacks that take a MessageInfo (they fail with SystemError), so no node uses one.
"""

import os
import signal
import sys

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions

from ..core.errors import ElevatorError

DISCOVERY_RANGE = 'ROS_AUTOMATIC_DISCOVERY_RANGE'
INTERRUPT_DRAIN_S = 0.3
# what refuses a node's start: a value outside its range (rclpy's descriptors, e.g. a
# `-p m1_kg:=-5.0`), or a rule of the scenario or of the node
BAD_INPUT = (ParameterException, ElevatorError)


def restrict_discovery(value: str | None = None) -> None:
    """Discovery on this host only, unless the environment (or `value`) says otherwise.

    ROS 2's default range is the whole subnet, whose participants could drive the reel.
    """
    if value is None:
        os.environ.setdefault(DISCOVERY_RANGE, 'LOCALHOST')
    else:
        os.environ[DISCOVERY_RANGE] = value


def refused(name: str, exc: Exception) -> int:
    """One line on stderr for a node refused at start-up; returns its exit status, 2."""
    print(f'{name}: error: {exc}', file=sys.stderr)
    return 2


def make_executor(context=None):
    """Return the executor every node of the graph spins on."""
    return EventsExecutor(context=context)


def run(node_class, args=None, until=None, before=None) -> int:
    """Spin a `node_class()` until SIGINT/SIGTERM, or until `until(node)` holds.

    `before()` runs first, once rclpy is up.

    A bad parameter at start-up is one line on stderr and exit status 2; a node may end with
    its own `exit_status`. Stopped by a signal, a node with an `interrupt()` method is asked to
    wind up (the dynamics node publishes its termination) and given INTERRUPT_DRAIN_S to send
    it.
    """
    stop = []
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda number, frame: stop.append(number))
    restrict_discovery()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    executor = make_executor()
    try:
        if before is not None:
            before()
        node = node_class()
        executor.add_node(node)
        while rclpy.ok() and not stop and not (until is not None and until(node)):
            executor.spin_once(timeout_sec=0.1)
        if until is not None and not stop:
            for _ in range(10):           # let latched data reach late readers
                executor.spin_once(timeout_sec=0.05)
            if hasattr(node, 'wind_down'):
                node.wind_down()
        if stop and hasattr(node, 'interrupt') and rclpy.ok():
            node.interrupt()
            for _ in range(round(INTERRUPT_DRAIN_S / 0.05)):
                executor.spin_once(timeout_sec=0.05)
    except ExternalShutdownException:
        pass
    except BAD_INPUT as exc:
        return refused(node_class.__name__, exc)
    finally:
        if node is not None:
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        if rclpy.ok():
            rclpy.shutdown()
    return getattr(node, 'exit_status', None) or 0
