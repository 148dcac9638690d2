"""Core values to and from ROS messages (no spinning here): stamps in whole nanoseconds."""

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Pose, PoseArray, PoseStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from . import interfaces as ifc


def to_time(ns: int) -> Time:
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def to_ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def to_duration(ns: int) -> Duration:
    return Duration(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def joint_state(stamp_ns: int, y, lengths, tensions, attached: bool = True) -> JointState:
    """Angles, rates, lengths, length rates and tensions as /elevator/joint_states.

    `lengths` = ((l1, l1'), (l2, l2')); after a release only segment 1's joints remain.
    """
    msg = JointState()
    msg.header.stamp = to_time(stamp_ns)
    msg.header.frame_id = ifc.PHOBOS_FIXED
    (l1, l1d), (l2, l2d) = lengths
    t1, t2 = tensions
    if attached:
        msg.name = list(ifc.JOINTS)
        msg.position = [float(y[1]), float(y[2]), float(l1), float(l2)]
        msg.velocity = [float(y[3]), float(y[4]), float(l1d), float(l2d)]
        msg.effort = [0.0, 0.0, float(t1), float(t2)]
    else:
        msg.name = [ifc.TETHER1_ANGLE, ifc.TETHER1_LENGTH]
        msg.position = [float(y[1]), float(l1)]
        msg.velocity = [float(y[3]), float(l1d)]
        msg.effort = [0.0, float(t1)]
    return msg


def positions(stamp_ns: int, points) -> PoseArray:
    """Points (x, y, z) in the Phobos-fixed frame as a PoseArray (orientation: identity)."""
    msg = PoseArray()
    msg.header.stamp = to_time(stamp_ns)
    msg.header.frame_id = ifc.PHOBOS_FIXED
    for x, y, z in points:
        pose = Pose()
        pose.position.x, pose.position.y, pose.position.z = float(x), float(y), float(z)
        pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def tether_elements(stamp_ns: int, sample) -> JointState:
    """The tether's elements from the anchor down as JointState: `tether<segment>_element<k>`
    (k from 0 at the segment's top), position = stretched length (m), effort = tension (N)."""
    msg = JointState()
    msg.header.stamp = to_time(stamp_ns)
    msg.header.frame_id = ifc.PHOBOS_FIXED
    split = sample.first_of_segment2
    msg.name = [f'tether1_element{k}' if k < split else f'tether2_element{k - split}'
                for k in range(len(sample.element_tensions))]
    msg.position = [float(v) for v in sample.element_lengths]
    msg.effort = [float(v) for v in sample.element_tensions]
    return msg


def reel_command(stamp_ns: int, joint: str, points) -> JointTrajectory:
    """Points (t, l, l', l'') with absolute sim times (s) as a JointTrajectory from stamp."""
    msg = JointTrajectory()
    msg.header.stamp = to_time(stamp_ns)
    msg.joint_names = [joint]
    for t, l, v, a in points:
        p = JointTrajectoryPoint(positions=[float(l)], velocities=[float(v)],
                                 accelerations=[float(a)])
        p.time_from_start = to_duration(max(0, round(t * 1e9) - stamp_ns))
        msg.points.append(p)
    return msg


def command_points(msg: JointTrajectory) -> list:
    """(t, l, l', l'') with absolute sim times (s) from a one-joint reel command."""
    base = to_ns(msg.header.stamp)
    return [((base + p.time_from_start.sec * 1_000_000_000 + p.time_from_start.nanosec) / 1e9,
             p.positions[0], p.velocities[0], p.accelerations[0]) for p in msg.points]


def odometry(stamp_ns: int, frame: str, child: str, x, y, vx, vy) -> Odometry:
    """A planar state as Odometry: pose in `frame`, twist in `child` (axes parallel)."""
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
