"""The graph as `ros2 launch phobos_elevator_ros elevator.launch.py` starts it.

launch/elevator.launch.py is `generate_launch_description` here. Its arguments are those of
`phobos-elevator launch`: `scenario` (a built-in name or a file), `bag` (default
runs/<scenario>-bag), `controller` (true, or false for an external controller: as
--no-controller) and `set` (overrides in the --set form, space-separated), checked alike.

Start, as `nodes.graph.run_graph` with `processes`: the bag folder is checked and created, this
domain's lock taken (domain_lock, held by the `ros2 launch` process until it exits) and the
domain watched for another graph (readiness.check_domain_free) before any node starts; the nodes
get the graph's parameters file (graph.parameters_document), so that nothing is published before
the recorder (and the other readers) have matched it, and the separation node spawns the probe
propagator as a process of its own on a release. Each node is a launch_ros `Node` action, one
process each.

End: the dynamics node ends its process with the run (`exit_at_end`, after its readers have
acknowledged what it sent); an `OnProcessExit` handler then stops the others in the order of
run_graph (the separation node and the controller, the recorder last, which closes the bag),
prints the bag's summary (summary.json beside it, as `launch` writes it) and ends the launch. A
node that exits first (the recorder failing, a node refused at start-up) stops the run the same
way. A failed run (`command_timeout`, `startup_timeout`, `node_failed`, ...) ends the launch
with an error naming it and exit status 1; a refused start (a bad argument, another graph on
the domain) is one error line and exit status 1, before any node starts.
"""

import json
from pathlib import Path
import shlex

from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit, OnShutdown
from launch.events import matches_action
from launch.events.process import ShutdownProcess
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
import rclpy
from rclpy.context import Context
import rclpy.signals
import yaml

from launch import LaunchDescription

from . import domain_lock
from .graph import node_names, parameters_document
from .readiness import check_domain_free, DISCOVERY_WINDOW_S, launcher_name
from .runner import restrict_discovery
from .. import interfaces as ifc
from ..core import scenario
from ..core.errors import ConfigurationError
from ..outputs import check_bag_path, make_bag_dir, remove_folders
from ..report import format_summary

PACKAGE = 'phobos_elevator_ros'
EXECUTABLES = {ifc.RECORDER_NODE: 'recorder', ifc.DYNAMICS_NODE: 'elevator_dynamics',
               ifc.CONTROLLER_NODE: 'climber_controller', ifc.SEPARATION_NODE: 'separation'}
STOP_TIMEOUT_S = 10.0       # graph._stop's SIGINT-to-SIGKILL time
ARGUMENTS = (
    ('scenario', 'classical-ascent', 'a built-in scenario (phobos-elevator scenarios) or a '
                                     'scenario file'),
    ('bag', '', 'the bag folder to create (default runs/<scenario>-bag)'),
    ('controller', 'true', 'true: the climber controller; false: an external controller '
                           'writes /elevator/reel_command'),
    ('set', '', 'overrides NAME=VALUE, space-separated, as --set (e.g. "m1_kg=50.0 '
                'tether_model=lumped")'),
)


def generate_launch_description() -> LaunchDescription:
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=description)
         for name, default, description in ARGUMENTS] + [OpaqueFunction(function=_graph)])


def read_arguments(values: dict):
    """Return (scenario, bag Path, controller) from the launch arguments' strings.

    Raises ConfigurationError naming the argument, as `phobos-elevator launch` does.
    """
    controller = values['controller'].strip().lower()
    if controller not in ('true', 'false'):
        raise ConfigurationError('controller', values['controller'], 'must be true or false')
    overrides = dict(scenario.parse_override(item) for item in shlex.split(values['set']))
    sc = scenario.load(values['scenario'], overrides)
    bag = Path(values['bag'] or f'runs/{sc.scenario}-bag')
    check_bag_path(bag)
    return sc, bag, controller == 'true'


def _graph(context):
    sc, bag, controller = read_arguments(
        {name: LaunchConfiguration(name).perform(context) for name, _, _ in ARGUMENTS})
    restrict_discovery()                  # localhost, unless the environment says otherwise
    domain_lock.hold_for_process()
    watcher = _DomainWatcher()
    watcher.check()
    names = node_names(sc, controller)
    created = make_bag_dir(bag)
    params_file = bag.parent.resolve() / f'.{bag.name}.params.yaml'
    doc = parameters_document(sc, bag.resolve(), names, params_file, processes=True)
    doc[ifc.DYNAMICS_NODE]['ros__parameters']['exit_at_end'] = True
    params_file.write_text(yaml.safe_dump(doc, sort_keys=False))
    nodes = {name: node_action(name, params_file) for name in names}
    ending = GraphEnd(nodes, bag, created, params_file, watcher)
    return [*nodes.values(), RegisterEventHandler(OnProcessExit(on_exit=ending.on_exit)),
            RegisterEventHandler(OnShutdown(on_shutdown=ending.on_shutdown))]


def node_action(name: str, params_file) -> Node:
    """Return the launch_ros `Node` of a graph node: one process, the graph's parameters file.

    Stopped as run_graph stops its processes: SIGINT, then SIGTERM only after STOP_TIMEOUT_S
    (launch's default of 5 s is the separation node's own wait for its probe process).
    """
    return Node(package=PACKAGE, executable=EXECUTABLES[name], output='screen',
                parameters=[str(params_file)], sigterm_timeout=str(STOP_TIMEOUT_S))


class _DomainWatcher:
    """The launcher's node (readiness.launcher_name), in a context of its own.

    It watches the domain before the nodes start, and stays on the graph until the run ends
    (a launcher started later gives way to it).
    """

    def __init__(self):
        self.context = Context()
        rclpy.init(args=[], context=self.context,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        self.node = rclpy.create_node(launcher_name(), context=self.context)

    def check(self):
        try:
            check_domain_free(self.node, DISCOVERY_WINDOW_S)
        except ConfigurationError:
            self.close()
            raise

    def close(self):
        if self.context.ok():
            self.node.destroy_node()
            rclpy.shutdown(context=self.context)


class GraphEnd:
    """Stops the launched graph in order once a node has exited, then ends the launch."""

    def __init__(self, nodes: dict, bag, created, params_file, watcher):
        self.nodes = nodes
        self.bag, self.created, self.params_file, self.watcher = bag, created, params_file, watcher
        # run_graph's order: the publishers (the dynamics last of them), the recorder last
        publishers = [n for n in reversed(list(nodes)) if n != ifc.RECORDER_NODE]
        self.order = publishers + [ifc.RECORDER_NODE]
        self.exited = {}
        self.asked = set()
        self.failure = None

    def on_exit(self, event, context):
        name = next((n for n, action in self.nodes.items() if action is event.action), None)
        if name is None or context.is_shutdown:
            return None
        if not self.exited and name != ifc.DYNAMICS_NODE:     # before the run ended
            self.failure = ('recording_failed: the recorder stopped' if name == ifc.RECORDER_NODE
                            else f'node_failed: {name} (exit status {event.returncode})')
        self.exited[name] = event.returncode
        for name in self.order:
            if name not in self.exited:
                if name in self.asked:
                    return None
                self.asked.add(name)
                return [EmitEvent(event=ShutdownProcess(
                    process_matcher=matches_action(self.nodes[name])))]
        return [OpaqueFunction(function=self.report)]

    def on_shutdown(self, event, context):
        """However the launch ends (the run's end, Ctrl-C): the launcher's node and file go."""
        self.watcher.close()
        self.params_file.unlink(missing_ok=True)

    def report(self, context):
        """Print the bag's summary; raise (the launch then exits 1) for a failed run."""
        failure = self.failure or end_failure(self.bag, self.exited, self.created)
        if failure:
            raise RuntimeError(f'run failed: {failure}; bag {self.bag}')
        return None


def end_failure(bag, exited: dict, created) -> str | None:
    """Print the summary of a closed bag (summary.json beside it); return a failure, or None."""
    from ..bag.layout import anything_recorded
    from ..bag.summary import bag_summary, recorded_termination
    if not (bag / 'metadata.yaml').is_file():
        if not anything_recorded(bag):
            remove_folders(created)
        return f'the bag was not closed (exit statuses {exited})'
    try:
        summary = bag_summary(bag)
    except (ValueError, IndexError):      # ended before the first state
        end = recorded_termination(bag)
        return (f'{end.get("reason", "the run ended")} before a state was recorded'
                f'{": " + end["detail"] if "detail" in end else ""}')
    (bag / 'summary.json').write_text(json.dumps(summary, indent=2, allow_nan=False) + '\n')
    print(format_summary(summary), flush=True)
    reason = summary['termination']['reason']
    return reason if reason in ifc.FAILED_TERMINATIONS else None
