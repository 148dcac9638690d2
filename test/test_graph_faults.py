"""Faults in a running graph, provoked for real.

A controller that dies, a controller that sends malformed, jumping or stale commands, a slack
segment. Each ends in a diagnostic and an intact bag.
"""

import math
import subprocess

from graph_helpers import (
    example_process,
    Launch,
    launch,
    raw_messages,
    ScriptedController,
    UserTool,
)
from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.bag.reader import read_messages
from phobos_elevator_ros.bag.summary import read_run
from phobos_elevator_ros.nodes import conversions as conv
import pytest
from sensor_msgs.msg import JointState


def diagnostics(bag):
    return [msg.status[0] for topic, _, _, _, msg in read_messages(bag, ['/diagnostics'])]


def level(status) -> int:
    return status.level[0] if isinstance(status.level, bytes) else status.level


def test_a_controller_that_dies_ends_the_run_cleanly(tmp_path):
    overrides = ['--set', 'command_timeout_s=2.0']
    bag = tmp_path / 'bag'
    with UserTool('progress_watch') as tool, \
            example_process(tmp_path / 'controller.log', 'external_controller.py',
                            '--scenario', 'classical-ascent', *overrides) as controller, \
            Launch(bag, 'classical-ascent', '--no-controller', '--processes',
                   *overrides) as graph:
        states = tool.received(JointState, ifc.JOINT_STATES)
        # kill the controller once the run is under way: sim time has moved past 0
        graph.wait_until(lambda: any(m.header.stamp.sec > 0 for m in states), 60.0,
                         'the run to get going', tool)
        controller.kill()
        done = graph.finish(90.0)
    assert done.returncode == 1, done.stderr[-2000:]
    assert 'command_timeout' in done.stdout
    run = read_run(bag)
    assert run['termination']['reason'] == 'command_timeout'
    end = run['termination']
    # it ended at the state it awaited a command for, command_timeout_s (2 s) of wall time on
    t_s = float(end['t_s'])
    assert t_s == run['series']['t_s'][-1] > 0.0
    assert f't = {t_s:.3f} s within 2 s of wall time' in end['detail'], end['detail']
    assert len(run['series']['t_s']) == int(run['termination']['joint_states'])
    assert any(level(s) == 2 and 'no reel command' in s.message for s in diagnostics(bag))
    left = subprocess.run(['pgrep', '-f', str(bag)], capture_output=True, text=True)
    assert left.stdout.strip() == '', 'graph processes left running'


def _malformed(index):
    """Period k's command of the law, spoilt as the k-th malformed command."""
    def spoil(controller, t_ns):
        command = controller.command(t_ns)
        if index == 1:
            command.points[1].positions[0] = math.nan
        elif index == 2:
            command.joint_names = ['tether2_length']
        else:
            command.points[1].velocities[0] = 50.0
        return [command]
    return spoil


def test_malformed_commands_are_rejected_and_the_last_valid_one_held(tmp_path):
    values = {'reel_target_m': 2000.0, 'start_time_s': 300.0}
    overrides = [arg for k, v in values.items() for arg in ('--set', f'{k}={v}')]
    with ScriptedController('classical-ascent', values, {k: _malformed(k) for k in (1, 2, 3)},
                            name='half_finished_controller') as controller, \
            controller.spinning():
        done = launch(tmp_path / 'bag', 'classical-ascent', '--no-controller', *overrides,
                      timeout=120)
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
    from phobos_elevator_ros.bag.summary import bag_summary
    from phobos_elevator_ros.core import scenario
    from phobos_elevator_ros.core.run import simulate
    bag_sum = bag_summary(tmp_path / 'bag')
    core = simulate(scenario.load('hovering-ascent', {'reel_target_m': 20000.0})).summary
    assert bag_sum['slack_events'] == core['slack_events'] == 1
    assert bag_sum['tension2_N']['min'] < 0.0 < min(run['series']['tension2_N'])
    for key in ('theta1_rad', 'theta2_rad', 'tension1_N', 'tension2_N'):
        for stat in ('min', 'max'):
            assert bag_sum[key][stat] == pytest.approx(core[key][stat], rel=1e-5, abs=1e-9), \
                (key, stat)
    assert bag_sum['termination']['reason'] == core['termination']['reason'] == 'completed'
    assert bag_sum['solver']['rhs_evals'] == int(run['termination']['rhs_evals']) > 0


def _jumping(k):
    """Period k's command: one that jumps, is too fast, runs past the station.

    Lists an instant twice (k = 1 to 4), or a stale copy (stamp 0) before the law's command (k =
    5).
    """
    def commands(controller, t_ns):
        s = t_ns / 1e9
        bad = {1: [(s, 10.0 + 1e6, 0.0, 0.0), (s + 60.0, 10.0 + 1e6, 0.0, 0.0)],  # a jump
               2: [(s, 10.0, 0.0, 0.0), (s + 600.0, 200e3, 0.0, 0.0)],   # 625 m/s between
               3: [(s, 10.0, 0.0, 0.0), (s + 1e5, 150e3, 0.0, 0.0)],     # past the station
               4: [(s, 10.0, 0.0, 0.0), (s, 20.0, 0.0, 0.0), (s + 60.0, 20.0, 0.0, 0.0)]}
        if k in bad:
            return [conv.reel_command(t_ns, ifc.TETHER1_LENGTH, bad[k])]
        stale = controller.command(t_ns)      # a command without a header: stamp 0, long past
        stale.header.stamp = conv.to_time(0)
        return [stale, controller.command(t_ns)]
    return commands


def test_commands_that_jump_or_come_stale_are_rejected_with_a_reason(tmp_path):
    values = {'reel_target_m': 2000.0, 'start_time_s': 600.0}
    overrides = [arg for k, v in values.items() for arg in ('--set', f'{k}={v}')]
    with ScriptedController('classical-ascent', values, {k: _jumping(k) for k in range(1, 6)},
                            name='jumping_controller') as controller, controller.spinning():
        done = launch(tmp_path / 'bag', 'classical-ascent', '--no-controller', *overrides,
                      timeout=120)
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
