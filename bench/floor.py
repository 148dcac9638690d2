"""The least one lockstep control period can cost in rclpy, with no physics and no checks.

Three nodes on one EventsExecutor, as `launch` runs them: a "dynamics" publishing /clock, a
JointState and a PoseArray per period, a "controller" answering each JointState with a
JointTrajectory of three points, and a "recorder" taking all four topics raw; the next period
starts when the command arrives. Prints {"periods": N, "wall_s": ..., "us_per_period": ...}.

    python -m bench.floor [PERIODS]
"""

import json
import sys
import time

from geometry_msgs.msg import Pose, PoseArray
import rclpy
from rclpy.experimental import EventsExecutor
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from phobos_elevator_ros import interfaces as ifc


def main(periods: int) -> dict:
    rclpy.init()
    dynamics = rclpy.create_node('floor_dynamics')
    controller = rclpy.create_node('floor_controller')
    recorder = rclpy.create_node('floor_recorder')
    clock_pub = dynamics.create_publisher(Clock, ifc.CLOCK, ifc.CLOCK_QOS)
    state_pub = dynamics.create_publisher(JointState, ifc.JOINT_STATES, ifc.RELIABLE)
    pos_pub = dynamics.create_publisher(PoseArray, ifc.POSITIONS, ifc.RELIABLE)
    command_pub = controller.create_publisher(JointTrajectory, ifc.REEL_COMMAND, ifc.RELIABLE)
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

    controller.create_subscription(JointState, ifc.JOINT_STATES, on_state, ifc.RELIABLE)
    dynamics.create_subscription(JointTrajectory, ifc.REEL_COMMAND, on_command, ifc.RELIABLE)
    for topic, msg_type, qos in ((ifc.CLOCK, Clock, ifc.CLOCK_QOS),
                                 (ifc.JOINT_STATES, JointState, ifc.RELIABLE),
                                 (ifc.POSITIONS, PoseArray, ifc.RELIABLE),
                                 (ifc.REEL_COMMAND, JointTrajectory, ifc.RELIABLE)):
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
    return {'periods': periods, 'wall_s': wall, 'us_per_period': wall / periods * 1e6}


if __name__ == '__main__':
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else 3333)))
