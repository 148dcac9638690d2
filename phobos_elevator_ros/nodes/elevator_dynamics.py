"""The dynamics node: integrates the elevator with the core, owns and publishes /clock.

Lockstep (default): after publishing the state at a control instant t_k, the node waits for the
reel command stamped t_k (and, when a release is configured, the separation node's status
stamped t_k), then integrates one control period, publishing /clock and the state at every
telemetry instant. free_run: a wall timer advances one telemetry period every
period / real_time_factor seconds with the last command received.
"""

from dataclasses import replace
import math
import sys

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseArray
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool, Header, String
from trajectory_msgs.msg import JointTrajectory
import yaml

from .. import conversions as conv
from .. import interfaces as ifc
from ..core.elevator_dynamics import evaluate
from ..core.errors import ElevatorError
from ..core.libration import l1_height_above_anchor
from ..core import scenario as core_scenario
from ..core.reel_law import ComplementLength, SampledLengthLaw
from ..core.integrator import ElevatorIntegrator
from ..core.simulation import build_elevator, initial_state, release_state, solver_options
from . import diagnostics as diag
from .parameters import declare_scenario
from .runner import run


def check_command(msg: JointTrajectory, joint: str, t_ns: int, scenario) -> list:
    """The points of a valid reel command for the period starting at t_ns (any stamp when
    t_ns is None, as in free run), or ValueError."""
    if list(msg.joint_names) != [joint]:
        raise ValueError(f'joint_names {list(msg.joint_names)}: expected [{joint!r}]')
    if not msg.points:
        raise ValueError('no points')
    stamp = conv.to_ns(msg.header.stamp)
    previous = -1
    for i, p in enumerate(msg.points):
        if len(p.positions) != 1 or len(p.velocities) != 1 or len(p.accelerations) != 1:
            raise ValueError(f'point {i}: needs one position, velocity and acceleration')
        values = (p.positions[0], p.velocities[0], p.accelerations[0])
        if not all(math.isfinite(v) for v in values):
            raise ValueError(f'point {i}: non-finite value {values}')
        if values[0] <= 0.0:
            raise ValueError(f'point {i}: length {values[0]} m must be > 0')
        if abs(values[1]) > scenario.max_reel_speed_mps:
            raise ValueError(f'point {i}: rate {values[1]} m/s beyond max_reel_speed_mps = '
                             f'{scenario.max_reel_speed_mps:g}')
        if abs(values[2]) > scenario.max_reel_accel_mps2:
            raise ValueError(f'point {i}: acceleration {values[2]} m/s^2 beyond '
                             f'max_reel_accel_mps2 = {scenario.max_reel_accel_mps2:g}')
        tfs = conv.to_ns(p.time_from_start)
        if tfs < previous:
            raise ValueError(f'point {i}: time_from_start goes backwards')
        previous = tfs
    points = conv.command_points(msg)
    if t_ns is not None and stamp != t_ns:
        raise ValueError(f'stamp {stamp} ns: expected {t_ns} ns')
    return points


class ElevatorDynamics(Node):
    """Integrates the elevator; publishes /clock, the joint states, positions, diagnostics."""

    def __init__(self, **kwargs):
        super().__init__('elevator_dynamics', **kwargs)
        s = declare_scenario(self)
        core_scenario.require_rigid(s)
        self.declare_parameter('wait_for_subscribers', 0)
        self.elevator, law = build_elevator(s)
        self.joint = ifc.TETHER1_LENGTH if s.reeled_segment == 1 else ifc.TETHER2_LENGTH
        self._set_law(SampledLengthLaw((0.0,), (s.reel_start_m,), (0.0,), (0.0,)))
        self.integrator = ElevatorIntegrator(self.elevator, 0.0, initial_state(s),
                                             solver_options(s))
        self.telemetry_ns = s.telemetry_period_ns
        self.control_ns = s.control_period_ns
        self.t_ns = 0
        self.attached = True
        self.release_configured = s.release_length_m > 0.0
        self.commands = {}
        self.separation = {}
        self.last_points = None
        self.last_stamp = -1
        self.probe_stamp = -1
        self.maneuver_complete = False
        self.probe_done = False
        self.started = False
        self.finished = False
        self.published = {ifc.JOINT_STATES: 0, ifc.CLOCK: 0}
        self.rejected = 0
        self.next_diagnostics_ns = 0
        self._slack_reported = 0
        self._logged = 0
        self.l1_height = l1_height_above_anchor(s.orbit, s.anchor_radius_m)
        self.clock_pub = self.create_publisher(ClockMsg, ifc.CLOCK, ifc.CLOCK_QOS)
        self.state_pub = self.create_publisher(JointState, ifc.JOINT_STATES, ifc.RELIABLE)
        self.pos_pub = self.create_publisher(PoseArray, ifc.POSITIONS, ifc.RELIABLE)
        self.diag_pub = self.create_publisher(DiagnosticArray, ifc.DIAGNOSTICS, ifc.RELIABLE)
        self.term_pub = self.create_publisher(DiagnosticStatus, ifc.TERMINATION, ifc.LATCHED)
        self.release_pub = self.create_publisher(Odometry, ifc.RELEASE_STATE, ifc.LATCHED)
        self.scenario_pub = self.create_publisher(String, ifc.SCENARIO, ifc.LATCHED)
        self.create_subscription(JointTrajectory, ifc.REEL_COMMAND, self.command_callback,
                                 ifc.RELIABLE)
        self.create_subscription(Header, ifc.SEPARATION_STATUS, self.separation_callback,
                                 ifc.RELIABLE)
        self.create_subscription(Bool, ifc.MANEUVER_COMPLETE, self.complete_callback,
                                 ifc.LATCHED)
        self.create_subscription(DiagnosticStatus, ifc.PROBE_OUTCOME, self.outcome_callback,
                                 ifc.LATCHED)
        self.create_subscription(Odometry, ifc.PROBE_ODOMETRY, self.probe_callback,
                                 ifc.RELIABLE)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.wall = wall
        self.last_progress = wall.now()
        self.startup_timer = self.create_timer(0.02, self.startup_callback, clock=wall)
        self.create_timer(0.25, self.watchdog_callback, clock=wall)
        self.free_timer = None
        if s.stepping == 'free_run':
            period = self.telemetry_ns / 1e9 / s.real_time_factor
            self.free_timer = self.create_timer(period, self.free_run_callback, clock=wall)

    # -- model --------------------------------------------------------------------------
    def _set_law(self, law):
        el = self.elevator
        if self.joint == ifc.TETHER1_LENGTH:
            el = replace(el, law1=law, law2=ComplementLength(self.scenario.total_length_m, law))
        else:
            el = replace(el, law2=law)
        self.elevator = el
        if hasattr(self, 'integrator'):
            self.integrator.elevator = el

    # -- callbacks ----------------------------------------------------------------------
    def startup_callback(self):
        if self.started:
            return
        wanted = self.get_parameter('wait_for_subscribers').value
        if wanted and not self._graph_ready(wanted):
            return
        self.started = True
        self.startup_timer.cancel()
        self.scenario_pub.publish(String(data=yaml.safe_dump(
            {'/**': {'ros__parameters': self.scenario.as_parameters()}}, sort_keys=False)))
        self.last_progress = self.wall.now()
        self._publish_sample(0, self.integrator.y)
        self._publish_diagnostics()

    def _graph_ready(self, wanted: int) -> bool:
        """Every topic of ours has its readers (the recorder reads them all) and the joint
        states have `wanted` of them, so that nothing is published into the void."""
        own = [self.clock_pub, self.pos_pub, self.diag_pub, self.term_pub, self.release_pub,
               self.scenario_pub]
        if self.state_pub.get_subscription_count() < wanted:
            return False
        if any(pub.get_subscription_count() < 1 for pub in own):
            return False
        # topics we read: their writers' other readers (the recorder) must be there too
        shared = [ifc.REEL_COMMAND, ifc.MANEUVER_COMPLETE]
        if self.release_configured:
            shared.append(ifc.SEPARATION_STATUS)
        return all(self.count_subscribers(topic) >= 2 for topic in shared)

    def command_callback(self, msg: JointTrajectory):
        if self.finished:
            return
        stamp = conv.to_ns(msg.header.stamp)
        lockstep = self.scenario.stepping == 'lockstep'
        try:
            points = check_command(msg, self.joint, self.t_ns if lockstep else None,
                                   self.scenario)
        except ValueError as exc:
            if lockstep and stamp < self.t_ns:
                return      # a late duplicate of a command already used
            self.rejected += 1
            self.get_logger().warning(f'reel command rejected: {exc}')
            self.diag_pub.publish(diag.array(self.t_ns, diag.status(
                'elevator_dynamics/reel_command', diag.WARN, f'rejected: {exc}',
                stamp_ns=stamp, rejected=self.rejected)))
            if stamp == self.t_ns and self.last_points is not None:
                # the period goes on with the last valid command, held at its end
                self.commands[stamp] = self.last_points
                self.try_step()
            return
        if not lockstep:
            if stamp >= self.last_stamp:       # free run: the newest command is the law
                self.last_points, self.last_stamp = points, stamp
            return
        self.commands[stamp] = points
        self.last_points = points
        self.try_step()

    def separation_callback(self, msg: Header):
        self.separation[conv.to_ns(msg.stamp)] = msg.frame_id
        self.try_step()

    def complete_callback(self, msg: Bool):
        self.maneuver_complete = self.maneuver_complete or msg.data
        self.try_step()

    def probe_callback(self, msg: Odometry):
        self.probe_stamp = max(self.probe_stamp, conv.to_ns(msg.header.stamp))
        self.try_step()

    def outcome_callback(self, msg: DiagnosticStatus):
        self.probe_done = True
        self.try_step()

    def watchdog_callback(self):
        if not self.started or self.finished or self.scenario.stepping != 'lockstep':
            return
        idle = (self.wall.now() - self.last_progress).nanoseconds / 1e9
        if not self.attached and not self.probe_done and self.probe_stamp < self.t_ns \
                and idle > 0.5:
            # a probe propagator that started late may have missed this instant's /clock
            self.clock_pub.publish(ClockMsg(clock=conv.to_time(self.t_ns)))
            self.published[ifc.CLOCK] += 1
        if idle > self.scenario.command_timeout_s:
            if self.t_ns not in self.commands:
                missing = 'reel command'
            elif self.attached:
                missing = 'separation status'
            else:
                missing = 'probe odometry'
            self.finish('command_timeout', diag.ERROR,
                        f'no {missing} for t = {self.t_ns / 1e9:.3f} s within '
                        f'{self.scenario.command_timeout_s:g} s of wall time')

    def free_run_callback(self):
        if not self.started or self.finished:
            return
        if self.attached and self.t_ns % self.control_ns == 0 and self._release_requested():
            self.detach()
        if self.last_points is not None:
            self._set_law(SampledLengthLaw(*zip(*self.last_points)))
        self._advance(self.t_ns + self.telemetry_ns)

    # -- stepping -----------------------------------------------------------------------
    def try_step(self):
        if not self.started or self.finished or self.scenario.stepping != 'lockstep':
            return
        if self._complete():
            return
        if self.t_ns % self.control_ns or self.t_ns not in self.commands:
            return
        if self.release_configured and self.attached and self.t_ns not in self.separation:
            return
        if not self.attached and not self.probe_done and self.probe_stamp < self.t_ns:
            return      # lockstep with the probe propagator too: its flight keeps pace
        if self.attached and self._release_requested():
            self.detach()
        self._set_law(SampledLengthLaw(*zip(*self.commands.pop(self.t_ns))))
        self.last_progress = self.wall.now()
        self._advance(self.t_ns + self.control_ns)

    def _release_requested(self) -> bool:
        """The separation node's verdict for this instant; without a configured release
        length it answers only a manual /separation/release, at whatever instant it saw."""
        if self.release_configured:
            return self.separation.pop(self.t_ns, None) == ifc.RELEASE
        seen = [k for k in self.separation if k <= self.t_ns]
        return any(self.separation.pop(k) == ifc.RELEASE for k in seen)

    def _advance(self, t_stop_ns: int):
        log = self.integrator.log
        first = len(log.t)
        stamps = range(self.t_ns + self.telemetry_ns, t_stop_ns + 1, self.telemetry_ns)
        try:
            running = self.integrator.advance(t_stop_ns / 1e9, [ns / 1e9 for ns in stamps])
        except ElevatorError as exc:
            self.finish('integration_error', diag.ERROR, str(exc))
            return
        for t, y in zip(log.t[first:], log.y[first:]):
            self.t_ns = round(t * 1e9)
            self._publish_sample(self.t_ns, y)
        del log.t[:], log.y[:]
        for event in log.events[self._slack_reported:]:
            if event.kind == 'slack':
                self.diag_pub.publish(diag.array(round(event.t * 1e9), diag.status(
                    'elevator_dynamics', diag.ERROR, f'slack segment {event.segment}',
                    t_s=event.t, segment=event.segment, length_m=event.detail.get('l_m'))))
        self._slack_reported = len(log.events)
        if not running:
            stop = self.integrator.stopped
            self.t_ns = round(stop.t * 1e9)
            self._publish_sample(self.t_ns, self.integrator.y)
            self.finish('slack_segment' if stop.kind == 'slack' else stop.kind, diag.ERROR,
                        f'{stop.kind} of segment {stop.segment} at t = {stop.t:.3f} s')
            return
        self.t_ns = t_stop_ns
        if self.t_ns % self.control_ns == 0:
            if self.t_ns >= self.next_diagnostics_ns:
                self._publish_diagnostics()
            if self.scenario.stepping == 'lockstep':
                self.try_step()
            else:
                self._complete()

    def _complete(self) -> bool:
        """End the run once the controller reported the manoeuvre complete (it then sends no
        command for the instant that ends it) and any probe's outcome is known."""
        probe_expected = self.release_configured or not self.attached
        if self.maneuver_complete and (not probe_expected or self.probe_done):
            self.finish('completed', diag.OK, 'manoeuvre complete')
            return True
        return False

    def detach(self):
        """Release the end-mass at the current instant: publish its state, drop its mass."""
        t = self.t_ns / 1e9
        z = release_state(self.scenario, self.elevator, t, self.integrator.y)
        r, rdot = self.elevator.orbit.kinematics(z[0])[:2]
        nu = self.elevator.orbit.nu
        msg = conv.odometry(self.t_ns, ifc.PHOBOS_FIXED, ifc.MASS_FRAMES[1], z[1] - nu * r,
                            z[2], z[3] - nu * rdot, z[4])
        msg.pose.pose.position.z = 0.0
        self.release_pub.publish(msg)
        self.attached = False
        self.elevator = replace(self.elevator, m2=0.0)
        self.integrator.elevator = self.elevator
        self.get_logger().info(f'end-mass released at t = {t:.1f} s')

    # -- output -------------------------------------------------------------------------
    def _publish_sample(self, t_ns: int, y):
        t = t_ns / 1e9
        _, _, t1, t2, k = evaluate(t, y, self.elevator)
        el = self.elevator
        l1, l2 = el.law1(t), el.law2(t)
        self.clock_pub.publish(ClockMsg(clock=conv.to_time(t_ns)))
        self.state_pub.publish(conv.joint_state(t_ns, y, (l1[:2], l2[:2]), (t1, t2),
                                                self.attached))
        r = el.orbit.kinematics(y[0])[0]
        phobos_x = el.orbit.nu * r
        masses = [(k.x1 - phobos_x, k.y1)]
        if self.attached:
            masses.append((k.x2 - phobos_x, k.y2))
        self.pos_pub.publish(conv.positions(t_ns, masses))
        self.published[ifc.CLOCK] += 1
        self.published[ifc.JOINT_STATES] += 1
        self.tensions = (t1, t2)

    def _publish_diagnostics(self):
        period = round(1e9 / self.scenario.diagnostics_rate_hz)
        self.next_diagnostics_ns = (self.t_ns // period + 1) * period
        s, log = self.scenario, self.integrator.log
        t1, t2 = self.tensions
        level, message = diag.OK, 'ok'
        slack = [i + 1 for i, tension in enumerate((t1, t2)) if tension <= 0.0 and
                 (i == 0 or self.attached)]
        station = s.l1_m if s.configuration == 'hovering' else s.total_length_m
        if station <= self.l1_height:
            level, message = diag.ERROR, 'station at or below L1'
        elif slack:
            level, message = diag.ERROR, f'slack segment {slack}'
        elif log.slack_events > self._logged:
            level, message = diag.WARN, f'{log.slack_events} slack events so far'
        self.diag_pub.publish(diag.array(self.t_ns, diag.status(
            'elevator_dynamics', level, message, t_s=self.t_ns / 1e9, tension1_N=t1,
            tension2_N=t2, slack_events=log.slack_events, rhs_evals=log.nfev,
            attached=self.attached)))

    def finish(self, reason: str, level: int, message: str):
        if self.finished:
            return
        self.finished = True
        log = self.integrator.log
        self.diag_pub.publish(diag.array(self.t_ns, diag.status(
            'elevator_dynamics', level, message, t_s=self.t_ns / 1e9)))
        self.term_pub.publish(diag.status(
            'elevator_dynamics', level, reason, t_s=self.t_ns / 1e9, detail=message,
            joint_states=self.published[ifc.JOINT_STATES], clock=self.published[ifc.CLOCK],
            rejected_commands=self.rejected,
            slack_events=log.slack_events, rhs_evals=log.nfev,
            tension1_min_N=log.tension_min[0], tension1_max_N=log.tension_max[0],
            tension2_min_N=log.tension_min[1], tension2_max_N=log.tension_max[1]))
        if self.free_timer is not None:
            self.free_timer.cancel()
        self.get_logger().info(f'run ended: {reason} ({message})')


def main(args=None):
    return run(ElevatorDynamics, args)


if __name__ == '__main__':
    sys.exit(main())
