"""One run per graph, provoked for real: a second graph on the same ROS domain is refused at start
(launch and a lone dynamics node) and an intruder mid-run ends the run; a start that never comes
is bounded; a user's plain volatile publisher reaches the dynamics node; every node process runs
with localhost-only discovery."""

import os
from pathlib import Path
import subprocess
import sys
import textwrap
import time

import pytest
import rclpy
import rclpy.context
import rclpy.executors

from graph_helpers import launch, SHORT_CLASSICAL, TOOL
from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.bag.reader import read_messages
from phobos_elevator_ros.bag_summary import bag_summary, read_run

SLOWER = ('--set', 'telemetry_rate_hz=0.1', '--set', 'control_rate_hz=0.1')   # ~20,000 periods


class UserTool:
    """A plain rclpy node in the test process, as a user's tool on the same domain."""

    def __init__(self, name='user_tool'):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def wait(self, condition, timeout=60.0, what='the condition'):
        deadline = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < deadline, f'timed out waiting for {what}'
            self.executor.spin_once(timeout_sec=0.05)

    def close(self):
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)


def _start(bag, *args, env=None):
    """`launch ... --bag BAG` in its own process, its output into files beside the bag."""
    out = open(f'{bag}.stdout', 'w+')
    err = open(f'{bag}.stderr', 'w+')
    proc = subprocess.Popen([*TOOL, 'launch', *args, '--bag', str(bag)], text=True,
                            stdout=out, stderr=err, env=env)
    proc.outputs = (out, err)
    return proc


def _finish(proc, tool, timeout=120):
    """Spin the user's tool until the launch ends; its (stdout, stderr)."""
    try:
        tool.wait(lambda: proc.poll() is not None, timeout=timeout, what='the launch to end')
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    texts = []
    for stream in proc.outputs:
        stream.seek(0)
        texts.append(stream.read())
        stream.close()
    return tuple(texts)


def _terminations(bag):
    return [msg for *_, msg in read_messages(bag, ['/elevator/termination'])]


def test_a_second_graph_on_the_domain_is_refused_and_the_first_runs_on(tmp_path):
    from sensor_msgs.msg import JointState
    tool = UserTool()
    first = _start(tmp_path / 'a', 'classical-ascent', *SHORT_CLASSICAL,
                   '--wait-for-subscribers', '1')
    try:
        # the first graph is up, waiting for this tool before it starts; its nodes say whose
        # they are next to other graphs'
        stack = {'phobos_recorder', 'phobos_elevator_dynamics', 'phobos_climber_controller'}
        tool.wait(lambda: stack <= set(tool.node.get_node_names()), what='the first graph')
        seen = set(tool.node.get_node_names()) - {'user_tool'}
        second = subprocess.run([*TOOL, 'launch', 'classical-descent', '--bag',
                                 str(tmp_path / 'b')], capture_output=True, text=True,
                                timeout=120)
        lone = subprocess.run([sys.executable, '-m', 'phobos_elevator_ros.nodes.'
                               'elevator_dynamics'], capture_output=True, text=True, timeout=120)
        states = []
        tool.node.create_subscription(JointState, '/elevator/joint_states',
                                      lambda m: states.append(m), 100)
        out, err = _finish(first, tool)
    finally:
        tool.close()
        if first.poll() is None:
            first.kill()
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
    assert first.returncode == 0, err[-3000:]
    summary = bag_summary(tmp_path / 'a')
    assert summary['scenario'] == 'classical-ascent'
    assert summary['termination']['reason'] == 'completed'
    assert summary['l1_m']['final'] == pytest.approx(3000.0, abs=1e-6)
    assert [t.message for t in _terminations(tmp_path / 'a')] == ['completed']
    assert len(states) == 101


def test_an_intruding_clock_mid_run_ends_the_run_with_graph_conflict(tmp_path):
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    tool = UserTool()
    states = []
    tool.node.create_subscription(JointState, '/elevator/joint_states',
                                  lambda m: states.append(m.header.stamp.sec), 100)
    proc = _start(tmp_path / 'bag', 'classical-ascent', *SLOWER, '--wait-for-subscribers', '1')
    try:
        tool.wait(lambda: any(s > 0 for s in states), what='the run to get under way')
        tool.node.create_publisher(Clock, '/clock', 10)       # a second /clock owner
        out, err = _finish(proc, tool)
    finally:
        tool.close()
    assert proc.returncode == 1, err[-3000:]
    assert 'graph_conflict' in out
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


VOLATILE_COMPLETER = textwrap.dedent('''
    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Bool

    from phobos_elevator_ros import interfaces as ifc

    rclpy.init()
    node = Node('plain_user')
    # what `ros2 topic pub /elevator/maneuver_complete std_msgs/msg/Bool` creates: volatile
    pub = node.create_publisher(Bool, '/elevator/maneuver_complete', 10)
    node.create_subscription(JointState, '/elevator/joint_states', lambda m: None, 10)
    sent = False
    while rclpy.ok() and not sent:
        rclpy.spin_once(node, timeout_sec=0.05)
        readers = {i.node_name for i in node.get_subscriptions_info_by_topic(
            '/elevator/maneuver_complete')}
        if {ifc.DYNAMICS_NODE, ifc.RECORDER_NODE} <= readers and pub.get_subscription_count() >= 2:
            pub.publish(Bool(data=True))
            sent = True
    for _ in range(40):
        rclpy.spin_once(node, timeout_sec=0.05)
''')


def test_a_plain_volatile_publisher_reaches_the_dynamics_node(tmp_path):
    script = tmp_path / 'plain_user.py'
    script.write_text(VOLATILE_COMPLETER)
    user = subprocess.Popen([sys.executable, str(script)], env=os.environ.copy(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        done = launch(tmp_path / 'bag', 'classical-ascent', '--no-controller', timeout=120)
    finally:
        user.kill()
    assert done.returncode == 0, done.stderr[-3000:]
    run = read_run(tmp_path / 'bag')
    assert run['termination']['reason'] == 'completed'
    recorded = [msg.data for *_, msg in read_messages(tmp_path / 'bag',
                                                      ['/elevator/maneuver_complete'])]
    assert True in recorded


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


def _discovery_range(pid):
    environ = Path(f'/proc/{pid}/environ').read_bytes().split(b'\0')
    values = [e.split(b'=', 1)[1].decode() for e in environ
              if e.startswith(b'ROS_AUTOMATIC_DISCOVERY_RANGE=')]
    return values[0] if values else None


def test_every_node_process_discovers_on_this_host_only(tmp_path):
    from sensor_msgs.msg import JointState
    env = {**os.environ, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}    # the user's shell
    proc = _start(tmp_path / 'bag', 'classical-ascent', *SHORT_CLASSICAL, '--processes',
                  '--wait-for-subscribers', '1', env=env)
    tool = UserTool()
    try:
        tool.wait(lambda: len(_children(proc.pid)) >= 3, what='the node processes')
        ranges = {child: _discovery_range(child) for child in _children(proc.pid)}
        tool.node.create_subscription(JointState, '/elevator/joint_states', lambda m: None, 100)
        out, err = _finish(proc, tool)
    finally:
        tool.close()
    assert proc.returncode == 0, err[-3000:]
    assert len(ranges) >= 3 and set(ranges.values()) == {'LOCALHOST'}, ranges
