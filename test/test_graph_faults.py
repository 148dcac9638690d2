"""Faults in a running graph, provoked for real: a controller that dies, a controller that sends
malformed, jumping or stale commands, a slack segment. Each ends in a diagnostic and an intact
bag."""

import os
from pathlib import Path
import subprocess
import sys
import textwrap
import time

import pytest

from graph_helpers import launch, raw_messages, TOOL
from phobos_elevator_ros.bag.reader import read_messages
from phobos_elevator_ros.bag_summary import read_run

EXAMPLES = Path(__file__).resolve().parent.parent / 'examples'


def diagnostics(bag):
    return [msg.status[0] for topic, _, _, _, msg in read_messages(bag, ['/diagnostics'])]


def level(status) -> int:
    return status.level[0] if isinstance(status.level, bytes) else status.level


def wait_for_progress(timeout: float) -> None:
    """Watch the joint states like a user's tool until sim time has moved past 0."""
    import rclpy
    import rclpy.context
    import rclpy.executors
    from sensor_msgs.msg import JointState
    context = rclpy.context.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node('progress_watch', context=context)
        executor = rclpy.executors.SingleThreadedExecutor(context=context)
        executor.add_node(node)
        seen = []
        node.create_subscription(JointState, '/elevator/joint_states',
                                 lambda m: seen.append(m.header.stamp.sec), 100)
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and not any(s > 0 for s in seen):
            executor.spin_once(timeout_sec=0.05)
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    assert any(s > 0 for s in seen), 'the run never got going'


def test_a_controller_that_dies_ends_the_run_cleanly(tmp_path):
    overrides = ['--set', 'command_timeout_s=2.0']
    controller = subprocess.Popen([sys.executable, str(EXAMPLES / 'external_controller.py'),
                                   '--scenario', 'classical-ascent', *overrides],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    graph = subprocess.Popen([*TOOL, 'launch', 'classical-ascent', '--no-controller',
                              '--processes', *overrides, '--bag', str(tmp_path / 'bag')],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    bag = tmp_path / 'bag'
    try:
        wait_for_progress(60.0)           # kill the controller once the run is under way
        controller.kill()
        out, err = graph.communicate(timeout=90)
    finally:
        controller.kill()
        graph.kill()
    assert graph.returncode == 1, err[-2000:]
    assert 'command_timeout' in out
    run = read_run(bag)
    assert run['termination']['reason'] == 'command_timeout'
    assert float(run['termination']['t_s']) > 0.0
    assert len(run['series']['t_s']) == int(run['termination']['joint_states'])
    assert any(level(s) == 2 and 'no reel command' in s.message for s in diagnostics(bag))
    left = subprocess.run(['pgrep', '-f', str(bag)], capture_output=True, text=True)
    assert left.stdout.strip() == '', 'graph processes left running'


BAD_CONTROLLER = textwrap.dedent('''
    import math, sys
    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from phobos_elevator_ros import conversions as conv, interfaces as ifc
    from phobos_elevator_ros.core import scenario, simulation

    sc = scenario.load('classical-ascent', {'reel_target_m': 2000.0, 'start_time_s': 300.0})
    _, law = simulation.build_elevator(sc)
    period = sc.control_period_ns
    rclpy.init()
    node = Node('half_finished_controller')
    pub = node.create_publisher(type(conv.reel_command(0, 'x', [(0, 1, 0, 0)])),
                                ifc.REEL_COMMAND, ifc.RELIABLE)

    def answer(msg):
        t = conv.to_ns(msg.header.stamp)
        if t % period:
            return
        k = t // period
        cmd = conv.reel_command(t, ifc.TETHER1_LENGTH, law.command_points(t / 1e9,
                                                                          (t + period) / 1e9))
        if k == 1:
            cmd.points[1].positions[0] = math.nan
        elif k == 2:
            cmd.joint_names = ['tether2_length']
        elif k == 3:
            cmd.points[1].velocities[0] = 50.0
        elif t / 1e9 >= law.t_end:
            from std_msgs.msg import Bool
            done.publish(Bool(data=True))
            return
        pub.publish(cmd)

    from std_msgs.msg import Bool
    done = node.create_publisher(Bool, ifc.MANEUVER_COMPLETE, ifc.LATCHED)
    node.create_subscription(JointState, ifc.JOINT_STATES, answer, ifc.RELIABLE)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
''')


def test_malformed_commands_are_rejected_and_the_last_valid_one_held(tmp_path):
    script = tmp_path / 'bad_controller.py'
    script.write_text(BAD_CONTROLLER)
    overrides = ['--set', 'reel_target_m=2000.0', '--set', 'start_time_s=300.0']
    controller = subprocess.Popen([sys.executable, str(script)], env=os.environ.copy(),
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        done = launch(tmp_path / 'bag', 'classical-ascent', '--no-controller', *overrides,
                      timeout=120)
    finally:
        controller.kill()
    assert done.returncode == 0, done.stderr[-3000:]
    run = read_run(tmp_path / 'bag')
    assert run['termination']['reason'] == 'completed'
    assert int(run['termination']['rejected_commands']) == 3
    rejected = [s.message for s in diagnostics(tmp_path / 'bag')
                if s.name == 'elevator_dynamics/reel_command']
    assert len(rejected) == 3
    assert 'non-finite' in rejected[0]
    assert 'joint_names' in rejected[1]
    assert 'max_reel_speed_mps' in rejected[2]
    series = run['series']
    # held through the rejected periods (before the manoeuvre starts at 300 s) ...
    assert set(series['l1_m'][series['t_s'] <= 240.0]) == {10.0}
    # ... and driven to the target afterwards
    assert series['l1_m'][-1] == pytest.approx(2000.0, abs=1e-6)


def test_a_slack_segment_is_an_error_diagnostic_with_time_and_segment(tmp_path):
    # the paper's hovering start: the ramp asks more than the net pull, segment 2 goes slack
    done = launch(tmp_path / 'bag', 'hovering-ascent', '--set', 'reel_target_m=20000.0')
    assert done.returncode == 0, done.stderr[-3000:]
    slack = [s for s in diagnostics(tmp_path / 'bag') if s.message == 'slack segment 2']
    assert len(slack) == 1
    values = {kv.key: kv.value for kv in slack[0].values}
    assert level(slack[0]) == 2
    assert float(values['t_s']) < 1.0 and values['segment'] == '2'
    run = read_run(tmp_path / 'bag')
    assert run['termination']['reason'] == 'completed'          # on_slack: continue
    assert int(run['termination']['slack_events']) == 1
    assert raw_messages(tmp_path / 'bag', '/elevator/termination')
    # the bag's summary tells what the core tells, the slack between samples included (the
    # graph restarts its integration every control period: extremes agree to 1e-5)
    from phobos_elevator_ros.bag_summary import bag_summary
    from phobos_elevator_ros.core import scenario, simulation
    bag_sum = bag_summary(tmp_path / 'bag')
    core = simulation.run(scenario.load('hovering-ascent', {'reel_target_m': 20000.0})).summary
    assert bag_sum['slack_events'] == core['slack_events'] == 1
    assert bag_sum['tension2_N']['min'] < 0.0 < min(run['series']['tension2_N'])
    for key in ('theta1_rad', 'theta2_rad', 'tension1_N', 'tension2_N'):
        for stat in ('min', 'max'):
            assert bag_sum[key][stat] == pytest.approx(core[key][stat], rel=1e-5, abs=1e-9), \
                (key, stat)
    assert bag_sum['termination']['reason'] == core['termination']['reason'] == 'completed'
    assert bag_sum['solver']['rhs_evals'] == int(run['termination']['rhs_evals']) > 0


JUMPING_CONTROLLER = textwrap.dedent('''
    import rclpy
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from phobos_elevator_ros import conversions as conv, interfaces as ifc
    from phobos_elevator_ros.core import scenario, simulation

    sc = scenario.load('classical-ascent', {'reel_target_m': 2000.0, 'start_time_s': 600.0})
    _, law = simulation.build_elevator(sc)
    period = sc.control_period_ns
    rclpy.init()
    node = Node('jumping_controller')
    pub = node.create_publisher(type(conv.reel_command(0, 'x', [(0, 1, 0, 0)])),
                                ifc.REEL_COMMAND, ifc.RELIABLE)

    def answer(msg):
        t = conv.to_ns(msg.header.stamp)
        if t % period:
            return
        k, s = t // period, t / 1e9
        good = law.command_points(s, s + period / 1e9)
        bad = {1: [(s, 10.0 + 1e6, 0.0, 0.0), (s + 60.0, 10.0 + 1e6, 0.0, 0.0)],  # a jump
               2: [(s, 10.0, 0.0, 0.0), (s + 600.0, 200e3, 0.0, 0.0)],   # 625 m/s between
               3: [(s, 10.0, 0.0, 0.0), (s + 1e5, 150e3, 0.0, 0.0)],     # past the station
               4: [(s, 10.0, 0.0, 0.0), (s, 20.0, 0.0, 0.0), (s + 60.0, 20.0, 0.0, 0.0)]}
        if k in bad:
            pub.publish(conv.reel_command(t, ifc.TETHER1_LENGTH, bad[k]))
            return
        if k == 5:       # a command without a header first: stamp 0, long past
            stale = conv.reel_command(t, ifc.TETHER1_LENGTH, good)
            stale.header.stamp = conv.to_time(0)
            pub.publish(stale)
        if s >= law.t_end:
            from std_msgs.msg import Bool
            done.publish(Bool(data=True))
            return
        pub.publish(conv.reel_command(t, ifc.TETHER1_LENGTH, good))

    from std_msgs.msg import Bool
    done = node.create_publisher(Bool, ifc.MANEUVER_COMPLETE, ifc.LATCHED)
    node.create_subscription(JointState, ifc.JOINT_STATES, answer, ifc.RELIABLE)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
''')


def test_commands_that_jump_or_come_stale_are_rejected_with_a_reason(tmp_path):
    script = tmp_path / 'jumping_controller.py'
    script.write_text(JUMPING_CONTROLLER)
    overrides = ['--set', 'reel_target_m=2000.0', '--set', 'start_time_s=600.0']
    controller = subprocess.Popen([sys.executable, str(script)], env=os.environ.copy(),
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        done = launch(tmp_path / 'bag', 'classical-ascent', '--no-controller', *overrides,
                      timeout=120)
    finally:
        controller.kill()
    assert done.returncode == 0, done.stderr[-3000:]
    run = read_run(tmp_path / 'bag')
    assert run['termination']['reason'] == 'completed'
    rejected = [s for s in diagnostics(tmp_path / 'bag')
                if s.name == 'elevator_dynamics/reel_command']
    assert all(level(s) == 1 for s in rejected)                     # WARN
    reasons = [s.message for s in rejected]
    assert len(reasons) == 5 == int(run['termination']['rejected_commands'])
    assert 'does not continue the current length' in reasons[0]
    assert 'max_reel_speed_mps' in reasons[1]
    assert 'total_length_m' in reasons[2]
    assert 'same instant' in reasons[3]
    assert reasons[4] == 'rejected: stale command: stamp 0 ns, expected 300000000000 ns'
    stale = {kv.key: kv.value for kv in rejected[4].values}
    assert stale['stamp_ns'] == '0'
    # nothing rejected was integrated: the climber waited at the anchor, then climbed
    series = run['series']
    assert set(series['l1_m'][series['t_s'] <= 600.0]) == {10.0}
    assert series['l1_m'][-1] == pytest.approx(2000.0, abs=1e-6)
