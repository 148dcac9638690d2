"""Core values to and from ROS messages (no spinning here): stamps in whole nanoseconds.

What the graph publishes at every sample (`joint_state`, `positions`, `tether_elements`,
`reel_command_cdr`) comes serialized (`cdr`), published as it is: building the rclpy messages
cost more than sending them.
"""

import functools
import math
from typing import NamedTuple

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry, Path
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory

from . import cdr
from .. import interfaces as ifc


def to_time(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def to_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def to_duration(ns: int) -> Duration:
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


_FRAME = cdr.string(ifc.PHOBOS_FIXED)
_EMPTY = cdr.string('')
_JOINTS = cdr.strings(ifc.JOINTS)
_JOINTS_DETACHED = cdr.strings((ifc.TETHER1_ANGLE, ifc.TETHER1_LENGTH))


def joint_state(stamp_ns: int, y, lengths, tensions, attached: bool = True) -> bytes:
    """Angles, rates, lengths, length rates and tensions as /elevator/joint_states.

    A serialized JointState, frame phobos_fixed. `lengths` = ((l1, l1'), (l2, l2')); after a
    release only segment 1's joints remain.
    """
    (l1, l1d), (l2, l2d) = lengths
    t1, t2 = tensions
    if attached:
        return cdr.joint_state(stamp_ns, _FRAME, _JOINTS, (y[1], y[2], l1, l2),
                               (y[3], y[4], l1d, l2d), (0.0, 0.0, t1, t2))
    return cdr.joint_state(stamp_ns, _FRAME, _JOINTS_DETACHED, (y[1], l1), (y[3], l1d),
                           (0.0, t1))


def positions(stamp_ns: int, points) -> bytes:
    """Points (x, y, z) in the Phobos-fixed frame as a serialized PoseArray (identity poses)."""
    return cdr.pose_array(stamp_ns, _FRAME, points)


_INERTIAL = cdr.string(ifc.MARS_INERTIAL)
_MASS_FRAMES = tuple(cdr.string(frame) for frame in ifc.MASS_FRAMES)


def transforms(stamp_ns: int, f: float, r: float, masses) -> bytes:
    """/tf at a sample: mars_inertial to phobos_fixed, and phobos_fixed to each mass's frame.

    Phobos at distance r and true anomaly f from Mars, its x axis along the Mars-Phobos line
    (the z rotation by f); `masses` (n, 3) in phobos_fixed (`positions`), n = 1 after a release.
    """
    half = 0.5 * f
    phobos = (_INERTIAL, _FRAME, (r * math.cos(f), r * math.sin(f), 0.0,
                                  0.0, 0.0, math.sin(half), math.cos(half)))
    return cdr.tf_message(stamp_ns, [phobos] + [
        (_FRAME, frame, (*map(float, point), 0.0, 0.0, 0.0, 1.0))
        for frame, point in zip(_MASS_FRAMES, masses)])


@functools.lru_cache(maxsize=64)
def _element_names(n: int, split: int) -> bytes:
    return cdr.strings([f'tether1_element{k}' if k < split else f'tether2_element{k - split}'
                        for k in range(n)])


def tether_elements(stamp_ns: int, sample) -> bytes:
    """Return the tether's elements from the anchor down as a serialized JointState.

    `tether<segment>_element<k>` (k from 0 at the segment's top), position = stretched length (m),
    effort = tension (N).
    """
    names = _element_names(len(sample.element_tensions), sample.first_of_segment2)
    return cdr.joint_state(stamp_ns, _FRAME, names, sample.element_lengths, (),
                           sample.element_tensions)


@functools.lru_cache(maxsize=8)
def _joint_names(joint: str) -> bytes:
    return cdr.strings([joint])


def reel_command_cdr(stamp_ns: int, joint: str, points) -> bytes:
    """Points (t, l, l', l'') with absolute sim times (s) as a serialized JointTrajectory.

    Stamped `stamp`; time_from_start = t - stamp, at least 0.
    """
    return cdr.joint_trajectory(stamp_ns, _EMPTY, _joint_names(joint), [
        ((float(l),), (float(v),), (float(a),), (), max(0, round(t * 1e9) - stamp_ns))
        for t, l, v, a in points])  # noqa: E741 (l: a length, the paper's symbol)


def reel_command(stamp_ns: int, joint: str, points) -> JointTrajectory:
    """`reel_command_cdr` as a message object."""
    return deserialize_message(reel_command_cdr(stamp_ns, joint, points), JointTrajectory)


class Trajectory(NamedTuple):
    """A received JointTrajectory.

    Header stamp (ns), joint names, and per point its (positions, velocities, accelerations,
    time_from_start in ns).
    """

    stamp_ns: int
    joint_names: tuple
    points: tuple


def trajectory(data: bytes) -> Trajectory:
    """Return a serialized JointTrajectory, read by hand from plain CDR (a third of rclpy's cost).

    Decoded by rclpy in any other encoding.
    """
    try:
        r = cdr.Reader(data)
    except ValueError:
        msg = deserialize_message(data, JointTrajectory)
        return Trajectory(to_ns(msg.header.stamp), tuple(msg.joint_names), tuple(
            (tuple(p.positions), tuple(p.velocities), tuple(p.accelerations),
             to_ns(p.time_from_start)) for p in msg.points))
    stamp_ns = r.stamp_ns()
    r.string()                                       # frame_id
    names = r.strings()
    points = []
    for _ in range(r.u32()):
        positions, velocities, accelerations = r.doubles(), r.doubles(), r.doubles()
        r.doubles()                                  # effort
        points.append((positions, velocities, accelerations, r.stamp_ns()))
    return Trajectory(stamp_ns, names, tuple(points))


def command_points(command: Trajectory) -> list:
    """(t, l, l', l'') with absolute sim times (s) from a one-joint reel command."""
    base = command.stamp_ns
    return [((base + from_start) / 1e9, positions[0], velocities[0], accelerations[0])
            for positions, velocities, accelerations, from_start in command.points]


def odometry(stamp_ns: int, frame: str, child: str, x, y, vx, vy) -> Odometry:
    """Return a planar state as Odometry: pose in `frame`, twist in `child` (axes parallel)."""
    msg = Odometry()
    msg.header.stamp = to_time(stamp_ns)
    msg.header.frame_id = frame
    msg.child_frame_id = child
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
    msg.pose.pose.orientation.w = 1.0
    msg.twist.twist.linear.x, msg.twist.twist.linear.y = float(vx), float(vy)
    return msg


def path(stamp_ns: int, frame: str, stamps_ns, xy) -> Path:
    msg = Path()
    msg.header.stamp = to_time(stamp_ns)
    msg.header.frame_id = frame
    for ns, (x, y) in zip(stamps_ns, xy):
        pose = PoseStamped()
        pose.header.stamp = to_time(int(ns))
        pose.header.frame_id = frame
        pose.pose.position.x, pose.pose.position.y = float(x), float(y)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg
