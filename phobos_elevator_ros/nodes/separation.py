"""The separation node: watches the state and decides, at every control instant.

Whether the end-mass stays attached or is released; then it spawns the probe propagator.

It answers each state at a control instant t_k with a std_msgs/Header on /separation/status
stamped t_k, frame_id `attached` or `release`; in lockstep the dynamics node waits for it, so
the release instant is the same in every run. The release happens at the first control instant
where l2 >= release_length_m, or at the next one after a call of /separation/release
(std_srvs/Trigger). The propagator runs in this process (`spawn: in_process`) or as its own
process (`spawn: process`, started with the same parameters file).
"""

import subprocess
import sys

from rclpy.node import Node
import rclpy.parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from std_srvs.srv import Trigger

from . import conversions as conv
from .parameters import declare_scenario
from .probe_node import ProbePropagator
from .qos import qos_profile
from .readiness import graph_readers, HeldPublisher
from .runner import run
from .. import interfaces as ifc
from ..core.probe.propagator import ProbeOptions, propagate, rest_release_state
from ..core.rigid.simulation import probe_options, probe_orbit

# wall seconds a stopping node gives its probe process after SIGTERM, then SIGKILL
PROBE_STOP_TIMEOUT_S = 5.0


def warm_up_flight(s) -> None:
    """Compile (or load from Numba's cache) the probe's flight kernels before the run starts.

    Compiled at the release, they would stall the lockstep run for seconds after a fresh install.
    One second of flight from a rest release at the station.
    """
    orbit = probe_orbit(s)
    z = rest_release_state(orbit, 0.0, s.anchor_radius_m, s.l1_m + s.reel_start_m)
    propagate(orbit, z, ProbeOptions(**{**probe_options(s).__dict__, 'max_time': 1.0}))


class Separation(Node):
    def __init__(self, **kwargs):
        super().__init__(ifc.SEPARATION_NODE, **kwargs)
        s = declare_scenario(self)
        # compile the flight's kernels before the subscription shows this node to the graph:
        # the dynamics starts once it sees it, and waits for its first status
        warm_up_flight(s)
        self.declare_parameter('spawn', 'in_process')
        self.declare_parameter('params_file', '')
        self.control_ns = s.control_period_ns
        self.attached = True
        self.requested = False
        self.probe = None
        self.probe_process = None
        self.status_pub = HeldPublisher(self, Header, ifc.SEPARATION_STATUS,
                                        qos_profile(ifc.RELIABLE), graph_readers(self),
                                        s.startup_timeout_s)
        self.create_subscription(JointState, ifc.JOINT_STATES, self.state_callback,
                                 qos_profile(ifc.RELIABLE))
        self.create_service(Trigger, ifc.RELEASE_SERVICE, self.release_callback)

    def destroy_node(self):
        if self.probe_process is not None and self.probe_process.poll() is None:
            self.probe_process.terminate()
            try:
                self.probe_process.wait(PROBE_STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                self.probe_process.kill()
        super().destroy_node()

    def release_callback(self, request, response):
        if not self.attached:
            response.success, response.message = False, 'already released'
        else:
            self.requested = True
            response.success, response.message = True, 'release at the next control instant'
        return response

    def state_callback(self, msg: JointState):
        t_ns = conv.to_ns(msg.header.stamp)
        if not self.attached or t_ns % self.control_ns:
            return
        joints = dict(zip(msg.name, msg.position))
        target = self.scenario.release_length_m
        release = self.requested or (target > 0.0 and
                                     joints.get(ifc.TETHER2_LENGTH, 0.0) >= target - 1e-6)
        self.status_pub.publish(Header(stamp=msg.header.stamp,
                                       frame_id=ifc.RELEASE if release else ifc.ATTACHED))
        if release:
            self.attached = False
            self.spawn_probe()

    def spawn_probe(self):
        mode = self.get_parameter('spawn').value
        if mode == 'process':
            params = self.get_parameter('params_file').value
            self.probe = subprocess.Popen(
                [sys.executable, '-m', 'phobos_elevator_ros.nodes.probe_node',
                 '--ros-args', '--params-file', params, '-p', 'use_sim_time:=true'])
            self.probe_process = self.probe
        else:
            self.probe = ProbePropagator(parameter_overrides=[
                rclpy.parameter.Parameter(name, value=value) for name, value in
                self.scenario.as_parameters().items()] + [
                rclpy.parameter.Parameter('use_sim_time', value=True),
                rclpy.parameter.Parameter('recorder_node',
                                          value=self.get_parameter('recorder_node').value)])
            self.executor.add_node(self.probe)
        self.get_logger().info(f'probe propagator spawned ({mode})')


def main(args=None):
    return run(Separation, args)


if __name__ == '__main__':
    sys.exit(main())
