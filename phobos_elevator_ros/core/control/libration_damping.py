"""Libration damping: a sampled feedback reel law that damps the swing through the reel.

At each control instant t_k the law reads the measured state (what /elevator/joint_states
carries) and commands the reeled length l for [t_k, t_k + T] as a parabola,
    l(t_k + tau) = l_k + l'_k tau + a tau^2 / 2,
    a = clip((v* - l'_k) / T, -a_max, a_out),   v* = clip(v_nom + kappa w, -v_max, v_max),
    v_nom = sign(l_e - l_k) min(V, lambda |l_e - l_k| + v_end, th_L P(l_k) / (2 n)),
where w is the transverse speed of what swings about the reel's pivot (hovering: the
end-mass about the station, w = l2 th2'; classical: the centre of mass of climber and station
about the anchor, w = l1 th1' + m2 / (m1 + m2) l2 th2', in which the climber's fast whip on a
short segment, a mode the sampled law cannot follow, cancels). With w = l th', eq. (59) linearised,
    th'' + 2 (l'/l)(n + th') + omega^2 th = 0,
gains from l'/l = ... + kappa th' the damping 2 n kappa th' through the Coriolis force of
reeling, against the wind-up 2 (l'/l) th' of reeling in; lambda keeps the relative rate
|l'|/l below it (docs/model.md derives it, with the eccentricity). The last cap (hovering only)
is the speed at which the Coriolis force 2 n l' would lean the segment by th_L against its
restoring pull P(l) = omega^2 l (the bracket of eq. 64).
a_max = min(max_reel_accel_mps2, pi V / (2 t_v)); in the hovering configuration an outward
acceleration is also held below pull_fraction times the net pull on the end-mass at l_k, so
segment 2 stays taut by construction. Near the target the law ends with a quintic to rest at
l_e, no faster than those limits allow; after it (and hold_time_s) the manoeuvre is complete.
"""

from dataclasses import dataclass
import math

import numpy as np

from .reel_law import SampledLengthLaw
from ..environment.orbit import MarsPhobosOrbit
from ..rigid.adiabatic import restoring_pull

QUINTIC_PEAK = 64          # samples of the final quintic checked against the limits


@dataclass(frozen=True)
class Measurement:
    """The state as /elevator/joint_states carries it.

    Angles (rad), rates (rad/s), lengths (m), length rates (m/s), tensions (N).
    """

    theta1: float
    theta2: float
    theta1_rate: float
    theta2_rate: float
    l1: float
    l1_rate: float
    l2: float
    l2_rate: float
    tension1: float
    tension2: float

    @classmethod
    def from_joints(cls, position, velocity, effort) -> 'Measurement':
        """Read the state from the joint arrays.

        Ordered tether1_angle, tether2_angle, tether1_length, tether2_length (efforts: the
        lengths' tensions).
        """
        th1, th2, l1, l2 = position
        w1, w2, v1, v2 = velocity
        return cls(th1, th2, w1, w2, l1, v1, l2, v2, effort[2], effort[3])


def station_position(s) -> float:
    """Barycentric x of the station B of a hovering scenario (circular problem), m."""
    return s.orbit.nu * s.semi_major_axis_m - s.anchor_radius_m - s.l1_m


def net_pull(orbit: MarsPhobosOrbit, b: float, l: float) -> float:  # noqa: E741 (l: a length)
    """Pull towards Mars per unit mass on a mass at rest on the primary line l below the station.

    The station is at x = b (circular problem): GM1 / (x + mu a)^2 - GM2 / (nu a - x)^2 - n^2 x.
    """
    a, x = orbit.semi_major_axis, b - l
    return (orbit.gm_mars / (x + orbit.mu * a) ** 2 - orbit.gm_phobos / (orbit.nu * a - x) ** 2
            - orbit.mean_motion ** 2 * x)


class LibrationDamping:
    """The law of the module docstring for one scenario.

    `command` answers each control instant in turn (the final quintic makes it stateful).
    """

    def __init__(self, s):
        self.s = s
        self.period_ns = s.control_period_ns
        self.period = self.period_ns / 1e9
        self.hovering = s.configuration == 'hovering'
        self.accel = min(s.max_reel_accel_mps2,
                         math.pi * s.reel_speed_mps / (2.0 * s.ramp_time_s))
        self.b = station_position(s) if self.hovering else 0.0
        self.final: SampledLengthLaw | None = None
        self.final_end_s = math.inf
        self.timed_out = False

    def outward_limit(self, l: float) -> float:  # noqa: E741 (l: a length, the paper's symbol)
        """Largest outward reel acceleration at length l, m/s^2."""
        if not self.hovering:
            return self.accel
        pull = net_pull(self.s.orbit, self.b, l)
        return min(self.accel, max(self.s.pull_fraction * pull, 0.0))

    def reeled(self, m: Measurement) -> tuple[float, float]:
        return (m.l2, m.l2_rate) if self.hovering else (m.l1, m.l1_rate)

    def transverse_speed(self, m: Measurement) -> float:
        """W of the module docstring, m/s."""
        if self.hovering:
            return m.l2 * m.theta2_rate
        s = self.s
        return m.l1 * m.theta1_rate + s.m2_kg / (s.m1_kg + s.m2_kg) * m.l2 * m.theta2_rate

    def rate_wanted(self, m: Measurement) -> float:
        """v* = clip(v_nom + kappa w, -v_max, v_max)."""
        s = self.s
        l, _ = self.reeled(m)  # noqa: E741 (l: a length, the paper's symbol)
        to_go = s.reel_target_m - l
        speed = min(s.reel_speed_mps, s.reel_rate_per_s * abs(to_go) + s.end_speed_mps)
        if self.hovering:
            orbit = s.orbit
            lean = s.lean_angle_rad * restoring_pull(orbit, self.b, l) / (2 * orbit.mean_motion)
            speed = min(speed, max(lean, s.end_speed_mps))
        nominal = math.copysign(speed, to_go)
        wanted = nominal + s.damping_gain * self.transverse_speed(m)
        return min(max(wanted, -s.max_reel_speed_mps), s.max_reel_speed_mps)

    def command(self, t_ns: int, m: Measurement) -> list | None:
        """Points (t, l, l', l'') for [t_k, t_k + T] at t_k = t_ns.

        Or None once the manoeuvre is complete (final quintic done and hold_time_s over, or
        max_duration_s).
        """
        s = self.s
        t_a, t_b = t_ns / 1e9, (t_ns + self.period_ns) / 1e9
        if t_a >= self.final_end_s + s.hold_time_s:
            return None
        if t_a >= s.start_time_s + s.max_duration_s:
            self.timed_out = True
            return None
        l, v = self.reeled(m)  # noqa: E741 (l: a length, the paper's symbol)
        if t_a < s.start_time_s:
            return [(t_a, l, 0.0, 0.0), (t_b, l, 0.0, 0.0)]
        if self.final is None and self._near_target(l, v):
            self.final = self._final_quintic(t_ns, l, v)
            self.final_end_s = self.final.times[-1]
        if self.final is not None:
            times = sorted({t_a, t_b} | {t for t in self.final.times if t_a < t < t_b})
            return [(t, *self.final(t)) for t in times]
        a = (self.rate_wanted(m) - v) / self.period
        a = min(max(a, -self.accel), self.outward_limit(l))
        T = self.period
        return [(t_a, l, v, a), (t_b, l + v * T + 0.5 * a * T * T, v + a * T, a)]

    def _braking_limit(self) -> float:
        return min(self.accel, self.outward_limit(self.s.reel_target_m))

    def _near_target(self, l: float, v: float) -> bool:  # noqa: E741 (l: a length)
        """Whether the final approach starts now.

        One more period at this rate would leave less than the braking distance 0.75 v^2 / a_b of
        the final quintic.
        """
        to_go = self.s.reel_target_m - l
        if to_go * v <= 0.0:
            return abs(to_go) <= self.s.end_speed_mps * self.period
        return abs(to_go) - abs(v) * self.period <= 0.75 * v * v / self._braking_limit()

    def _final_quintic(self, t_ns: int, l: float,  # noqa: E741 (l: a length)
                       v: float) -> SampledLengthLaw:
        """Return the quintic from (l, v, 0) to (l_e, 0, 0).

        Its duration starts at 2 |l_e - l| / |v| (peak deceleration 0.75 v^2 / |l_e - l|) and grows
        by 1.25 until its acceleration and rate stay within the limits.
        """
        s = self.s
        to_go = s.reel_target_m - l
        limit = self._braking_limit()
        duration = 2.0 * abs(to_go) / abs(v) if to_go * v > 0.0 else self.period
        while True:
            end_ns = t_ns + max(1, round(duration * 1e9))
            law = SampledLengthLaw((t_ns / 1e9, end_ns / 1e9), (l, s.reel_target_m), (v, 0.0),
                                   (0.0, 0.0))
            samples = np.array([law(t)[1:] for t in np.linspace(law.times[0], law.times[1],
                                                                QUINTIC_PEAK)])
            if (np.abs(samples[:, 1]).max() <= limit * (1 + 1e-9)
                    and np.abs(samples[:, 0]).max() <= s.max_reel_speed_mps):
                return law
            duration *= 1.25
