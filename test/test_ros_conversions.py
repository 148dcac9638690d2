"""Message <-> core conversions and the reel-command checks, without spinning."""

import math

import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from trajectory_msgs.msg import JointTrajectory

from phobos_elevator_ros import conversions as conv
from phobos_elevator_ros.core.reel_law import SampledLengthLaw, ThreePhaseReel
from phobos_elevator_ros.core.scenario import from_parameters
from phobos_elevator_ros.nodes.elevator_dynamics import check_command


def test_stamps_are_whole_nanoseconds():
    for ns in (0, 1, 59_999_999_999, 3_000_600 * 10**9):
        assert conv.to_ns(conv.to_time(ns)) == ns


def test_joint_state_carries_angles_lengths_and_tensions():
    y = (0.3, 0.1, -0.2, 1e-4, -2e-4)
    msg = deserialize_message(serialize_message(conv.joint_state(
        60 * 10**9, y, ((10.0, 0.5), (99990.0, -0.5)), (2.1, 1.9))), type(conv.joint_state(
            0, y, ((1.0, 0.0), (1.0, 0.0)), (0.0, 0.0))))
    assert list(msg.name) == ['tether1_angle', 'tether2_angle', 'tether1_length',
                              'tether2_length']
    assert list(msg.position) == [0.1, -0.2, 10.0, 99990.0]
    assert list(msg.velocity) == [1e-4, -2e-4, 0.5, -0.5]
    assert list(msg.effort) == [0.0, 0.0, 2.1, 1.9]
    detached = conv.joint_state(0, y, ((10.0, 0.0), (5.0, 0.0)), (2.0, 0.0), attached=False)
    assert list(detached.name) == ['tether1_angle', 'tether1_length']


def test_reel_command_round_trip_reproduces_the_law():
    law = ThreePhaseReel(10.0, 5000.0, 0.5, 25.0, t0=30.0)
    stamp = 0
    points = law.command_points(0.0, 60.0)
    msg = deserialize_message(serialize_message(conv.reel_command(stamp, 'tether1_length',
                                                                  points)), JointTrajectory)
    back = conv.command_points(msg)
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
    assert check_command(msg, 'tether1_length', 60 * 10**9, from_parameters({}), law) \
        is not None
    mutate(msg)
    with pytest.raises(ValueError, match=reason):
        check_command(msg, 'tether1_length', 60 * 10**9, from_parameters({}), law)
