#!/usr/bin/env python3
"""An external reel controller: replaces the built-in climber_controller in a lockstep graph.

It is written as a user would write one, against the topic contract only:

* it reads /elevator/joint_states (sensor_msgs/JointState, reliable, depth 100);
* at every control instant t_k (a joint state whose stamp is a multiple of the control period)
  it publishes the command for [t_k, t_k + T_c] on /elevator/reel_command: a
  trajectory_msgs/JointTrajectory stamped exactly t_k, joint_names = [the reeled joint]
  (tether1_length classical, tether2_length hovering), points (length m, rate m/s, acceleration
  m/s^2) with time_from_start from 0 to T_c (an instant listed twice would carry an acceleration
  jump; this law has none);
* at the first control instant at or after the end of its manoeuvre it publishes
  std_msgs/Bool(True) on /elevator/maneuver_complete (latched) instead of a command.

Its law is its own: a quintic ("minimum-jerk") move from reel_start_m to reel_target_m,
    l(t) = l_s + (l_e - l_s) (10 s^3 - 15 s^4 + 6 s^5),  s = (t - t0) / T,
with zero rate and acceleration at both ends and T chosen so that the peak rate
1.875 |l_e - l_s| / T equals the scenario's reel_speed_mps. Its peak acceleration,
5.77 |l_e - l_s| / T^2, is tiny, so the tether stays taut.

    python examples/external_controller.py --scenario classical-ascent --set reel_target_m=3000
    python examples/external_controller.py --ros-args --params-file my-scenario.yaml

Start it before (or together with) `phobos-elevator launch SCENARIO --no-controller`; it exits
when the dynamics publishes the latched /elevator/termination. The launcher's dynamics does not
wait for an external controller, so this node copes with joining late: the latched
/elevator/scenario (published just before the state at t = 0) stands for a missed first state,
and a command not followed by a newer state within RESEND_S wall seconds is sent again (the
dynamics silently drops late duplicates). The scenario's parameters are read and validated
with the package's `core.scenario`; everything else is plain ROS.
"""

import argparse
import sys
import time

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticStatus
from phobos_elevator_ros.core import scenario
from rcl_interfaces.msg import ParameterDescriptor
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, String
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
SAMPLES_PER_PERIOD = 4          # intervals of each command (the quintic is exact with 1)
FRAME_ID = 'external_controller'
RESEND_S = 0.5                  # wall seconds before a command is sent again


class QuinticReel:
    """l(t), l'(t), l''(t) of a rest-to-rest quintic move of duration T from t0."""

    def __init__(self, start, target, peak_speed, t0=0.0):
        self.start, self.travel, self.t0 = start, target - start, t0
        self.duration = 1.875 * abs(self.travel) / peak_speed
        self.t_end = t0 + self.duration

    def __call__(self, t):
        s = min(max((t - self.t0) / self.duration, 0.0), 1.0)
        d, T = self.travel, self.duration
        return (self.start + d * s ** 3 * (10 - 15 * s + 6 * s * s),
                d * 30 * s * s * (1 - s) ** 2 / T,
                d * 60 * s * (1 - s) * (1 - 2 * s) / T ** 2)


class ExternalController(Node):
    def __init__(self, **kwargs):
        super().__init__('external_controller', **kwargs)
        # the scenario's parameters (a file's `/**` block, or overrides from the command line)
        for spec in scenario.PARAMETERS:
            self.declare_parameter(spec.name, spec.default,
                                   ParameterDescriptor(dynamic_typing=True))
        s = scenario.from_parameters({spec.name: self.get_parameter(spec.name).value
                                      for spec in scenario.PARAMETERS})
        self.scenario = s
        self.frame_id = FRAME_ID        # tells this node's commands apart in a bag
        self.joint = 'tether1_length' if s.configuration == 'classical' else 'tether2_length'
        self.control_ns = s.control_period_ns       # whole ns: k * telemetry period
        self.law = QuinticReel(s.reel_start_m, s.reel_target_m, s.reel_speed_mps,
                               s.start_time_s)
        self.end_s = self.law.t_end + s.hold_time_s
        self.keep_holding = s.release_length_m > 0.0    # a probe flies on after the move
        self.complete = False
        self.termination = None     # the run's end, as the dynamics reports it
        self.last_ns = -1
        self.last_command, self.sent_at = None, 0.0
        self.command_pub = self.create_publisher(JointTrajectory, '/elevator/reel_command',
                                                 RELIABLE)
        self.complete_pub = self.create_publisher(Bool, '/elevator/maneuver_complete', LATCHED)
        self.create_subscription(JointState, '/elevator/joint_states', self.on_state, RELIABLE)
        # The dynamics publishes the state at t = 0 once, right after the latched scenario: if
        # this node joined too late for that state, the scenario tells it the run is waiting.
        self.create_subscription(String, '/elevator/scenario', self.on_scenario, LATCHED)
        self.create_subscription(DiagnosticStatus, '/elevator/termination', self.on_end, LATCHED)
        if s.stepping == 'lockstep':
            self.create_timer(RESEND_S, self.resend, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(self.describe())

    def describe(self) -> str:
        s = self.scenario
        return (f'{self.joint}: {s.reel_start_m:g} m -> {s.reel_target_m:g} m in '
                f'{self.law.duration:.0f} s (peak {s.reel_speed_mps:g} m/s)')

    def on_scenario(self, msg: String):
        if self.last_ns < 0:
            self.answer(0)

    def on_end(self, msg: DiagnosticStatus):
        self.termination = msg.message
        self.get_logger().info(f'run ended: {msg.message}')

    def on_state(self, msg: JointState):
        t_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if t_ns % self.control_ns == 0 and t_ns > self.last_ns:
            self.answer(t_ns)

    def answer(self, t_ns: int):
        self.last_ns = t_ns
        self.last_command = None
        if t_ns * 1e-9 >= self.end_s:
            if not self.complete:
                self.complete = True
                self.complete_pub.publish(Bool(data=True))
                self.get_logger().info(f'manoeuvre complete at t = {t_ns * 1e-9:.0f} s')
            if not self.keep_holding:
                return
        msg = JointTrajectory(joint_names=[self.joint])
        msg.header.stamp = Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000)
        msg.header.frame_id = self.frame_id
        for i in range(SAMPLES_PER_PERIOD + 1):
            dt_ns = self.control_ns * i // SAMPLES_PER_PERIOD
            l, v, a = self.law((t_ns + dt_ns) * 1e-9)  # noqa: E741 (l: a length)
            msg.points.append(JointTrajectoryPoint(
                positions=[l], velocities=[v], accelerations=[a],
                time_from_start=Duration(sec=dt_ns // 1_000_000_000,
                                         nanosec=dt_ns % 1_000_000_000)))
        self.command_pub.publish(msg)
        self.last_command, self.sent_at = msg, time.monotonic()

    def resend(self):
        """Send the last command again while no newer state comes.

        A command published before the dynamics' subscription matched is lost; the dynamics
        drops late duplicates.
        """
        if self.last_command is not None and time.monotonic() - self.sent_at > RESEND_S:
            self.command_pub.publish(self.last_command)
            self.sent_at = time.monotonic()


def main(argv=None, node_class=None):
    """Run `node_class` (default ExternalController) until the run ends."""
    argv = sys.argv if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    parser.add_argument('--scenario', metavar='NAME_OR_FILE',
                        help="scenario to follow (default: the node's ROS parameters)")
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE')
    args = parser.parse_args(rclpy.utilities.remove_ros_args(argv)[1:])
    overrides = []
    if args.scenario or args.set:
        values = dict(scenario.parse_override(item) for item in args.set)
        s = scenario.load(args.scenario or 'classical-ascent', values)
        overrides = [Parameter(k, value=v) for k, v in s.as_parameters().items()]
    rclpy.init(args=argv)
    node = None
    try:
        node = (node_class or ExternalController)(parameter_overrides=overrides)
        while node.termination is None:       # the run's end ends this process
            rclpy.spin_once(node, timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0 if node is not None and node.termination == 'completed' else 1


if __name__ == '__main__':
    sys.exit(main())
