"""The climber controller: the reel command for each control period.

It answers each state at a control instant with the reel command for the coming control
period, following the scenario's three-phase law, or with a feedback law
(`reel_law: libration_damping`) computing the command from that joint state. At the first control
instant at or after the law's end (+ hold_time_s) it publishes /elevator/maneuver_complete
(latched) instead of a command, which ends a lockstep run; with a probe to fly it goes on
sending commands that hold the lengths.

Contract (see the README): the command for the period [t_k, t_k + T_c] is a JointTrajectory on
/elevator/reel_command stamped t_k, with the reeled joint's name (tether1_length classical,
tether2_length hovering) and points (length m, rate m/s, acceleration m/s^2) whose
time_from_start runs from 0 to T_c; an instant listed twice carries an acceleration jump.
"""

import sys

from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from trajectory_msgs.msg import JointTrajectory

from . import cdr, conversions as conv
from .parameters import declare_scenario
from .qos import qos_profile
from .readiness import graph_readers, HeldPublisher
from .runner import run
from .. import interfaces as ifc
from ..core.control.libration_damping import LibrationDamping, Measurement
from ..core.rigid.simulation import build_elevator


class ClimberController(Node):
    def __init__(self, **kwargs):
        super().__init__(ifc.CONTROLLER_NODE, **kwargs)
        s = declare_scenario(self)
        _, self.law = build_elevator(s)
        self.joint = ifc.TETHER1_LENGTH if s.reeled_segment == 1 else ifc.TETHER2_LENGTH
        self.control_ns = s.control_period_ns
        self.end_s = self.law.t_end + s.hold_time_s
        self.complete = False
        self.feedback = LibrationDamping(s) if s.reel_law != 'three_phase' else None
        # with a probe to fly, the graph goes on after the manoeuvre: hold the lengths
        self.keep_holding = s.release_length_m > 0.0
        self.create_subscription(Odometry, ifc.RELEASE_STATE, self.release_callback,
                                 qos_profile(ifc.LATCHED))
        self.last_stamp = -1
        # the first command waits until the dynamics and the recorder read the topic
        self.command_pub = HeldPublisher(self, JointTrajectory, ifc.REEL_COMMAND,
                                         qos_profile(ifc.RELIABLE), graph_readers(self),
                                         s.startup_timeout_s)
        self.complete_pub = self.create_publisher(Bool, ifc.MANEUVER_COMPLETE,
                                                  qos_profile(ifc.LATCHED))
        self.complete_pub.publish(Bool(data=False))
        # serialized: only the stamp is read, unless a feedback law needs the values
        self.create_subscription(JointState, ifc.JOINT_STATES, self.state_callback,
                                 qos_profile(ifc.RELIABLE), raw=True)

    def release_callback(self, msg: Odometry):
        self.keep_holding = True          # a manual release: the probe's flight goes on

    def state_callback(self, raw: bytes):
        t_ns = cdr.header_stamp_ns(raw)
        msg = None
        if t_ns is None:                # not plain CDR: decoded in full
            msg = deserialize_message(raw, JointState)
            t_ns = conv.to_ns(msg.header.stamp)
        if t_ns % self.control_ns or t_ns <= self.last_stamp:
            return
        self.last_stamp = t_ns
        t_a, t_b = t_ns / 1e9, (t_ns + self.control_ns) / 1e9
        if self.feedback is not None:
            self.answer_feedback(t_ns, msg or deserialize_message(raw, JointState))
            return
        if t_a >= self.end_s:
            if not self.complete:
                self.complete = True
                self.complete_pub.publish(Bool(data=True))
                self.get_logger().info(f'manoeuvre complete (law ended at '
                                       f'{self.law.t_end:.1f} s, state at {t_a:.1f} s)')
            if not self.keep_holding:
                return
        self.command_pub.publish(conv.reel_command_cdr(t_ns, self.joint,
                                                       self.law.command_points(t_a, t_b)))

    def answer_feedback(self, t_ns: int, msg: JointState):
        """Answer this joint state with the feedback law's command, or the manoeuvre's end."""
        if len(msg.name) != len(ifc.JOINTS):
            return          # after a release: no feedback law runs with a probe
        points = self.feedback.command(t_ns, Measurement.from_joints(msg.position,
                                                                     msg.velocity, msg.effort))
        if points is None:
            if not self.complete:
                self.complete = True
                self.complete_pub.publish(Bool(data=True))
                why = 'time limit' if self.feedback.timed_out else 'target reached'
                self.get_logger().info(f'manoeuvre complete at {t_ns / 1e9:.1f} s ({why})')
            return
        self.command_pub.publish(conv.reel_command_cdr(t_ns, self.joint, points))


def main(args=None):
    return run(ClimberController, args)


if __name__ == '__main__':
    sys.exit(main())
