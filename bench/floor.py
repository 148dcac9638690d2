"""The least one lockstep control period can cost in rclpy, with no physics and no checks.

Three nodes on one EventsExecutor, as `launch` runs them: a "dynamics" publishing /clock, a
JointState, a PoseArray and a MarkerArray per period, a "controller" answering each JointState
with a JointTrajectory of three points, and a "recorder" taking all five topics raw; the next
period starts when the command arrives. The MarkerArray is classical-ascent's scene (nine
markers, `markers.Scene` at the scenario's start): `object` (default) builds it once as rclpy
message objects, restamped each period, the plain rclpy way to send it (rclpy converts the
nested messages at every publish); `bytes` sends the same array serialized once, as the
dynamics node sends its own (`markers.Scene` serializes by hand). Prints
{"periods": N, "markers": ..., "wall_s": ..., "us_per_period": ...}.

    python -m bench.floor [PERIODS] [object|bytes]
"""

import json
import sys
import time

from geometry_msgs.msg import Pose, PoseArray
from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.rigid.libration import l1_distance_from_phobos
from phobos_elevator_ros.core.rigid.simulation import build_elevator
from phobos_elevator_ros.core.run import build_plant
from phobos_elevator_ros.nodes import markers
from phobos_elevator_ros.nodes.qos import qos_profile
import rclpy
from rclpy.experimental import EventsExecutor
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import MarkerArray

MARKERS = ('object', 'bytes')


def scene() -> bytes:
    """classical-ascent's markers at its start, serialized."""
    s = scenario.load('classical-ascent')
    sample = build_plant(s, build_elevator(s)[1]).now()
    drawn = markers.Scene(s.tether_breaking_load_N, s.mars_radius_m,
                          l1_distance_from_phobos(s.orbit))
    return drawn.update(0, sample, s.orbit.kinematics(sample.f)[0])


def main(periods: int, marker_form: str = 'object') -> dict:
    rclpy.init()
    dynamics = rclpy.create_node('floor_dynamics')
    controller = rclpy.create_node('floor_controller')
    recorder = rclpy.create_node('floor_recorder')
    reliable, clock_qos = qos_profile(ifc.RELIABLE), qos_profile(ifc.CLOCK_QOS)
    clock_pub = dynamics.create_publisher(Clock, ifc.CLOCK, clock_qos)
    state_pub = dynamics.create_publisher(JointState, ifc.JOINT_STATES, reliable)
    pos_pub = dynamics.create_publisher(PoseArray, ifc.POSITIONS, reliable)
    marker_pub = dynamics.create_publisher(MarkerArray, ifc.MARKERS, reliable)
    serialized = scene()
    scene_msg = deserialize_message(serialized, MarkerArray)
    command_pub = controller.create_publisher(JointTrajectory, ifc.REEL_COMMAND, reliable)
    done = [0]

    def period(k):
        t = Clock()
        t.clock.sec = k
        clock_pub.publish(t)
        state = JointState(name=list(ifc.JOINTS), position=[0.1, -0.1, 1e4, 9e4],
                           velocity=[1e-6, -1e-6, 0.5, -0.5], effort=[0.0, 0.0, 2.0, 2.1])
        state.header.stamp.sec = k
        state_pub.publish(state)
        poses = PoseArray(poses=[Pose(), Pose()])
        poses.header.stamp.sec = k
        pos_pub.publish(poses)
        if marker_form == 'bytes':
            marker_pub.publish(serialized)
        else:
            for m in scene_msg.markers:
                m.header.stamp.sec = k
            marker_pub.publish(scene_msg)

    def on_state(msg):
        command = JointTrajectory(joint_names=[ifc.TETHER1_LENGTH])
        command.header.stamp = msg.header.stamp
        command.points = [JointTrajectoryPoint(positions=[1e4 + i], velocities=[0.5],
                                               accelerations=[0.0]) for i in range(3)]
        command_pub.publish(command)

    def on_command(msg):
        done[0] += 1
        if done[0] < periods:
            period(done[0])

    controller.create_subscription(JointState, ifc.JOINT_STATES, on_state, reliable)
    dynamics.create_subscription(JointTrajectory, ifc.REEL_COMMAND, on_command, reliable)
    for topic, msg_type, qos in ((ifc.CLOCK, Clock, clock_qos),
                                 (ifc.JOINT_STATES, JointState, reliable),
                                 (ifc.POSITIONS, PoseArray, reliable),
                                 (ifc.MARKERS, MarkerArray, reliable),
                                 (ifc.REEL_COMMAND, JointTrajectory, reliable)):
        recorder.create_subscription(msg_type, topic, lambda raw: None, qos, raw=True)
    executor = EventsExecutor()
    for node in (dynamics, controller, recorder):
        executor.add_node(node)
    deadline = time.monotonic() + 10.0
    while command_pub.get_subscription_count() < 2 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    t0 = time.perf_counter()
    period(0)
    while done[0] < periods:
        executor.spin_once(timeout_sec=1.0)
    wall = time.perf_counter() - t0
    executor.shutdown()
    for node in (dynamics, controller, recorder):
        node.destroy_node()
    rclpy.shutdown()
    return {'periods': periods, 'markers': marker_form, 'wall_s': wall,
            'us_per_period': wall / periods * 1e6}


if __name__ == '__main__':
    form = sys.argv[2] if len(sys.argv) > 2 else 'object'
    if form not in MARKERS:
        raise SystemExit(f'bench.floor: markers {form!r}: one of {", ".join(MARKERS)}')
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else 3333, form)))
