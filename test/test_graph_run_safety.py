"""One run per graph, provoked for real.

A second graph on the same ROS domain is refused at start (launch and a lone dynamics node) and an
intruder mid-run ends the run; a start that never comes is bounded; a user's plain volatile
publisher reaches the dynamics node; every node process runs with localhost-only discovery.
"""

import os
from pathlib import Path
import subprocess
import sys

from graph_helpers import Launch, launch, SHORT_CLASSICAL, TOOL, UserTool
from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.bag.reader import read_messages
from phobos_elevator_ros.bag.summary import bag_summary, read_run
from phobos_elevator_ros.nodes.qos import qos_profile
import pytest

SLOWER = ('--set', 'telemetry_rate_hz=0.1', '--set', 'control_rate_hz=0.1')   # ~20,000 periods


def _terminations(bag):
    return [msg for *_, msg in read_messages(bag, ['/elevator/termination'])]


def test_a_second_graph_on_the_domain_is_refused_and_the_first_runs_on(tmp_path):
    from sensor_msgs.msg import JointState
    # the first graph waits for this tool's reader, given only after the others were refused:
    # however long they take (a start-up timeout would end the first graph meanwhile)
    with UserTool() as tool, Launch(tmp_path / 'a', 'classical-ascent', *SHORT_CLASSICAL,
                                    '--set', 'startup_timeout_s=3600.0',
                                    '--wait-for-subscribers', '1') as first:
        # the first graph is up, waiting for this tool before it starts; its nodes say whose
        # they are next to other graphs'
        stack = {'phobos_recorder', 'phobos_elevator_dynamics', 'phobos_climber_controller'}
        tool.wait(lambda: stack <= set(tool.node.get_node_names()), what='the first graph')
        seen = set(tool.node.get_node_names()) - {'user_tool'}
        second = subprocess.run([*TOOL, 'launch', 'classical-descent', '--bag',
                                 str(tmp_path / 'b')], capture_output=True, text=True,
                                timeout=120)
        lone = subprocess.run([sys.executable, '-m', 'phobos_elevator_ros.nodes.'
                               'dynamics_node'], capture_output=True, text=True, timeout=120)
        states = tool.received(JointState, '/elevator/joint_states')
        done = first.finish(120.0, tool)
    launchers = {n for n in seen if n.startswith(ifc.LAUNCHER_PREFIX)}
    assert len(launchers) == 1 and seen - launchers == stack, seen
    lines = second.stderr.strip().splitlines()
    assert second.returncode == 2 and len(lines) == 1, second.stderr[-3000:]
    assert lines[0].startswith('phobos-elevator: error: ROS_DOMAIN_ID = ')
    assert 'another elevator graph' in lines[0]
    assert not (tmp_path / 'b').exists()
    assert lone.returncode == 2, lone.stderr[-3000:]
    assert 'error: ROS_DOMAIN_ID' in lone.stderr and 'another elevator graph' in lone.stderr
    # the first run never saw the others: its own scenario, one termination, all its states
    assert done.returncode == 0, done.stderr[-3000:]
    summary = bag_summary(tmp_path / 'a')
    assert summary['scenario'] == 'classical-ascent'
    assert summary['termination']['reason'] == 'completed'
    assert summary['l1_m']['final'] == pytest.approx(3000.0, abs=1e-6)
    assert [t.message for t in _terminations(tmp_path / 'a')] == ['completed']
    assert len(states) == 101


def test_a_graph_of_this_host_is_refused_at_once_without_discovery(tmp_path):
    # the domain's lock held here (as a running launch or lone node holds it): both are
    # refused before they open the domain at all, however slow discovery is
    from phobos_elevator_ros.nodes import domain_lock
    with domain_lock.held():
        second = subprocess.run([*TOOL, 'launch', 'classical-descent', '--bag',
                                 str(tmp_path / 'b')], capture_output=True, text=True,
                                timeout=120)
        lone = subprocess.run([sys.executable, '-m', 'phobos_elevator_ros.nodes.'
                               'dynamics_node'], capture_output=True, text=True, timeout=120)
    holder = f'(process {os.getpid()} on this host holds '
    lines = second.stderr.strip().splitlines()
    assert second.returncode == 2 and len(lines) == 1, second.stderr[-3000:]
    assert lines[0].startswith('phobos-elevator: error: ROS_DOMAIN_ID = ') and holder in lines[0]
    assert not (tmp_path / 'b').exists()
    assert lone.returncode == 2 and holder in lone.stderr, lone.stderr[-3000:]


def test_a_lone_dynamics_node_exits_when_its_run_ends(tmp_path):
    from diagnostic_msgs.msg import DiagnosticStatus
    # no controller: the run ends by command_timeout, a failure (exit 1), and the node exits
    # once its termination is acknowledged by this tool's reader
    with UserTool() as tool:
        ends = tool.received(DiagnosticStatus, ifc.TERMINATION, qos_profile(ifc.LATCHED))
        lone = subprocess.run([sys.executable, '-m', 'phobos_elevator_ros.nodes.'
                               'dynamics_node', '--ros-args', '-p', 'command_timeout_s:=2.0'],
                              capture_output=True, text=True, timeout=120)
        tool.wait(lambda: ends, what='the termination')
    assert lone.returncode == 1, lone.stderr[-3000:]
    assert 'run ended: command_timeout' in lone.stderr
    assert [m.message for m in ends] == ['command_timeout']


def test_an_intruding_clock_mid_run_ends_the_run_with_graph_conflict(tmp_path):
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    with UserTool() as tool, Launch(tmp_path / 'bag', 'classical-ascent', *SLOWER,
                                    '--wait-for-subscribers', '1') as graph:
        states = tool.received(JointState, '/elevator/joint_states')
        graph.wait_until(lambda: any(m.header.stamp.sec > 0 for m in states), 60.0,
                         'the run to get under way', tool)
        tool.node.create_publisher(Clock, '/clock', 10)       # a second /clock owner
        done = graph.finish(120.0, tool)
    assert done.returncode == 1, done.stderr[-3000:]
    assert 'graph_conflict' in done.stdout
    run = read_run(tmp_path / 'bag')
    assert run['termination']['reason'] == 'graph_conflict'
    assert '/clock has 2 publishers' in run['termination']['detail']
    assert float(run['termination']['t_s']) < 199_980.0          # it ended early
    assert (tmp_path / 'bag' / 'metadata.yaml').is_file()


def test_a_start_that_never_comes_ends_with_startup_timeout(tmp_path):
    # --no-controller waits for one more reader of the joint states: the user's controller
    done = launch(tmp_path / 'bag', 'classical-ascent', '--no-controller',
                  '--set', 'startup_timeout_s=3.0', timeout=120)
    assert done.returncode == 1, done.stderr[-3000:]
    assert 'startup_timeout' in done.stderr
    assert '0 of 1 more readers' in done.stderr
    assert [t.message for t in _terminations(tmp_path / 'bag')] == ['startup_timeout']


def test_a_plain_volatile_publisher_reaches_the_dynamics_node(tmp_path):
    from diagnostic_msgs.msg import DiagnosticStatus
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool
    with UserTool('plain_user') as user:
        # what `ros2 topic pub /elevator/maneuver_complete std_msgs/msg/Bool` creates: volatile
        pub = user.node.create_publisher(Bool, ifc.MANEUVER_COMPLETE, 10)
        user.received(JointState, ifc.JOINT_STATES, 10)     # the reader the run waits for
        ended = user.received(DiagnosticStatus, ifc.TERMINATION, qos_profile(ifc.LATCHED))

        sent = []

        def complete():
            # once the dynamics and the recorder read the topic, and again until the run ends:
            # a match on this side does not say theirs has matched (the pass waits on the end)
            readers = {i.node_name for i in
                       user.node.get_subscriptions_info_by_topic(ifc.MANEUVER_COMPLETE)}
            if not ended and {ifc.DYNAMICS_NODE, ifc.RECORDER_NODE} <= readers:
                pub.publish(Bool(data=True))
                sent.append(True)
        user.node.create_timer(0.2, complete)
        with user.spinning():
            done = launch(tmp_path / 'bag', 'classical-ascent', '--no-controller', timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    run = read_run(tmp_path / 'bag')
    assert run['termination']['reason'] == 'completed'
    recorded = [msg.data for *_, msg in read_messages(tmp_path / 'bag',
                                                      ['/elevator/maneuver_complete'])]
    # what the user sent, as sent: some of the completions (the run ends at the first it takes)
    assert recorded and set(recorded) == {True} and len(recorded) <= len(sent)


def _children(pid):
    found = []
    for stat in Path('/proc').glob('[0-9]*/stat'):
        try:
            fields = stat.read_text().rsplit(')', 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def _node_children(pid):
    """Return the children of `pid` that run a node of the package (exec'd: own command line)."""
    found = []
    for child in _children(pid):
        try:
            cmdline = Path(f'/proc/{child}/cmdline').read_bytes()
        except OSError:
            continue
        if b'phobos_elevator_ros.nodes.' in cmdline or b'lib/phobos_elevator_ros/' in cmdline:
            found.append(child)
    return found


def _discovery_range(pid):
    environ = Path(f'/proc/{pid}/environ').read_bytes().split(b'\0')
    values = [e.split(b'=', 1)[1].decode() for e in environ
              if e.startswith(b'ROS_AUTOMATIC_DISCOVERY_RANGE=')]
    return values[0] if values else None


def test_every_node_process_discovers_on_this_host_only(tmp_path):
    from sensor_msgs.msg import JointState
    env = {**os.environ, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}    # the user's shell
    with Launch(tmp_path / 'bag', 'classical-ascent', *SHORT_CLASSICAL, '--processes',
                '--wait-for-subscribers', '1', env=env) as graph, UserTool() as tool:
        # a child's environment is its own once it has exec'd its node (before, between fork
        # and exec, /proc shows the launcher's): wait for the node command lines
        graph.wait_until(lambda: len(_node_children(graph.pid)) >= 3, 60.0,
                         'the node processes', tool)
        ranges = {child: _discovery_range(child) for child in _node_children(graph.pid)}
        tool.received(JointState, '/elevator/joint_states')
        done = graph.finish(120.0, tool)
    assert done.returncode == 0, done.stderr[-3000:]
    assert len(ranges) >= 3 and set(ranges.values()) == {'LOCALHOST'}, ranges
