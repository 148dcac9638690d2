"""The free-flight probe propagator.

Flies the released end-mass with the core and publishes its odometry as sim time advances, its
path, and the outcome (latched), then stops.

The release state arrives on /elevator/release_state (latched Odometry in phobos_fixed at the
release instant); the flight itself is computed by the core in one go, then played out on the
sim clock: /probe/odometry (pose in mars_inertial, twist in the parallel `probe` frame) at every
/clock tick until the outcome's time, then /probe/path and /probe/outcome.
"""

import sys

from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry, Path
import numpy as np
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg

from . import conversions as conv, diagnostics as diag
from .parameters import declare_scenario
from .qos import qos_profile
from .readiness import graph_readers, HeldPublisher
from .runner import run
from .. import interfaces as ifc
from ..core.probe.propagator import flat_descent, LOAD_KEYS, ProbeOptions, propagate
from ..core.rigid.simulation import flight_state, probe_options, probe_orbit, shortest_releases

PATH_POSES = 1000


class ProbePropagator(Node):
    def __init__(self, **kwargs):
        super().__init__(ifc.PROBE_NODE, **kwargs)
        s = declare_scenario(self)
        self.flight = None
        self.release_ns = None
        self.done = False
        self.odom_pub = HeldPublisher(self, Odometry, ifc.PROBE_ODOMETRY,
                                      qos_profile(ifc.RELIABLE), graph_readers(self),
                                      s.startup_timeout_s)
        self.path_pub = self.create_publisher(Path, ifc.PROBE_PATH, qos_profile(ifc.LATCHED))
        self.outcome_pub = self.create_publisher(DiagnosticStatus, ifc.PROBE_OUTCOME,
                                                 qos_profile(ifc.LATCHED))
        self.create_subscription(Odometry, ifc.RELEASE_STATE, self.release_callback,
                                 qos_profile(ifc.LATCHED))
        self.create_subscription(ClockMsg, ifc.CLOCK, self.clock_callback,
                                 qos_profile(ifc.CLOCK_QOS))

    def release_callback(self, msg: Odometry):
        if self.flight is not None:
            return
        s = self.scenario
        self.release_ns = conv.to_ns(msg.header.stamp)
        source = s.orbit
        f = source.true_anomaly_at(self.release_ns / 1e9, s.initial_true_anomaly_rad)
        r, rdot = source.kinematics(f)[:2]
        p, v = msg.pose.pose.position, msg.twist.twist.linear
        z = np.array((f, p.x + source.nu * r, p.y, v.x + source.nu * rdot, v.y))
        target = probe_orbit(s)
        options = ProbeOptions(**{**probe_options(s).__dict__, 'samples': 20000})
        self.flight = propagate(target, flight_state(s, source, target, z), options)
        self.get_logger().info(f'probe released at t = {self.release_ns / 1e9:.1f} s: '
                               f'{self.flight.outcome} after {self.flight.time_of_flight:.0f} s')
        now_ns = self.get_clock().now().nanoseconds
        self.publish_state(min(max(0.0, (now_ns - self.release_ns) / 1e9),
                               self.flight.time_of_flight))

    def clock_callback(self, msg: ClockMsg):
        """Every /clock tick after the release.

        The probe's state at that instant (the dynamics node, in lockstep, waits for it before its
        next period).
        """
        if self.flight is None or self.done:
            return
        now_ns = conv.to_ns(msg.clock)
        fl = self.flight
        tau = min((now_ns - self.release_ns) / 1e9, fl.time_of_flight)
        if tau < 0.0:
            return
        self.publish_state(tau)
        if tau >= fl.time_of_flight:
            self.finish()

    def publish_state(self, tau: float):
        """/probe/odometry `tau` seconds after the release."""
        fl = self.flight
        state = [np.interp(tau, fl.t, fl.inertial[:, i]) for i in range(4)]
        stamp = self.release_ns + round(tau * 1e9)
        self.odom_pub.publish(conv.odometry(stamp, ifc.MARS_INERTIAL, ifc.PROBE_FRAME, *state))

    def finish(self):
        fl = self.flight
        keep = fl.t <= fl.time_of_flight
        idx = np.linspace(0, keep.sum() - 1, min(PATH_POSES, keep.sum())).astype(int)
        stamps = self.release_ns + np.round(fl.t[keep][idx] * 1e9).astype(np.int64)
        end_ns = self.release_ns + round(fl.time_of_flight * 1e9)
        self.path_pub.publish(conv.path(end_ns, ifc.MARS_INERTIAL, stamps,
                                        fl.inertial[keep][idx, :2]))
        level = diag.OK if fl.outcome == 'orbit' else diag.WARN
        summary = fl.summary()
        # the entry, loads and impact as flat keys (bag.summary nests them again), and the
        # shortest releases, as `simulate` reports them
        values = {k: v for k, v in summary.items()
                  if k not in ('outcome', 'entry', 'impact', *LOAD_KEYS)}
        values.update(flat_descent(summary))
        values.update(shortest_releases(self.scenario, probe_orbit(self.scenario)))
        self.outcome_pub.publish(diag.status(
            'probe', level, fl.outcome, release_t_s=self.release_ns / 1e9, **values))
        self.done = True


def main(args=None):
    return run(ProbePropagator, args, until=lambda node: node.done)


if __name__ == '__main__':
    sys.exit(main())
