"""The dynamics node: integrates the elevator with the core, owns and publishes /clock.

Lockstep (default): after publishing the state at a control instant t_k, the node waits for the
reel command stamped t_k (and, when a release is configured, the separation node's status
stamped t_k), then integrates one control period, publishing /clock and the state at every
telemetry instant. free_run: a wall timer advances one telemetry period every
period / real_time_factor seconds with the last command received. The protocol's decisions are
`lockstep.Stepping`'s; this module turns messages into its events and carries out its actions.
"""

import math
import os
import sys
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseArray
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Header, String
from tf2_msgs.msg import TFMessage
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray
import yaml

from . import cdr, conversions as conv, diagnostics as diag, domain_lock, lockstep, markers
from .parameters import declare_scenario
from .qos import qos_profile
from .readiness import (
    check_domain_free,
    graph_conflict,
    launcher_name,
    LONE_DISCOVERY_WINDOW_S,
    missing_readers,
)
from .runner import run
from .. import interfaces as ifc
from ..core.control.reel_command import check_points, CommandError, warm_up
from ..core.control.reel_law import SampledLengthLaw
from ..core.errors import ElevatorError
from ..core.rigid.libration import l1_distance_from_phobos, l1_height_above_anchor
from ..core.rigid.simulation import probe_orbit
from ..core.run import build_plant

LIVE_PARAMETERS = ('command_timeout_s', 'startup_timeout_s', 'max_reel_speed_mps',
                   'max_reel_accel_mps2', 'diagnostics_rate_hz')
STARTUP_LOG_PERIOD_S = 5.0


def check_command(command: conv.Trajectory, joint: str, t_ns: int | None, scenario,
                  law) -> list:
    """Return the points (t, l, l', l'') of a valid reel command for the period starting at t_ns.

    Any stamp when t_ns is None, as in free run. `law` is the reeled segment's law in force (its
    length and rate at the first point must continue); else CommandError (a ValueError).
    """
    if list(command.joint_names) != [joint]:
        raise CommandError(f'joint_names {list(command.joint_names)}: expected [{joint!r}]')
    if not command.points:
        raise CommandError('no points')
    stamp = command.stamp_ns
    if t_ns is not None and stamp != t_ns:
        raise CommandError(f'stamp {stamp} ns: expected {t_ns} ns')
    previous = -1
    for i, (positions, velocities, accelerations, from_start) in enumerate(command.points):
        if len(positions) != 1 or len(velocities) != 1 or len(accelerations) != 1:
            raise CommandError(f'point {i}: needs one position, velocity and acceleration')
        values = (positions[0], velocities[0], accelerations[0])
        if not all(math.isfinite(v) for v in values):
            raise CommandError(f'point {i}: non-finite value {values}')
        if values[0] <= 0.0:
            raise CommandError(f'point {i}: length {values[0]} m must be > 0')
        if abs(values[1]) > scenario.max_reel_speed_mps:
            raise CommandError(f'point {i}: rate {values[1]} m/s beyond max_reel_speed_mps = '
                               f'{scenario.max_reel_speed_mps:g}')
        if abs(values[2]) > scenario.max_reel_accel_mps2:
            raise CommandError(f'point {i}: acceleration {values[2]} m/s^2 beyond '
                               f'max_reel_accel_mps2 = {scenario.max_reel_accel_mps2:g}')
        if from_start < previous:
            raise CommandError(f'point {i}: time_from_start goes backwards')
        previous = from_start
    if command.points[0][3] != 0:
        raise CommandError('point 0: time_from_start must be 0 (the command starts at its '
                           'stamp)')
    points = conv.command_points(command)
    check_points(points, law(points[0][0])[:2], scenario)
    return points


class ElevatorDynamics(Node):
    """Integrates the elevator (rigid or lumped tether).

    Publishes /clock, the joint states, positions, the tether's shape (lumped), the scene's
    markers, /tf and diagnostics. The stepping protocol is `lockstep.Stepping`: messages in are
    its events, its actions are done here.
    """

    def __init__(self, **kwargs):
        super().__init__(ifc.DYNAMICS_NODE, **kwargs)
        s = declare_scenario(self, live=LIVE_PARAMETERS)
        fixed = ParameterDescriptor(read_only=True)
        self.declare_parameter('wait_for_subscribers', 0, fixed)
        self.declare_parameter('recorder_node', '', fixed)
        self.declare_parameter('reader_nodes', '', fixed)
        # a launched graph's dynamics ends its process with the run (launch/elevator.launch.py)
        self.declare_parameter('exit_at_end', False, fixed)
        self.add_on_set_parameters_callback(self.sim_time_callback)
        self.exit_status = None
        self.joint = ifc.TETHER1_LENGTH if s.reeled_segment == 1 else ifc.TETHER2_LENGTH
        self.model = build_plant(s)      # the reeled length held at reel_start_m
        # compile (or load) the kernels now, not inside the first period, where seconds of
        # Numba compilation after a fresh install would pass for a missing command
        warm_up()
        self.model.warm_up()
        self.lumped = s.tether_model == 'lumped'
        self.stepping = lockstep.Stepping(s.control_period_ns, s.telemetry_period_ns,
                                          s.release_length_m > 0.0, s.stepping == 'lockstep',
                                          time.monotonic)
        self.actions = {lockstep.Advance: self._advance, lockstep.Reject: self._reject,
                        lockstep.Detach: self._detach, lockstep.Finish: self._finish,
                        lockstep.RepublishClock: self._republish_clock}
        self.published = {ifc.JOINT_STATES: 0, ifc.CLOCK: 0}
        self.rejected = 0
        self.next_diagnostics_ns = 0
        self.l1_height = l1_height_above_anchor(s.orbit, s.anchor_radius_m)
        self.scene = markers.Scene(s.tether_breaking_load_N, s.mars_radius_m,
                                   l1_distance_from_phobos(s.orbit))
        self.flight_orbit = probe_orbit(s)
        self.release_anomaly = None     # (t_ns, f) at the release: the flight's frame
        reliable, latched = qos_profile(ifc.RELIABLE), qos_profile(ifc.LATCHED)
        self.clock_pub = self.create_publisher(ClockMsg, ifc.CLOCK, qos_profile(ifc.CLOCK_QOS))
        self.state_pub = self.create_publisher(JointState, ifc.JOINT_STATES, reliable)
        self.pos_pub = self.create_publisher(PoseArray, ifc.POSITIONS, reliable)
        self.marker_pub = self.create_publisher(MarkerArray, ifc.MARKERS, reliable)
        self.tf_pub = self.create_publisher(TFMessage, ifc.TF, reliable)
        self.shape_pubs = ()
        if self.lumped:
            self.shape_pubs = (self.create_publisher(PoseArray, ifc.TETHER_NODES, reliable),
                               self.create_publisher(JointState, ifc.TETHER_ELEMENTS, reliable))
        self.diag_pub = self.create_publisher(DiagnosticArray, ifc.DIAGNOSTICS, reliable)
        self.term_pub = self.create_publisher(DiagnosticStatus, ifc.TERMINATION, latched)
        self.release_pub = self.create_publisher(Odometry, ifc.RELEASE_STATE, latched)
        self.scenario_pub = self.create_publisher(String, ifc.SCENARIO, latched)
        # serialized: read by hand (conversions.trajectory)
        self.create_subscription(JointTrajectory, ifc.REEL_COMMAND, self.command_callback,
                                 reliable, raw=True)
        self.create_subscription(Header, ifc.SEPARATION_STATUS, self.separation_callback,
                                 reliable)
        # volatile: matches a user's plain publisher as well as the controller's latched one
        self.create_subscription(Bool, ifc.MANEUVER_COMPLETE, self.complete_callback,
                                 reliable)
        self.create_subscription(DiagnosticStatus, ifc.PROBE_OUTCOME, self.outcome_callback,
                                 latched)
        self.create_subscription(Odometry, ifc.PROBE_ODOMETRY, self.probe_callback,
                                 reliable)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.wall = wall
        self.created = wall.now()
        self.next_startup_log_s = STARTUP_LOG_PERIOD_S
        self.startup_timer = self.create_timer(0.02, self.startup_callback, clock=wall)
        self.create_timer(0.25, self.watchdog_callback, clock=wall)
        self.free_timer = None
        if s.stepping == 'free_run':
            period = s.telemetry_period_ns / 1e9 / s.real_time_factor
            self.free_timer = self.create_timer(period, self.free_run_callback, clock=wall)

    # -- callbacks: messages and timers in, the protocol's actions out --------------------
    def sim_time_callback(self, params) -> SetParametersResult:
        """Refuse use_sim_time: this node owns /clock and runs on wall time, not on /clock."""
        for p in params:
            if p.name == 'use_sim_time' and p.value is True:
                return SetParametersResult(successful=False, reason=(
                    f'use_sim_time = True: {ifc.DYNAMICS_NODE} publishes /clock and runs on '
                    'wall time; only the other nodes use sim time'))
        return SetParametersResult(successful=True)

    def startup_callback(self):
        if self.stepping.phase is not lockstep.Phase.STARTING:
            return
        conflict = graph_conflict(self)
        if conflict is not None:
            self._conflict(conflict)
            return
        waited = (self.wall.now() - self.created).nanoseconds / 1e9
        missing = self._missing_readers()
        if missing is not None:
            timeout = self.scenario.startup_timeout_s
            if waited > timeout:
                self.finish('startup_timeout', 'ERROR', f'the run did not start within '
                            f'{timeout:g} s of wall time (startup_timeout_s): waiting for '
                            f'{missing}')
            elif waited >= self.next_startup_log_s:
                self.next_startup_log_s += STARTUP_LOG_PERIOD_S
                self.get_logger().info(f'waiting to start ({waited:.0f} s of at most '
                                       f'{timeout:g} s): {missing}')
            return
        self.startup_timer.cancel()
        self.scenario_pub.publish(String(data=yaml.safe_dump(
            {'/**': {'ros__parameters': self.scenario.as_parameters()}}, sort_keys=False)))
        for sample in self.model.samples():     # the start
            self._publish_sample(0, sample)
        self._publish_diagnostics(0)
        self._do(self.stepping.start())   # what arrived before the start counts now

    def _missing_readers(self) -> str | None:
        """Return what the start waits for.

        The recorder reading and matched on every topic this node publishes; the graph's own nodes
        and `wait_for_subscribers` more reading the states.
        """
        recorder = self.get_parameter('recorder_node').value
        required = [recorder] if recorder else []
        readers = [n for n in self.get_parameter('reader_nodes').value.split(',') if n]
        for pub in (self.state_pub, self.clock_pub, self.pos_pub, self.marker_pub,
                    self.tf_pub, *self.shape_pubs, self.diag_pub, self.term_pub,
                    self.release_pub, self.scenario_pub):
            if pub is self.state_pub:
                missing = missing_readers(self, pub, [*required, *readers],
                                          self.get_parameter('wait_for_subscribers').value)
            else:
                missing = missing_readers(self, pub, required)
            if missing is not None:
                return missing
        return None

    def _conflict(self, what: str):
        """Another elevator graph on this domain.

        End the run (its bag holds this run only up to here).
        """
        self.finish('graph_conflict', 'ERROR', f'another elevator graph is on ROS domain '
                    f'{os.environ.get("ROS_DOMAIN_ID", "0")} ({what}); run each graph in its '
                    'own ROS_DOMAIN_ID')

    def command_callback(self, raw: bytes):
        command = conv.trajectory(raw)

        def check(expected_ns, held):
            # a command continues the law in force, or in free run the newest one held
            law = self.model.reeled_law() if held is None else SampledLengthLaw(*zip(*held))
            return check_command(command, self.joint, expected_ns, self.scenario, law)
        self._do(self.stepping.command(command.stamp_ns, check))

    def separation_callback(self, msg: Header):
        self._do(self.stepping.separation(conv.to_ns(msg.stamp), msg.frame_id == ifc.RELEASE))

    def complete_callback(self, msg: Bool):
        self._do(self.stepping.maneuver_complete(msg.data))

    def probe_callback(self, msg: Odometry):
        stamp = conv.to_ns(msg.header.stamp)
        if self.release_anomaly is not None:
            # Mars-inertial to phobos_fixed, in the orbit model the probe flies in
            t0_ns, f0 = self.release_anomaly
            f = self.flight_orbit.true_anomaly_at((stamp - t0_ns) / 1e9, f0)
            r = self.flight_orbit.kinematics(f)[0]
            p = msg.pose.pose.position
            c, s = math.cos(f), math.sin(f)
            self.scene.add_probe_point((c * p.x + s * p.y - r, -s * p.x + c * p.y, p.z))
        self._do(self.stepping.probe(stamp))

    def outcome_callback(self, msg: DiagnosticStatus):
        self._do(self.stepping.probe_outcome())

    def watchdog_callback(self):
        if not self.stepping.running:
            return
        conflict = graph_conflict(self)
        if conflict is not None:
            self._conflict(conflict)
            return
        self._do(self.stepping.tick(self.scenario.command_timeout_s,
                                    self.scenario.startup_timeout_s))

    def free_run_callback(self):
        self._do(self.stepping.free_run_tick())

    def interrupt(self):
        """End the run here when stopped from outside (a signal), with its counts and extremes."""
        self.finish('interrupted', 'WARN',
                    f'stopped by a signal at t = {self.stepping.t_ns / 1e9:.3f} s')

    def finish(self, reason: str, level: str, message: str, t_ns: int | None = None):
        """End the run (at t_ns when given), unless it has ended already."""
        self._do(self.stepping.stop(reason, level, message, t_ns))

    # -- actions ------------------------------------------------------------------------
    def _do(self, actions: list):
        for action in actions:
            self.actions[type(action)](action)

    def _reject(self, action: lockstep.Reject):
        self.rejected += 1
        self.get_logger().warning(f'reel command rejected: {action.reason}')
        self.diag_pub.publish(diag.array(
            self.stepping.t_ns, 'elevator_dynamics/reel_command', diag.WARN,
            f'rejected: {action.reason}', stamp_ns=action.stamp_ns, rejected=self.rejected))

    def _republish_clock(self, action: lockstep.RepublishClock):
        self.clock_pub.publish(cdr.clock(action.t_ns))
        self.published[ifc.CLOCK] += 1

    def _advance(self, action: lockstep.Advance):
        """Integrate to the action's stop time, publishing every telemetry sample."""
        if action.points is not None:
            self.model.set_reeled_law(SampledLengthLaw(*zip(*action.points)))
        period = self.stepping.telemetry_ns
        t_stop_ns = action.t_stop_ns
        stamps = range(self.stepping.t_ns + period, t_stop_ns + 1, period)
        try:
            running = self.model.advance(t_stop_ns / 1e9, [ns / 1e9 for ns in stamps])
            samples = self.model.samples()
        except ElevatorError as exc:
            self.finish('integration_error', 'ERROR', str(exc))
            return
        for sample in samples:
            self._publish_sample(round(sample.t * 1e9), sample)
        for event in self.model.events():
            self.diag_pub.publish(diag.array(
                round(event.t * 1e9), 'elevator_dynamics', getattr(diag, event.level),
                event.message, **event.values))
        if not running:
            reason, message = self.model.end()
            t_end_ns = round(self.model.t * 1e9)
            self._publish_sample(t_end_ns, self.model.now())
            self.finish(reason, 'ERROR', message, t_end_ns)
            return
        if t_stop_ns % self.stepping.control_ns == 0 and t_stop_ns >= self.next_diagnostics_ns:
            self._publish_diagnostics(t_stop_ns)
        self._do(self.stepping.reached(t_stop_ns))

    def _detach(self, action: lockstep.Detach):
        """Release the end-mass at the action's instant: publish its state, drop its mass."""
        z = self.model.release()
        orbit = self.scenario.orbit
        r, rdot = orbit.kinematics(z[0])[:2]
        nu = orbit.nu
        msg = conv.odometry(action.t_ns, ifc.PHOBOS_FIXED, ifc.MASS_FRAMES[1], z[1] - nu * r,
                            z[2], z[3] - nu * rdot, z[4])
        msg.pose.pose.position.z = 0.0
        self.release_pub.publish(msg)
        self.release_anomaly = (action.t_ns, float(z[0]))
        self.get_logger().info(f'end-mass released at t = {action.t_ns / 1e9:.1f} s')

    def _finish(self, action: lockstep.Finish):
        level, t_s = getattr(diag, action.level), action.t_ns / 1e9
        self.diag_pub.publish(diag.array(action.t_ns, 'elevator_dynamics', level,
                                         action.message, t_s=t_s))
        self.term_pub.publish(diag.status(
            'elevator_dynamics', level, action.reason, t_s=t_s, detail=action.message,
            joint_states=self.published[ifc.JOINT_STATES], clock=self.published[ifc.CLOCK],
            rejected_commands=self.rejected, **self.model.extremes()))
        if self.free_timer is not None:
            self.free_timer.cancel()
        self.get_logger().info(f'run ended: {action.reason} ({action.message})')
        if not self.get_parameter('recorder_node').value or \
                self.get_parameter('exit_at_end').value:      # the run, and its process, is over
            self.exit_status = int(action.reason in ifc.FAILED_TERMINATIONS)

    def wind_down(self, timeout_s: float = 5.0):
        """Before the node exits at the run's end.

        Wait (at most `timeout_s` each) until every matched reliable reader has acknowledged what
        this node published, the termination last.
        """
        for pub in (self.state_pub, self.clock_pub, self.diag_pub, self.term_pub):
            pub.wait_for_all_acked(Duration(seconds=timeout_s))

    # -- output -------------------------------------------------------------------------
    def _publish_sample(self, t_ns: int, sample):
        s = self.scenario
        self.clock_pub.publish(cdr.clock(t_ns))
        self.state_pub.publish(conv.joint_state(t_ns, (0.0, *sample.theta, *sample.theta_rate),
                                                sample.lengths, sample.tensions,
                                                self.model.attached))
        masses = sample.points[list(sample.masses)]
        self.pos_pub.publish(conv.positions(t_ns, masses))
        if self.shape_pubs:
            self.shape_pubs[0].publish(conv.positions(t_ns, sample.points[1:]))
            self.shape_pubs[1].publish(conv.tether_elements(t_ns, sample))
        r = s.orbit.kinematics(sample.f)[0]
        self.marker_pub.publish(self.scene.update(t_ns, sample, r))
        self.tf_pub.publish(conv.transforms(t_ns, sample.f, r, masses))
        self.published[ifc.CLOCK] += 1
        self.published[ifc.JOINT_STATES] += 1
        self.last_sample = sample

    def _publish_diagnostics(self, t_ns: int):
        period = round(1e9 / self.scenario.diagnostics_rate_hz)
        self.next_diagnostics_ns = (t_ns // period + 1) * period
        s = self.scenario
        t1, t2 = self.last_sample.tensions
        extremes = self.model.extremes()
        level, message = diag.OK, 'ok'
        slack = self.model.slack_segments(self.last_sample)
        station = s.l1_m if s.configuration == 'hovering' else s.total_length_m
        if station <= self.l1_height:
            level, message = diag.ERROR, 'station at or below L1'
        elif slack:
            level, message = (diag.WARN if self.lumped else diag.ERROR), f'slack segment {slack}'
        elif extremes['slack_events']:          # the run has had slack: WARN from then on
            level, message = diag.WARN, f'{extremes["slack_events"]} slack events so far'
        self.diag_pub.publish(diag.array(
            t_ns, 'elevator_dynamics', level, message, t_s=t_ns / 1e9, tension1_N=t1,
            tension2_N=t2, attached=self.model.attached, **extremes))


def _domain_free():
    """Before a lone node starts.

    Take the domain's lock (domain_lock) and watch the domain for LONE_DISCOVERY_WINDOW_S (as
    `launch` does); refuse with GraphConflictError if another elevator graph runs there. A node of
    a launched graph (its parameters name the graph's recorder) leaves that to the launcher.
    """
    node = Node(launcher_name())
    try:
        if not node.declare_parameter('recorder_node', '').value:
            domain_lock.hold_for_process()
            check_domain_free(node, LONE_DISCOVERY_WINDOW_S)
    finally:
        node.destroy_node()


def main(args=None):
    return run(ElevatorDynamics, args, before=_domain_free,
               until=lambda node: node.exit_status is not None)


if __name__ == '__main__':
    sys.exit(main())
