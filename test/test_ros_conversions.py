"""Message <-> core conversions and the reel-command checks, without spinning."""

import math
from types import SimpleNamespace

from geometry_msgs.msg import PoseArray
import numpy as np
from phobos_elevator_ros.core.control.reel_law import SampledLengthLaw, ThreePhaseReel
from phobos_elevator_ros.core.scenario import from_parameters
from phobos_elevator_ros.nodes import cdr, conversions as conv
from phobos_elevator_ros.nodes.dynamics_node import check_command
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint


def test_stamps_are_whole_nanoseconds():
    for ns in (0, 1, 59_999_999_999, 3_000_600 * 10**9):
        assert conv.to_ns(conv.to_time(ns)) == ns


def test_joint_state_carries_angles_lengths_and_tensions():
    y = (0.3, 0.1, -0.2, 1e-4, -2e-4)
    msg = deserialize_message(conv.joint_state(60 * 10**9 + 7, y, ((10.0, 0.5), (99990.0, -0.5)),
                                               (2.1, 1.9)), JointState)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (60, 7)
    assert msg.header.frame_id == 'phobos_fixed'
    assert list(msg.name) == ['tether1_angle', 'tether2_angle', 'tether1_length',
                              'tether2_length']
    assert list(msg.position) == [0.1, -0.2, 10.0, 99990.0]
    assert list(msg.velocity) == [1e-4, -2e-4, 0.5, -0.5]
    assert list(msg.effort) == [0.0, 0.0, 2.1, 1.9]
    detached = deserialize_message(conv.joint_state(0, y, ((10.0, 0.0), (5.0, 0.0)), (2.0, 0.0),
                                                    attached=False), JointState)
    assert list(detached.name) == ['tether1_angle', 'tether1_length']
    assert list(detached.position) == [0.1, 10.0] and list(detached.effort) == [0.0, 2.0]


@pytest.mark.parametrize('n', [0, 1, 3])
def test_positions_are_poses_with_identity_orientation(n):
    points = np.arange(3.0 * n).reshape(n, 3) * 1e5 - 7.5
    msg = deserialize_message(conv.positions(5 * 10**9, points), PoseArray)
    assert msg.header.frame_id == 'phobos_fixed' and msg.header.stamp.sec == 5
    assert [(p.position.x, p.position.y, p.position.z) for p in msg.poses] == \
        [tuple(r) for r in points]
    assert all((p.orientation.x, p.orientation.y, p.orientation.z, p.orientation.w) ==
               (0.0, 0.0, 0.0, 1.0) for p in msg.poses)


def test_tether_elements_name_each_element_by_its_segment():
    # names of every length modulo 4 (element 0 ... 11) shift the arrays' alignment
    tensions, lengths = np.linspace(0.5, 2.0, 12), np.linspace(100.0, 1200.0, 12)
    sample = SimpleNamespace(element_tensions=tensions, element_lengths=lengths,
                             first_of_segment2=9)
    msg = deserialize_message(conv.tether_elements(10**9, sample), JointState)
    assert list(msg.name) == [f'tether1_element{k}' for k in range(9)] + \
        [f'tether2_element{k}' for k in range(3)]
    assert list(msg.position) == lengths.tolist() and list(msg.effort) == tensions.tolist()
    assert list(msg.velocity) == []


def test_the_clock_is_the_stamp():
    msg = deserialize_message(cdr.clock(3_000_600 * 10**9 + 1), Clock)
    assert (msg.clock.sec, msg.clock.nanosec) == (3_000_600, 1)


def test_reel_command_round_trip_reproduces_the_law():
    law = ThreePhaseReel(10.0, 5000.0, 0.5, 25.0, t0=30.0)
    stamp = 0
    points = law.command_points(0.0, 60.0)
    back = conv.command_points(conv.trajectory(conv.reel_command_cdr(stamp, 'tether1_length',
                                                                     points)))
    assert [p[0] for p in back] == pytest.approx([p[0] for p in points], abs=1e-9)
    sampled = SampledLengthLaw(*zip(*back))
    for t in np.linspace(0.5, 59.5, 40):
        assert sampled(t) == pytest.approx(law(t), abs=1e-6)
    # the acceleration jump at t0 = 30 s is carried by a repeated instant
    times = [p[0] for p in back]
    assert times.count(30.0) == 2


@pytest.mark.parametrize('mutate, reason', [
    (lambda m: m.joint_names.__setitem__(0, 'tether2_length'), 'joint_names'),
    (lambda m: m.points.clear(), 'no points'),
    (lambda m: m.points[1].positions.__setitem__(0, math.nan), 'non-finite'),
    (lambda m: m.points[1].positions.__setitem__(0, -5.0), 'must be > 0'),
    (lambda m: setattr(m.points[0], 'time_from_start', conv.to_duration(61 * 10**9)),
     'backwards'),
    (lambda m: setattr(m.header, 'stamp', conv.to_time(120 * 10**9)), 'stamp'),
])
def test_bad_reel_commands_are_refused_with_a_reason(mutate, reason):
    law = ThreePhaseReel(10.0, 5000.0, 0.5, 25.0)
    msg = conv.reel_command(60 * 10**9, 'tether1_length', law.command_points(60.0, 120.0))
    assert check_command(conv.trajectory(serialize_message(msg)), 'tether1_length', 60 * 10**9,
                         from_parameters({}), law) is not None
    mutate(msg)
    with pytest.raises(ValueError, match=reason):
        check_command(conv.trajectory(serialize_message(msg)), 'tether1_length', 60 * 10**9,
                      from_parameters({}), law)


def test_the_header_stamp_is_read_from_the_serialized_message():
    raw = conv.joint_state(123 * 10**9 + 456, (0.0,) * 5, ((1.0, 0.0), (2.0, 0.0)), (0.0, 0.0))
    assert cdr.header_stamp_ns(raw) == 123 * 10**9 + 456
    assert cdr.header_stamp_ns(b'\x00\x00\x00\x00' + bytes.fromhex('0000007b000001c8')) == \
        123 * 10**9 + 456                                   # big-endian plain CDR
    assert cdr.header_stamp_ns(b'\x00\x07\x00\x00' + bytes(8)) is None    # another encoding


def _trajectory_message() -> JointTrajectory:
    """Return a JointTrajectory using every field: a frame, two joints, efforts, three points."""
    msg = JointTrajectory(joint_names=['tether1_length', 'tether2_length_x'])
    msg.header.stamp, msg.header.frame_id = conv.to_time(61 * 10**9 + 5), 'phobos_fixed'
    for k in range(3):
        msg.points.append(JointTrajectoryPoint(
            positions=[10.0 + k, -1.0], velocities=[0.5 * k], accelerations=[],
            effort=[1.0, 2.0, 3.0], time_from_start=conv.to_duration(k * 20 * 10**9 + 7)))
    return msg


def _as_read(msg: JointTrajectory) -> conv.Trajectory:
    return conv.Trajectory(conv.to_ns(msg.header.stamp), tuple(msg.joint_names), tuple(
        (tuple(p.positions), tuple(p.velocities), tuple(p.accelerations),
         conv.to_ns(p.time_from_start)) for p in msg.points))


def test_a_trajectory_read_by_hand_equals_rclpys_decoding():
    msg = _trajectory_message()
    assert conv.trajectory(serialize_message(msg)) == _as_read(msg)
    empty = JointTrajectory()
    assert conv.trajectory(serialize_message(empty)) == (0, (), ())


def test_a_trajectory_in_another_encoding_is_decoded_by_rclpy(monkeypatch):
    def refuse(data):
        raise ValueError('not plain CDR')
    monkeypatch.setattr(cdr, 'Reader', refuse)
    msg = _trajectory_message()
    assert conv.trajectory(serialize_message(msg)) == _as_read(msg)


def test_diagnostics_decode_with_their_levels_and_key_values():
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from phobos_elevator_ros.nodes import diagnostics as diag
    # keys may be the functions' own argument names (a rejected command reports its stamp_ns)
    values = {'t_s': 1.5, 'a': 'xyz', 'segment_long_key': 2, 'attached': True,
              'stamp_ns': 5, 'name': 'n', 'message': 'm'}
    array = deserialize_message(diag.array(7 * 10**9 + 3, 'elevator_dynamics/x', diag.WARN,
                                           'slack segment 2', **values), DiagnosticArray)
    assert (array.header.stamp.sec, array.header.stamp.nanosec, array.header.frame_id) == \
        (7, 3, '')
    status, = array.status
    for got in (status, deserialize_message(diag.status('elevator_dynamics/x', diag.WARN,
                                                        'slack segment 2', **values),
                                            DiagnosticStatus)):
        assert (got.level, got.name, got.message, got.hardware_id) == (
            diag.WARN, 'elevator_dynamics/x', 'slack segment 2', '')
        assert [(kv.key, kv.value) for kv in got.values] == [
            ('t_s', '1.5'), ('a', 'xyz'), ('segment_long_key', '2'), ('attached', 'True'),
            ('stamp_ns', '5'), ('name', 'n'), ('message', 'm')]
