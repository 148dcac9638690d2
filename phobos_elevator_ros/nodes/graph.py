"""Start the whole graph for a scenario, run it to its end, close the bag.

One process (one rclpy EventsExecutor with every node) by default, or each node in its own
process. The graph's end is the latched /elevator/termination status of the dynamics node
(manoeuvre complete and, with a release, the probe's outcome known; or a stopping event).

Stopping. rclpy's own SIGINT/SIGTERM handlers are not installed: they shut the context down at
once, under a running callback (a publish then fails, the executor raises). Instead the first
SIGINT or SIGTERM sets a flag that the run loop reads between callbacks; the run then stops in
order: the nodes that publish first, then, after the recorder has taken what was already
delivered, the recorder, which closes the bag (metadata.yaml, MCAP summary and indexes).
Later signals are ignored; every step of the stop is bounded in time. `GraphRun.signal` tells
which signal stopped the run.

With `processes`, each node runs in its own process group (a terminal's Ctrl-C reaches the
launcher only, which stops them in order; a node's own children, such as the probe propagator
the separation node spawns, are stopped with it) and is asked by the kernel to die with SIGTERM
if the launcher itself dies (PR_SET_PDEATHSIG). The children's PIDs are logged at INFO
(`started phobos_recorder (pid 1234)`).
"""

import contextlib
import ctypes
from dataclasses import dataclass
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time

from diagnostic_msgs.msg import DiagnosticStatus
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
import rclpy.signals
import yaml

from . import domain_lock
from .qos import known_topics, qos_profile
from .readiness import check_domain_free, DISCOVERY_WINDOW_S, launcher_name
from .runner import make_executor
from .. import interfaces as ifc
from ..core.scenario import Scenario

# each node's process: `python -m MODULE` (the module of its lib/phobos_elevator_ros executable)
NODE_MODULES = {ifc.RECORDER_NODE: 'phobos_elevator_ros.nodes.recorder',
                ifc.DYNAMICS_NODE: 'phobos_elevator_ros.nodes.dynamics_node',
                ifc.CONTROLLER_NODE: 'phobos_elevator_ros.nodes.climber_controller',
                ifc.SEPARATION_NODE: 'phobos_elevator_ros.nodes.separation'}


STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
DRAIN_S = 0.3            # spin time for the recorder to take what was delivered


@dataclass
class GraphRun:
    bag: Path
    termination: dict | None
    interrupted: bool
    wall_s: float
    signal: int | None = None       # the signal that stopped the run
    failure: str | None = None      # 'recording_failed: ...', 'node_failed: ...', 'timeout'


class StopRequest:
    """The first SIGINT/SIGTERM received while installed (only from the main thread)."""

    def __init__(self):
        self.signum = None
        self._previous = {}

    def _handler(self, signum, frame):
        if self.signum is None:
            self.signum = signum

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in STOP_SIGNALS:
                self._previous[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        return False

    def __bool__(self):
        return self.signum is not None


class _Monitor(Node):
    """The launcher's own node: waits for the dynamics node's termination status.

    Its name (readiness.launcher_name) orders it among launchers started together.
    """

    def __init__(self, **kwargs):
        super().__init__(launcher_name(), **kwargs)
        self.termination = None
        self.create_subscription(DiagnosticStatus, ifc.TERMINATION, self._callback,
                                 qos_profile(ifc.LATCHED))

    def _callback(self, msg):
        self.termination = {'reason': msg.message, **{kv.key: kv.value for kv in msg.values}}


def node_names(s: Scenario, controller: bool) -> list[str]:
    names = [ifc.RECORDER_NODE, ifc.DYNAMICS_NODE]
    if controller:
        names.append(ifc.CONTROLLER_NODE)
    if s.configuration == 'hovering':       # also for a manual /separation/release
        names.append(ifc.SEPARATION_NODE)
    return names


def parameters_document(s: Scenario, bag: Path, names, params_file: Path,
                        processes: bool, extra_subscribers: int = 0) -> dict:
    """Return the ROS 2 parameters YAML of the whole graph.

    The scenario for every node plus the node-specific settings. The dynamics node starts once the
    recorder and the graph's own readers of the joint states are matched, and `extra_subscribers`
    more readers besides them (an external controller, with launch --no-controller, is one more).
    """
    readers = [n for n in (ifc.CONTROLLER_NODE, ifc.SEPARATION_NODE) if n in names]
    extra = extra_subscribers + (ifc.CONTROLLER_NODE not in names)
    doc = {'/**': {'ros__parameters': {**s.as_parameters(), 'use_sim_time': True,
                                       'recorder_node': ifc.RECORDER_NODE}},
           ifc.DYNAMICS_NODE: {'ros__parameters': {
               'use_sim_time': False, 'wait_for_subscribers': extra,
               'reader_nodes': ','.join(readers)}},
           ifc.RECORDER_NODE: {'ros__parameters': {'bag_path': str(bag)}},
           ifc.SEPARATION_NODE: {'ros__parameters': {
               'spawn': 'process' if processes else 'in_process',
               'params_file': str(params_file)}}}
    return doc


def _overrides(doc: dict, name: str) -> list[Parameter]:
    merged = {**doc['/**']['ros__parameters'], **doc.get(name, {}).get('ros__parameters', {})}
    return [Parameter(k, value=v) for k, v in merged.items()]


def run_graph(s: Scenario, bag: Path, controller: bool = True, processes: bool = False,
              max_wall_s: float = 3600.0, params_dir: Path | None = None,
              extra_subscribers: int = 0, stop: StopRequest | None = None) -> GraphRun:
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
    with contextlib.nullcontext(stop) if stop is not None else StopRequest() as stop:
        if not rclpy.ok():
            rclpy.init(args=[], signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        monitor = _Monitor()
        try:
            with domain_lock.held():
                check_domain_free(monitor, DISCOVERY_WINDOW_S, stop)
                run = _run_processes if processes else _run_in_process
                termination, failure = run(names, doc, params_file, monitor, max_wall_s, stop)
        finally:
            monitor.destroy_node()
            if rclpy.ok():
                rclpy.shutdown()
            params_file.unlink(missing_ok=True)
    interrupted = bool(stop) or termination is None
    return GraphRun(bag, termination, interrupted, time.monotonic() - start,
                    signal=stop.signum, failure=failure)


def _run_in_process(names, doc, params_file, monitor, max_wall_s, stop):
    from .climber_controller import ClimberController
    from .dynamics_node import ElevatorDynamics
    from .recorder import BagRecorder
    from .separation import Separation
    classes = {ifc.RECORDER_NODE: BagRecorder, ifc.DYNAMICS_NODE: ElevatorDynamics,
               ifc.CONTROLLER_NODE: ClimberController, ifc.SEPARATION_NODE: Separation}
    known = known_topics()
    executor = make_executor()
    executor.add_node(monitor)
    nodes = []
    recorder = None
    failure = None
    try:
        for name in names:
            if stop:
                break
            extra = {'topics': known} if name == ifc.RECORDER_NODE else {}
            node = classes[name](parameter_overrides=_overrides(doc, name), **extra)
            nodes.append(node)
            executor.add_node(node)
            recorder = node if name == ifc.RECORDER_NODE else recorder
        deadline = time.monotonic() + max_wall_s
        while monitor.termination is None and not stop and recorder.failure is None:
            if time.monotonic() > deadline:
                failure = 'timeout'
                break
            executor.spin_once(timeout_sec=0.1)
        if not stop and recorder.failure is None:
            _drain(executor, DRAIN_S)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        dynamics = next((n for n in nodes if hasattr(n, 'interrupt')), None)
        if dynamics is not None and monitor.termination is None and rclpy.ok():
            dynamics.interrupt()          # its termination, with the run's counts, goes in
            try:
                _drain(executor, DRAIN_S)
            except (KeyboardInterrupt, ExternalShutdownException):
                pass
        # the publishers first (and what they added, e.g. an in-process probe propagator):
        # the executor goes with them, so that no callback of theirs queued in it runs after
        # their destruction; then a fresh one takes what they sent and the recorder closes
        publishers = [n for n in executor.get_nodes() if n is not monitor and n is not recorder]
        for node in executor.get_nodes():
            executor.remove_node(node)
        executor.shutdown()
        for node in publishers:
            node.destroy_node()
        if recorder is not None:
            if rclpy.ok() and recorder.failure is None:
                drain = make_executor()
                drain.add_node(recorder)
                try:
                    _drain(drain, DRAIN_S)
                except (KeyboardInterrupt, ExternalShutdownException):
                    pass
                drain.remove_node(recorder)
                drain.shutdown()
            recorder.destroy_node()
    if recorder is not None and recorder.failure is not None:
        failure = f'recording_failed: {recorder.failure}'
    return monitor.termination, failure


def _drain(executor, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.02)


def _parent_death_signal():
    """Return a preexec_fn asking the kernel to SIGTERM the child when the launcher dies (Linux).

    prctl is looked up here, in the parent: the forked child only calls it.
    """
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    pr_set_pdeathsig = 1
    return lambda: prctl(pr_set_pdeathsig, int(signal.SIGTERM))


def _run_processes(names, doc, params_file, monitor, max_wall_s, stop):
    children = {}
    failure = None
    log = monitor.get_logger()
    preexec = _parent_death_signal()
    try:
        for name in names:
            if stop:
                break
            children[name] = subprocess.Popen(
                [sys.executable, '-m', NODE_MODULES[name], '--ros-args', '--params-file',
                 str(params_file)], env=os.environ.copy(), process_group=0,
                preexec_fn=preexec)
            log.info(f'started {name} (pid {children[name].pid})')
        deadline = time.monotonic() + max_wall_s
        while monitor.termination is None and not stop:
            if time.monotonic() > deadline:
                failure = 'timeout'
                break
            rclpy.spin_once(monitor, timeout_sec=0.1)
            dead = [n for n, p in children.items() if p.poll() is not None]
            if dead:
                log.error('node process ended early: ' + ', '.join(
                    f'{n} (exit status {children[n].returncode})' for n in dead))
                failure = ('recording_failed: the recorder stopped' if ifc.RECORDER_NODE in dead
                           else f'node_failed: {", ".join(dead)}')
                break
        end = time.monotonic() + 1.0
        while time.monotonic() < end and not stop and failure is None:
            rclpy.spin_once(monitor, timeout_sec=0.05)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # the publishers first (the controller before the dynamics: it then stops idle,
        # waiting for a command), the recorder last: it takes what was delivered, closes the bag
        last = ifc.RECORDER_NODE
        for name in [n for n in reversed(names) if n != last] + [last]:
            if name in children:
                status = _stop(children[name])
                log.info(f'stopped {name} (pid {children[name].pid}, exit status {status})')
    return monitor.termination, failure


def _signal_group(pgid, sig) -> bool:
    try:
        os.killpg(pgid, sig)
        return True
    except (ProcessLookupError, PermissionError):
        return False


def _stop(proc, timeout=10.0):
    """SIGINT to the child's process group, SIGKILL after `timeout`.

    Then whatever is left of its group (children it spawned) is given 2 s more before SIGKILL.
    Returns the exit status.
    """
    if proc.poll() is None:
        _signal_group(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            _signal_group(proc.pid, signal.SIGKILL)
            proc.wait()
    end = time.monotonic() + 2.0
    while _signal_group(proc.pid, 0):      # a grandchild still in the group
        if time.monotonic() > end:
            _signal_group(proc.pid, signal.SIGKILL)
            break
        time.sleep(0.05)
    return proc.returncode
