"""The whole graph through `phobos-elevator launch`, real nodes in separate processes, real DDS.

A user's subscriber sees the documented topics, the bag reads back with two independent
readers and agrees with the core, lockstep is deterministic, a release flies like the core.
The shortened classical ascent most of them read is conftest's `classical_run`.
"""

import json

from graph_helpers import Launch, launch, raw_messages, SHORT_CLASSICAL, UserTool
import numpy as np
from phobos_elevator_ros.bag.summary import bag_summary, read_run
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.run import simulate
import pytest

JOINTS = ['tether1_angle', 'tether2_angle', 'tether1_length', 'tether2_length']


def test_launch_completes_and_prints_the_summary(classical_run):
    done, bag, _ = classical_run
    assert done.returncode == 0, done.stderr[-3000:]
    assert 'completed' in done.stdout
    summary = json.loads((bag / 'summary.json').read_text())
    assert summary['termination']['reason'] == 'completed'
    assert summary['l1_m']['final'] == pytest.approx(3000.0, abs=1e-9)


def test_a_users_subscriber_sees_the_documented_topics(classical_run):
    _, _, seen = classical_run
    states, clocks, diags = seen['states'], seen['clock'], seen['diagnostics']
    # the run waited for this tool (--wait-for-subscribers 1) to read the (reliable) states:
    # it saw every one; its best-effort /clock reader is promised no count, only what it gets
    assert len(states) == 101 and diags
    for msg in states:
        assert list(msg.name) == JOINTS
        assert msg.header.frame_id == 'phobos_fixed'
        stamp_ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        assert stamp_ns % (60 * 10**9) == 0          # telemetry every 60 s of sim time
        th1, th2, l1, l2 = msg.position
        assert abs(th1) < 0.5 and abs(th2) < 0.5        # radians
        assert 10.0 - 1e-9 <= l1 <= 3000.0 + 1e-9       # metres
        assert l1 + l2 == pytest.approx(100e3)
        assert 0.0 <= msg.velocity[2] <= 0.5 + 1e-9     # m/s
        assert 0.5 < msg.effort[2] < 3.0 and 0.5 < msg.effort[3] < 3.0   # newtons
    stamps = [m.header.stamp.sec for m in states]
    assert stamps == sorted(stamps)
    ticks = [c.clock.sec + c.clock.nanosec * 1e-9 for c in clocks]
    assert ticks == sorted(ticks) and set(ticks) <= {float(s) for s in stamps}
    statuses = [d.status[0] for d in diags]
    assert {s.name for s in statuses} == {'elevator_dynamics'}
    assert all(s.level == b'\x00' for s in statuses)          # OK throughout
    assert {kv.key for kv in statuses[0].values} >= {'t_s', 'tension1_N', 'tension2_N'}
    assert statuses[-1].message == 'manoeuvre complete'


def test_bag_reads_back_with_two_independent_readers(classical_run):
    from mcap_ros2.reader import read_ros2_messages
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import get_typestore, Stores
    import yaml
    _, bag, _ = classical_run
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    recorded = {t['topic_metadata']['name']: t['message_count']
                for t in meta['topics_with_message_count']}
    for topic in ('/clock', '/elevator/joint_states', '/elevator/positions', '/diagnostics',
                  '/elevator/reel_command', '/elevator/maneuver_complete',
                  '/elevator/termination', '/elevator/scenario'):
        assert recorded.get(topic, 0) > 0, topic
    term = read_run(bag)['termination']
    # the dynamics node counts what it published: the bag holds every message
    assert recorded['/elevator/joint_states'] == int(term['joint_states'])
    assert recorded['/clock'] == int(term['clock'])
    assert recorded['/elevator/positions'] == recorded['/elevator/joint_states']
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        count = 0
        for connection, _, data in reader.messages():
            msg = reader.deserialize(data, connection.msgtype)
            count += 1
            if connection.topic == '/elevator/joint_states':
                assert list(msg.name) == JOINTS
    assert count == meta['message_count'] == sum(recorded.values())
    decoded = list(read_ros2_messages(str(next(bag.glob('*.mcap')))))
    assert len(decoded) == count
    # stamped on reception in sim time, as the README says: publish time = log time
    assert all(m.publish_time_ns == m.log_time_ns for m in decoded)
    assert 0 < max(m.log_time_ns for m in decoded) < 10**15    # sim time, not wall time


def test_bag_summary_equals_the_core_at_the_same_instants(classical_run):
    _, bag, _ = classical_run
    run = read_run(bag)
    t = run['series']['t_s']
    s = scenario.load('classical-ascent', {'reel_target_m': 3000.0})
    _, law = simulation.build_elevator(s)
    core = simulate(s.with_values(hold_time_s=float(t[-1]) - law.t_end),
                          sample_times=list(t[1:]))
    assert np.array_equal(core.series['t_s'], t)
    # the graph integrates period by period through the sampled (quintic Hermite) reel
    # command, the core in one go through the exact law: they agree to integration accuracy
    for key, tol in (('theta1_rad', 1e-7), ('theta2_rad', 1e-7), ('l1_m', 1e-6),
                     ('tension1_N', 1e-7), ('tension2_N', 1e-7)):
        assert np.max(np.abs(core.series[key] - run['series'][key])) < tol, key
    bag_sum = bag_summary(bag)
    core_sum = core.summary          # extremes inside the steps, as the dynamics node reports
    for key in ('theta1_rad', 'theta2_rad', 'tension1_N', 'tension2_N'):
        for stat in ('min', 'max', 'final'):
            assert bag_sum[key][stat] == pytest.approx(core_sum[key][stat], abs=1e-7), key
    assert bag_sum['slack_events'] == core_sum['slack_events'] == 0
    assert bag_sum['l1_m'] == core_sum['l1_m']
    assert bag_sum['t_end_s'] == core_sum['t_end_s']


def test_lockstep_runs_give_identical_joint_state_payloads(tmp_path, classical_run):
    _, first_bag, _ = classical_run
    again = launch(tmp_path / 'again', 'classical-ascent', *SHORT_CLASSICAL)   # one process
    assert again.returncode == 0, again.stderr[-3000:]
    first = [data for _, data in raw_messages(first_bag, '/elevator/joint_states')]
    second = [data for _, data in raw_messages(tmp_path / 'again', '/elevator/joint_states')]
    assert len(first) == len(second) > 50
    assert first == second


@pytest.mark.parametrize('mode', [[], ['--processes']], ids=['one-process', 'processes'])
def test_a_release_flies_like_the_core(tmp_path, mode):
    overrides = ['--set', 'reel_speed_mps=10.0', '--set', 'ramp_time_s=5000.0',
                 '--set', 'reel_target_m=1450000.0', '--set', 'release_length_m=1450000.0']
    done = launch(tmp_path / 'bag', 'probe-release', *overrides, *mode, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    probe = read_run(tmp_path / 'bag')['probe']
    values = dict(scenario.parse_override(o) for o in overrides[1::2])
    core = simulate(scenario.load('probe-release', values))
    # eq. (36) release on the primary line at rest, circular flight: the release instant
    # (the graph's first control instant after the law's end) does not change the flight
    assert probe['outcome'] == core.summary['probe']['outcome'] == 'mars_impact'
    assert probe['time_of_flight_s'] == pytest.approx(core.summary['probe']['time_of_flight_s'],
                                                      rel=1e-6)
    assert probe['periapsis_altitude_km'] == pytest.approx(
        core.summary['probe']['periapsis_altitude_km'], abs=1e-3)
    odometry = raw_messages(tmp_path / 'bag', '/probe/odometry')
    assert len(odometry) > 5
    # lockstep includes the probe: the run ends at the first control instant after the
    # outcome, whether the propagator runs in the separation node's process or its own
    run = read_run(tmp_path / 'bag')
    release_s = 148800.0                  # the first control instant after the law's end
    end = float(run['termination']['t_s'])
    assert release_s + probe['time_of_flight_s'] <= end < release_s + probe[
        'time_of_flight_s'] + 600.0
    assert raw_messages(tmp_path / 'bag', '/probe/path')


def test_free_run_never_runs_ahead_of_the_real_time_factor(tmp_path):
    """free_run: a wall timer advances one telemetry period (60 s) every 60 s / 3000.

    6000 s of sim time take at least 2 s of wall time, seen in the publish times of the joint
    states.

    A timer call is never earlier than its slot, and each call is one period: between the
    calls publishing samples i < j at least (j - i - 1) periods of wall time pass, and one more
    for the time a call takes before it publishes. How much slower a busy machine runs is not
    promised, so there is no upper bound.
    """
    from sensor_msgs.msg import JointState
    factor, period_s = 3000.0, 60.0
    with UserTool() as tool, Launch(tmp_path / 'bag', 'classical-ascent', *SHORT_CLASSICAL,
                                    '--set', 'stepping=free_run',
                                    '--set', f'real_time_factor={factor}',
                                    '--wait-for-subscribers', '1') as graph:
        states = tool.received(JointState, '/elevator/joint_states', with_info=True)
        done = graph.finish(180.0, tool)
    assert done.returncode == 0, done.stderr[-3000:]
    run = read_run(tmp_path / 'bag')
    assert run['termination']['reason'] == 'completed'
    t = run['series']['t_s']
    assert t[-1] >= 5998.0
    assert np.all(np.diff(t) == 60.0)
    assert run['series']['l1_m'][-1] == pytest.approx(3000.0, abs=1e-6)
    # the tool was waited for: it saw every sample; the first (t = 0) is published at the
    # start, not by the timer
    assert len(states) == len(t)
    sim_s = [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m, _ in states[1:]]
    wall_s = [info['source_timestamp'] * 1e-9 for _, info in states[1:]]
    periods = (sim_s[-1] - sim_s[0]) / period_s
    assert periods >= 98
    assert wall_s[-1] - wall_s[0] >= (periods - 2) * period_s / factor, \
        (wall_s[-1] - wall_s[0], periods)


def test_a_manual_release_through_the_trigger_service(tmp_path):
    """`/separation/release` (std_srvs/Trigger) mid-run, in free run so that there is time.

    Called once the joint states show the end-mass reeled out past RELEASE_AFTER_M.
    """
    from sensor_msgs.msg import JointState
    from std_srvs.srv import Trigger
    release_after_m, target_m = 20000.0, 200000.0
    overrides = ['--set', f'reel_target_m={target_m}', '--set', 'reel_speed_mps=10.0',
                 '--set', 'ramp_time_s=5000.0', '--set', 'stepping=free_run',
                 '--set', 'real_time_factor=3000.0', '--set', 'probe_max_time_s=20000.0']
    with UserTool('operator') as tool, Launch(tmp_path / 'bag', 'hovering-ascent',
                                              *overrides) as graph:
        states = tool.received(JointState, '/elevator/joint_states')
        client = tool.node.create_client(Trigger, '/separation/release')
        graph.wait_until(lambda: any(m.position[3] >= release_after_m for m in states),
                         60.0, f'the end-mass reeled out past {release_after_m:g} m', tool)
        assert client.wait_for_service(timeout_sec=30.0)
        assert tool.call(client.call_async(Trigger.Request()), what='the release').success
        done = graph.finish(120.0, tool)
    assert done.returncode == 0, done.stderr[-3000:]
    run = read_run(tmp_path / 'bag')
    assert run['probe'] is not None and run['probe']['outcome'] == 'orbit'
    assert run['termination']['reason'] == 'completed'
    release = raw_messages(tmp_path / 'bag', '/elevator/release_state')
    assert len(release) == 1
    # released mid-reel: after the length seen, before the law's end, short of the target
    states = read_run(tmp_path / 'bag')['series']
    assert release_after_m <= states['l2_m'][-1] < target_m - 1.0


def test_the_bag_holds_the_scene_drawn_from_the_state(classical_run):
    """/elevator/markers at every sample.

    The rigid tether's two strips run anchor - m1 - m2 through /elevator/positions, coloured by the
    joint states' tensions.
    """
    from phobos_elevator_ros.bag.reader import read_messages
    from phobos_elevator_ros.nodes import markers
    _, bag, _ = classical_run
    s = scenario.load('classical-ascent')
    found = {'/elevator/markers': {}, '/elevator/positions': {}, '/elevator/joint_states': {}}
    for topic, _, _, _, msg in read_messages(bag, list(found)):
        stamp = (msg.markers[0] if topic == '/elevator/markers' else msg).header.stamp
        found[topic][stamp.sec * 10**9 + stamp.nanosec] = msg
    assert set(found['/elevator/markers']) == set(found['/elevator/joint_states'])
    for stamp, array in found['/elevator/markers'].items():
        scene = {(m.ns, m.id): m for m in array.markers}
        m1, m2 = [(p.position.x, p.position.y) for p in found['/elevator/positions'][stamp].poses]
        one, two = scene[('tether', 1)], scene[('tether', 2)]
        assert [(p.x, p.y) for p in one.points] == [(-s.anchor_radius_m, 0.0), m1]
        assert [(p.x, p.y) for p in two.points] == [m1, m2]
        t1, t2 = found['/elevator/joint_states'][stamp].effort[2:]
        np.testing.assert_allclose([(c.r, c.g, c.b) for c in one.colors + two.colors],
                                   [markers.tension_color(t, s.tether_breaking_load_N)
                                    for t in (t1, t1, t2, t2)], rtol=0, atol=1e-6)
        assert scene[('phobos', 0)].scale.x == 2 * s.anchor_radius_m
