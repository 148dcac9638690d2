"""Start the whole graph for a scenario, run it to its end, close the bag.

One process (a single-threaded executor with every node) by default, or each node in its own
process. The graph's end is the latched /elevator/termination status of the dynamics node
(manoeuvre complete and, with a release, the probe's outcome known; or a stopping event).
"""

from dataclasses import dataclass
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from diagnostic_msgs.msg import DiagnosticStatus
import yaml

from . import interfaces as ifc
from .core.scenario import Scenario

NODE_MODULES = {'recorder': 'phobos_elevator_ros.nodes.recorder',
                'elevator_dynamics': 'phobos_elevator_ros.nodes.elevator_dynamics',
                'climber_controller': 'phobos_elevator_ros.nodes.climber_controller',
                'separation': 'phobos_elevator_ros.nodes.separation'}


@dataclass
class GraphRun:
    bag: Path
    termination: dict | None
    interrupted: bool
    wall_s: float


class _Monitor(Node):
    """The launcher's own node: waits for the dynamics node's termination status."""

    def __init__(self, **kwargs):
        super().__init__('launcher', **kwargs)
        self.termination = None
        self.create_subscription(DiagnosticStatus, ifc.TERMINATION, self._callback, ifc.LATCHED)

    def _callback(self, msg):
        self.termination = {'reason': msg.message, **{kv.key: kv.value for kv in msg.values}}


def known_topics() -> dict:
    """The graph's topics and their QoS, subscribed by the recorder from its start."""
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseArray
    from nav_msgs.msg import Odometry, Path as PathMsg
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool, Header, String
    from trajectory_msgs.msg import JointTrajectory
    return {ifc.CLOCK: (Clock, ifc.CLOCK_QOS), ifc.JOINT_STATES: (JointState, ifc.RELIABLE),
            ifc.POSITIONS: (PoseArray, ifc.RELIABLE), ifc.DIAGNOSTICS: (DiagnosticArray,
                                                                       ifc.RELIABLE),
            ifc.REEL_COMMAND: (JointTrajectory, ifc.RELIABLE),
            ifc.SEPARATION_STATUS: (Header, ifc.RELIABLE),
            ifc.MANEUVER_COMPLETE: (Bool, ifc.LATCHED), ifc.TERMINATION: (DiagnosticStatus,
                                                                          ifc.LATCHED),
            ifc.RELEASE_STATE: (Odometry, ifc.LATCHED), ifc.SCENARIO: (String, ifc.LATCHED),
            ifc.PROBE_ODOMETRY: (Odometry, ifc.RELIABLE), ifc.PROBE_PATH: (PathMsg, ifc.LATCHED),
            ifc.PROBE_OUTCOME: (DiagnosticStatus, ifc.LATCHED)}


def node_names(s: Scenario, controller: bool) -> list[str]:
    names = ['recorder', 'elevator_dynamics']
    if controller:
        names.append('climber_controller')
    if s.release_length_m > 0.0:
        names.append('separation')
    return names


def parameters_document(s: Scenario, bag: Path, names, params_file: Path,
                        processes: bool, extra_subscribers: int = 0) -> dict:
    """The ROS 2 parameters YAML of the whole graph: the scenario for every node plus the
    node-specific settings."""
    watchers = sum(n in names for n in ('recorder', 'climber_controller', 'separation'))
    # an external controller (launch --no-controller) is one more reader to wait for
    watchers += extra_subscribers + ('climber_controller' not in names)
    doc = {'/**': {'ros__parameters': {**s.as_parameters(), 'use_sim_time': True}},
           'elevator_dynamics': {'ros__parameters': {'use_sim_time': False,
                                                     'wait_for_subscribers': watchers}},
           'recorder': {'ros__parameters': {'bag_path': str(bag)}},
           'separation': {'ros__parameters': {'spawn': 'process' if processes else 'in_process',
                                              'params_file': str(params_file)}}}
    return doc


def _overrides(doc: dict, name: str) -> list[Parameter]:
    merged = {**doc['/**']['ros__parameters'], **doc.get(name, {}).get('ros__parameters', {})}
    return [Parameter(k, value=v) for k, v in merged.items()]


def run_graph(s: Scenario, bag: Path, controller: bool = True, processes: bool = False,
              max_wall_s: float = 3600.0, params_dir: Path | None = None,
              extra_subscribers: int = 0) -> GraphRun:
    """Run the scenario through the graph, recording into `bag` (must not exist).

    The dynamics node starts once the joint states have their readers: the recorder, the
    controller, the separation node and `extra_subscribers` more (a user's tool).
    """
    names = node_names(s, controller)
    params_dir = params_dir or bag.parent
    params_file = params_dir / f'.{bag.name}.params.yaml'
    doc = parameters_document(s, bag, names, params_file, processes, extra_subscribers)
    params_file.write_text(yaml.safe_dump(doc, sort_keys=False))
    start = time.monotonic()
    interrupted = False
    if not rclpy.ok():
        rclpy.init(args=[])
    monitor = _Monitor()
    try:
        if processes:
            termination, interrupted = _run_processes(names, params_file, monitor, max_wall_s)
        else:
            termination, interrupted = _run_in_process(names, doc, monitor, max_wall_s)
    finally:
        monitor.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
        params_file.unlink(missing_ok=True)
    return GraphRun(bag, termination, interrupted, time.monotonic() - start)


def _run_in_process(names, doc, monitor, max_wall_s):
    from .nodes.climber_controller import ClimberController
    from .nodes.elevator_dynamics import ElevatorDynamics
    from .nodes.recorder import BagRecorder
    from .nodes.separation import Separation
    classes = {'recorder': BagRecorder, 'elevator_dynamics': ElevatorDynamics,
               'climber_controller': ClimberController, 'separation': Separation}
    known = known_topics()
    executor = SingleThreadedExecutor()
    executor.add_node(monitor)
    nodes = []
    interrupted = False
    try:
        for name in names:
            extra = {'topics': known} if name == 'recorder' else {}
            node = classes[name](parameter_overrides=_overrides(doc, name), **extra)
            nodes.append(node)
            executor.add_node(node)
        deadline = time.monotonic() + max_wall_s
        while monitor.termination is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
        _drain(executor, 0.3)
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
    finally:
        for node in reversed(nodes):       # the recorder last: it closes the bag
            executor.remove_node(node)
            node.destroy_node()
        for node in list(executor.get_nodes()):
            if node is not monitor:
                executor.remove_node(node)
                node.destroy_node()
    return monitor.termination, interrupted or monitor.termination is None


def _drain(executor, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)


def _run_processes(names, params_file, monitor, max_wall_s):
    children = {}
    interrupted = False
    try:
        for name in names:
            children[name] = subprocess.Popen(
                [sys.executable, '-m', NODE_MODULES[name], '--ros-args', '--params-file',
                 str(params_file)], env=os.environ.copy())
        deadline = time.monotonic() + max_wall_s
        while monitor.termination is None and time.monotonic() < deadline:
            rclpy.spin_once(monitor, timeout_sec=0.1)
            dead = [n for n, p in children.items() if p.poll() is not None]
            if dead:
                monitor.get_logger().error(f'node process ended early: {dead}')
                break
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            rclpy.spin_once(monitor, timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        interrupted = True
    finally:
        for name in reversed(names):           # the recorder last
            _stop(children.get(name))
    return monitor.termination, interrupted or monitor.termination is None


def _stop(proc, timeout=10.0):
    if proc is None or proc.poll() is not None:
        return
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
