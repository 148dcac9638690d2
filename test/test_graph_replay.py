"""`phobos-elevator replay` over real DDS: a subprocess replays a bag, this process listens.

Each replay run waits for this process's readers (--wait-for-subscribers 1: the replay
starts once the listener reads its topics and its publishers have matched the listener's
readers), so the bag's first message is received; no run is given a delay. Timing is read
from the replay's own stamps, the source timestamps DDS puts on each message as the replay
publishes it (its wall clock), not from when this process happens to take them.
Tolerances: each JointState gap within +-5 ms of the recorded gap / rate in the median and
+-60 ms at worst (the machine is shared: a scheduling hiccup of the replay shows up as one
late gap), the total span within 50 %; /clock at 40 Hz (median period 25 +- 5 ms), its values
advancing at rate x wall time (fitted slope 2.0 +- 0.3) from the bag's start time.
"""

import os
import signal
import subprocess
import sys

from builtin_interfaces.msg import Time
from graph_helpers import TOOL, UserTool
from phobos_elevator_ros import interfaces
from phobos_elevator_ros.bag.writer import Rosbag2McapWriter
from phobos_elevator_ros.core.errors import ConfigurationError
from phobos_elevator_ros.nodes.player import replay
from phobos_elevator_ros.nodes.qos import qos_profile
import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

LATCHED_TOPIC = '/phobos_test/replay_latched'
N_JOINTS = 50
JOINT_SPACING_NS = 20_000_000           # 20 ms of bag time between JointStates
N_CLOCK = 10                            # recorded /clock every 100 ms
BAG_START_NS = 1000 * 1_000_000_000     # the bag's first log time (sim time 1000 s)
JOINT_START_NS = BAG_START_NS + 10_000_000
RATE = 2.0
GAP_TOL_S = 0.060
MEDIAN_GAP_TOL_S = 0.005
SPAN_TOL = 0.50     # the pace is the median gap's to check; a busy machine bunches arrivals
TIMEOUT_S = 30.0

RELIABLE_SUB = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.VOLATILE)
BEST_EFFORT_SUB = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                             reliability=ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.VOLATILE)


def _joint_state(i):
    msg = JointState(name=list(interfaces.JOINTS),
                     position=[0.001 * i, -0.002 * i, 5.0 + i, 6.0],
                     velocity=[0.1, 0.2, 0.3, float(i)], effort=[0.0, 0.0, 1e3 + i, 2e3])
    t = JOINT_START_NS + i * JOINT_SPACING_NS
    msg.header.stamp = Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000)
    return msg


@pytest.fixture(scope='module')
def bag(tmp_path_factory):
    path = tmp_path_factory.mktemp('replay') / 'replay_bag'
    joints = [serialize_message(_joint_state(i)) for i in range(N_JOINTS)]
    with Rosbag2McapWriter(path) as writer:
        writer.add_topic(interfaces.CLOCK, 'rosgraph_msgs/msg/Clock',
                         [qos_profile(interfaces.CLOCK_QOS)])
        writer.add_topic(LATCHED_TOPIC, 'std_msgs/msg/String', [qos_profile(interfaces.LATCHED)])
        writer.add_topic(interfaces.JOINT_STATES, 'sensor_msgs/msg/JointState',
                         [qos_profile(interfaces.RELIABLE)])
        for k in range(N_CLOCK):
            t = BAG_START_NS + k * 100_000_000
            writer.write(interfaces.CLOCK, serialize_message(Clock(clock=Time(
                sec=t // 1_000_000_000, nanosec=t % 1_000_000_000))), t)
        writer.write(LATCHED_TOPIC, serialize_message(String(data='release armed')),
                     BAG_START_NS + 5_000_000)
        for i, raw in enumerate(joints):
            writer.write(interfaces.JOINT_STATES, raw, JOINT_START_NS + i * JOINT_SPACING_NS)
    return path, joints


class Listener(UserTool):
    """Subscriptions of this process; each callback records (source timestamp s, payload)."""

    def __init__(self):
        super().__init__('phobos_test_replay_listener')
        self.received = {interfaces.JOINT_STATES: [], interfaces.CLOCK: [], LATCHED_TOPIC: []}

    def subscribe(self):
        """Fresh subscriptions (the latched sample is delivered to each new one)."""
        for sub in list(self.node.subscriptions):
            self.node.destroy_subscription(sub)
        for values in self.received.values():
            values.clear()

        def recorder(topic, convert):
            return lambda msg, info: self.received[topic].append(
                (info['source_timestamp'] * 1e-9, convert(msg)))

        self.node.create_subscription(JointState, interfaces.JOINT_STATES,
                                      recorder(interfaces.JOINT_STATES, bytes), RELIABLE_SUB,
                                      raw=True)
        self.node.create_subscription(
            Clock, interfaces.CLOCK,
            recorder(interfaces.CLOCK, lambda m: m.clock.sec * 1_000_000_000 + m.clock.nanosec),
            BEST_EFFORT_SUB)
        self.node.create_subscription(String, LATCHED_TOPIC,
                                      recorder(LATCHED_TOPIC, lambda m: m.data),
                                      qos_profile(interfaces.LATCHED))

    def run_replay(self, bag_path, *options, stop_when=None, expect=None, wait_for=1):
        """Run the CLI replay in a subprocess while spinning; SIGINT once stop_when() holds.

        The replay waits for `wait_for` readers (this process's). After its exit, spin until
        expect() holds (the last messages in flight); return (returncode, stdout).
        """
        self.subscribe()
        proc = subprocess.Popen(
            [*TOOL, 'replay', str(bag_path), '--wait-for-subscribers', str(wait_for), *options],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))

        stopped = []

        def ended():
            if stop_when is not None and not stopped and stop_when():
                proc.send_signal(signal.SIGINT)
                stopped.append(True)
            return proc.poll() is not None
        try:
            self.wait(ended, TIMEOUT_S, 'the replay to end')
        finally:
            if proc.poll() is None:
                proc.kill()
            output = proc.communicate(timeout=TIMEOUT_S)[0]
        if expect is not None:
            self.wait(expect, TIMEOUT_S, f'the replayed messages (replay output: {output})')
        return proc.returncode, output


@pytest.fixture(scope='module')
def listener():
    with Listener() as lst:
        yield lst


def _assert_joint_states(received, joints, rate):
    payloads = [p for _, p in received]
    assert len(payloads) == N_JOINTS, f'{len(payloads)} of {N_JOINTS} JointStates received'
    assert payloads == joints, 'payloads or order differ from the bag'
    times = [t for t, _ in received]
    expected_gap = JOINT_SPACING_NS / 1e9 / rate
    gap_errors = [abs((b - a) - expected_gap) for a, b in zip(times, times[1:])]
    span = times[-1] - times[0]
    expected_span = expected_gap * (N_JOINTS - 1)
    assert max(gap_errors) < GAP_TOL_S, f'gap error {max(gap_errors) * 1e3:.2f} ms'
    assert sorted(gap_errors)[len(gap_errors) // 2] < MEDIAN_GAP_TOL_S
    assert abs(span - expected_span) < SPAN_TOL * expected_span, (span, expected_span)
    return max(gap_errors), span / expected_span - 1.0


def _fit(xs, ys):
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    slope = (sum((x - mx) * (y - my) for x, y in zip(xs, ys)) /
             sum((x - mx) ** 2 for x in xs))
    return slope, my - slope * mx


def test_replay_with_clock_keeps_timing_payloads_and_latched(bag, listener):
    path, joints = bag
    rec = listener.received
    code, output = listener.run_replay(
        path, '--clock', '--rate', str(RATE),
        expect=lambda: len(rec[interfaces.JOINT_STATES]) >= N_JOINTS and rec[LATCHED_TOPIC])
    assert code == 0, output
    gap_err, span_err = _assert_joint_states(rec[interfaces.JOINT_STATES], joints, RATE)
    assert [d for _, d in rec[LATCHED_TOPIC]] == ['release armed'], output

    clock = rec[interfaces.CLOCK]
    assert len(clock) >= 15, f'only {len(clock)} /clock messages'
    values = [v for _, v in clock]
    # generated clock only: the recorded /clock (100 ms steps of bag time) is skipped
    assert values == sorted(values)
    periods = sorted(b - a for (a, _), (b, _) in zip(clock, clock[1:]))
    median_period = periods[len(periods) // 2]
    assert abs(median_period - 1 / 40.0) < 0.005, median_period
    slope, _ = _fit([t - clock[0][0] for t, _ in clock],
                    [(v - BAG_START_NS) / 1e9 for v in values])
    assert abs(slope - RATE) < 0.3, slope
    # the first tick is published at playback start with the bag's start time: it reads the
    # start, advanced by at most two clock periods of wall time at the rate (a busy machine
    # may delay the first publish)
    assert 0 <= values[0] - BAG_START_NS < 2 * RATE * 25_000_000, values[0] - BAG_START_NS
    # the clock and the messages share the timeline: JointState 0 is published when the clock
    # reads about its log time (within one clock period of bag time + 15 ms)
    t_clock0, _ = clock[0]
    first_js_t = rec[interfaces.JOINT_STATES][0][0]
    bag_time_at_first = BAG_START_NS + (first_js_t - t_clock0) * RATE * 1e9
    assert abs(bag_time_at_first - JOINT_START_NS) < 0.015 * RATE * 1e9 + 25e6 * RATE
    print(f'\nreplay --clock --rate {RATE}: max gap error {gap_err * 1e3:.2f} ms, span error '
          f'{span_err * 100:+.2f} %, /clock median period {median_period * 1e3:.2f} ms, '
          f'{len(clock)} msgs, slope {slope:.3f}')


def test_replay_without_clock_republishes_recorded_clock(bag, listener):
    path, joints = bag
    rec = listener.received
    code, output = listener.run_replay(
        path, '--rate', '4',
        expect=lambda: len(rec[interfaces.JOINT_STATES]) >= N_JOINTS and rec[LATCHED_TOPIC] and
        len(rec[interfaces.CLOCK]) >= N_CLOCK)
    assert code == 0, output
    gap_err, span_err = _assert_joint_states(rec[interfaces.JOINT_STATES], joints, 4.0)
    expected = [BAG_START_NS + k * 100_000_000 for k in range(N_CLOCK)]
    assert [v for _, v in rec[interfaces.CLOCK]] == expected
    assert [d for _, d in rec[LATCHED_TOPIC]] == ['release armed']
    assert f'{interfaces.CLOCK} {N_CLOCK}' in output, output
    print(f'\nreplay --rate 4: max gap error {gap_err * 1e3:.2f} ms, span error '
          f'{span_err * 100:+.2f} %')


def test_replay_topics_restricts_and_loop_stops_cleanly_on_sigint(bag, listener):
    path, joints = bag
    rec = listener.received
    code, output = listener.run_replay(
        path, '--rate', '8', '--loop', '--topics', interfaces.JOINT_STATES,
        stop_when=lambda: len(rec[interfaces.JOINT_STATES]) >= N_JOINTS + 10)
    assert code == 0, output
    payloads = [p for _, p in rec[interfaces.JOINT_STATES]]
    assert len(payloads) >= N_JOINTS + 10
    assert payloads[:N_JOINTS + 10] == joints + joints[:10]       # the loop starts again
    assert rec[interfaces.CLOCK] == [] and rec[LATCHED_TOPIC] == []
    assert 'Traceback' not in output and 'published' in output, output


def test_a_reader_started_before_the_replay_receives_its_first_message(bag, listener):
    """Send the whole bag within a few milliseconds: the first reader still gets every message.

    The reader (started first, reliable) gets every message from the first on, because
    playback waited for it.
    """
    path, joints = bag
    states = listener.received[interfaces.JOINT_STATES]
    code, output = listener.run_replay(
        path, '--rate', '1000', '--topics', interfaces.JOINT_STATES,
        expect=lambda: states and states[-1][1] == joints[-1])     # in order: the last came
    assert code == 0, output
    assert f'{interfaces.JOINT_STATES} {N_JOINTS}' in output, output
    assert [p for _, p in states] == joints


def test_a_replay_whose_readers_do_not_come_stops_with_one_line(bag, listener):
    # 20 readers: more than this process's one and any other node on the worker's domain (a
    # wait for 2 once found a second reader there and replayed)
    path, _ = bag
    code, output = listener.run_replay(path, '--wait-timeout', '1', wait_for=20)
    assert code == 1, output
    lines = output.strip().splitlines()
    assert len(lines) == 1, output
    assert lines[0].startswith('phobos-elevator: error: --wait-for-subscribers 20: not there '
                               'after --wait-timeout 1 s ('), output
    assert 'of 20 nodes read the replayed topics' in lines[0], output
    assert listener.received[interfaces.JOINT_STATES] == []


@pytest.mark.parametrize('kind', ['missing', 'not_a_bag'])
def test_replay_of_a_non_bag_exits_2_with_one_line(tmp_path, kind):
    path = tmp_path / 'nothing_here'
    if kind == 'not_a_bag':
        path.mkdir()
        (path / 'notes.txt').write_text('not a bag')
    proc = subprocess.run(
        [sys.executable, '-m', 'phobos_elevator_ros.cli', 'replay', str(path)],
        capture_output=True, text=True, timeout=TIMEOUT_S, env=dict(os.environ))
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('phobos-elevator: error: BAG'), proc.stderr
    with pytest.raises(ConfigurationError):
        replay(path)


def test_replay_rejects_unknown_topics_and_out_of_range_values(bag):
    path, _ = bag
    with pytest.raises(ConfigurationError):
        replay(path, topics=['/no/such/topic'])
    with pytest.raises(ConfigurationError):
        replay(path, rate=0.0)
    with pytest.raises(ConfigurationError, match='--wait-for-subscribers'):
        replay(path, wait_for_subscribers=-1)
    with pytest.raises(ConfigurationError, match='--wait-timeout'):
        replay(path, wait_timeout=0.0)
