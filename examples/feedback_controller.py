#!/usr/bin/env python3
"""An external feedback reel controller: retrieves the end-mass and damps its swing.

It rides on external_controller.py's plumbing (the topic contract, joining late, resending)
and replaces its law with one computed at every control instant t_k from the latest joint
state, as a real controller would (hovering configuration, segment 2 reeled):

    v* = -min(V, lambda (l - l_e) + v_end) + kappa l th2'      reel rate wanted, m/s
    a  = clip((v* - l') / T, -a_max, eta (T2 / m2 + a_prev))   for [t_k, t_k + T]

The damping term kappa l th2' reels out while the end-mass swings forward: the Coriolis force
2 l' (n + th2') of reeling then takes angular momentum out of the swing (Rupp's idea). The
outward acceleration is tension feedback: the measured T2 = m2 (g - a_prev) gives the pull g,
of which only the fraction eta is used, so segment 2 stays taut. Once the target is less than
one period away it ends with a quintic to rest at l_e. Gains are the scenario's damping_gain
(kappa), reel_rate_per_s (lambda), end_speed_mps (v_end), pull_fraction (eta), reel_speed_mps (V).

    python examples/feedback_controller.py --scenario hovering-retrieval-controlled \
        --set reel_speed_mps=1.5 --set reel_rate_per_s=1e-4 --set damping_gain=1 &
    phobos-elevator launch hovering-retrieval-controlled --no-controller \
        --set reel_speed_mps=1.5 --set reel_rate_per_s=1e-4 --set damping_gain=1 --bag /tmp/fb
"""

import math
import sys

from external_controller import ExternalController, main
from phobos_elevator_ros.core.control.reel_law import SampledLengthLaw
from sensor_msgs.msg import JointState

FRAME_ID = 'feedback_controller'


class Parabola:
    """l, l', l'' of a constant acceleration a from (l0, v0) at t0."""

    def __init__(self, t0, l0, v0, a):
        self.t0, self.l0, self.v0, self.a = t0, l0, v0, a

    def __call__(self, t):
        tau = t - self.t0
        return self.l0 + self.v0 * tau + 0.5 * self.a * tau * tau, self.v0 + self.a * tau, self.a


class FeedbackController(ExternalController):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        s = self.scenario
        self.period = self.control_ns / 1e9
        self.a_max = min(s.max_reel_accel_mps2,
                         math.pi * s.reel_speed_mps / (2.0 * s.ramp_time_s))
        self.state = (s.reel_start_m, 0.0, s.theta2_rate_radps, math.inf)   # l, l', th2', T2
        self.law = Parabola(0.0, s.reel_start_m, 0.0, 0.0)
        self.end_s = math.inf        # set when the final quintic starts
        self.frame_id = FRAME_ID

    def describe(self) -> str:
        s = self.scenario
        return (f'{self.joint}: {s.reel_start_m:g} m -> {s.reel_target_m:g} m under feedback '
                f'(kappa {s.damping_gain:g}, lambda {s.reel_rate_per_s:g} /s, '
                f'V {s.reel_speed_mps:g} m/s)')

    def on_state(self, msg: JointState):
        joints = dict(zip(msg.name, zip(msg.position, msg.velocity, msg.effort)))
        if 'tether2_length' in joints:
            (l, v, tension), th2_rate = (  # noqa: E741 (l: a length, the paper's symbol)
                joints['tether2_length'], joints['tether2_angle'][1])
            self.state = (l, v, th2_rate, tension)
        super().on_state(msg)

    def answer(self, t_ns: int):
        s, t = self.scenario, t_ns / 1e9
        l, v, th2_rate, tension = self.state  # noqa: E741 (l: a length, the paper's symbol)
        to_go = l - s.reel_target_m
        if math.isinf(self.end_s):
            if to_go <= max(abs(v), s.end_speed_mps) * self.period:
                self.law = SampledLengthLaw((t, t + self.period), (l, s.reel_target_m),
                                            (v, 0.0), (0.0, 0.0))
                self.end_s = t + self.period + s.hold_time_s
            else:
                wanted = (-min(s.reel_speed_mps, s.reel_rate_per_s * to_go + s.end_speed_mps)
                          + s.damping_gain * l * th2_rate)
                wanted = max(-s.max_reel_speed_mps, min(s.max_reel_speed_mps, wanted))
                pull = tension / s.m2_kg + self.law.a if math.isfinite(tension) else 0.0
                a = max(-self.a_max, min(self.a_max, s.pull_fraction * max(pull, 0.0),
                                         (wanted - v) / self.period))
                self.law = Parabola(t, l, v, a)
        super().answer(t_ns)


if __name__ == '__main__':
    sys.exit(main(node_class=FeedbackController))
