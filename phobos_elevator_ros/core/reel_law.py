"""Prescribed tether-length laws l(t), each returning (l, dl/dt, d2l/dt2) in m, m/s, m/s^2.

`ThreePhaseReel` is the law of paper eqs. (37)-(39) and (44)-(46): a sinusoidal acceleration
over the ramp time t_v, constant speed V, and a sinusoidal braking over t_v. With tau = t - t0,
    accelerating  l = l_s + (4 V t_v / pi) sin^2(pi tau / (4 t_v)),  dl/dt = V sin(pi tau / (2 t_v))
    constant      l = l_s + V (tau - t_v (1 - 2/pi))
    braking       l = l_e - (4 V t_v / pi) sin^2(pi (t_f - t) / (4 t_v)),
                  dl/dt = +V sin(pi (t_f - t) / (2 t_v))
The braking form is eq. (39) rewritten about the end length l_e (identical algebraically), so
that the target is reached exactly; eq. (39) prints its speed with a minus sign, which is a
slip: the speed keeps the sign of V until it reaches zero at t_f. V carries the sign of
l_e - l_s; the travel fixes t_f = t0 + |l_e - l_s| / |V| + 2 t_v (1 - 2/pi).
"""

from dataclasses import dataclass, field
import math
from typing import Protocol

from scipy.optimize import brentq

from .errors import ConfigurationError


class LengthLaw(Protocol):
    """Anything the dynamics can ask for a segment's length and its two derivatives at t."""

    def __call__(self, t: float) -> tuple[float, float, float]:
        ...


@dataclass(frozen=True)
class ConstantLength:
    """A segment of fixed length."""

    length: float

    def __call__(self, t: float) -> tuple[float, float, float]:
        return self.length, 0.0, 0.0


@dataclass(frozen=True)
class ComplementLength:
    """total - law(t): the other segment of a classical elevator of constant total length."""

    total: float
    law: LengthLaw

    def __call__(self, t: float) -> tuple[float, float, float]:
        length, rate, accel = self.law(t)
        return self.total - length, -rate, -accel


def _check_positive(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ConfigurationError(name, value, 'must be a finite number > 0')
    return float(value)


@dataclass(frozen=True)
class ThreePhaseReel:
    """Three-phase reel law from `start` to `target` at speed magnitude `speed` (m/s)."""

    start: float
    target: float
    speed: float
    ramp_time: float
    t0: float = 0.0
    names: tuple[str, str, str, str] = ('reel_start_m', 'reel_target_m', 'reel_speed_mps',
                                        'ramp_time_s')
    velocity: float = field(init=False)
    t_end: float = field(init=False)

    def __post_init__(self):
        start = _check_positive(self.names[0], self.start)
        target = _check_positive(self.names[1], self.target)
        speed = _check_positive(self.names[2], self.speed)
        ramp = _check_positive(self.names[3], self.ramp_time)
        if not math.isfinite(self.t0):
            raise ConfigurationError('start_time_s', self.t0, 'must be finite')
        travel = abs(target - start)
        shortest = 4.0 * speed * ramp / math.pi
        if travel < shortest:
            raise ConfigurationError(
                self.names[3], self.ramp_time,
                f'the travel |{self.names[1]} - {self.names[0]}| = {travel:g} m is shorter than '
                f'the two ramps need (4 V t_v / pi = {shortest:g} m): t_v must be at most '
                f'{math.pi * travel / (4.0 * speed):g} s')
        velocity = math.copysign(speed, target - start)
        object.__setattr__(self, 'velocity', velocity)
        object.__setattr__(self, 't_end',
                           self.t0 + travel / speed + 2.0 * ramp * (1.0 - 2.0 / math.pi))

    @property
    def phase_boundaries(self) -> tuple[float, float, float, float]:
        """(t0, end of acceleration, start of braking, t_f): where d2l/dt2 may jump."""
        return (self.t0, self.t0 + self.ramp_time, self.t_end - self.ramp_time, self.t_end)

    def __call__(self, t: float) -> tuple[float, float, float]:
        v, tv = self.velocity, self.ramp_time
        if t <= self.t0:
            return self.start, 0.0, 0.0
        if t >= self.t_end:
            return self.target, 0.0, 0.0
        tau = t - self.t0
        if tau < tv:
            return (self.start + 4.0 * v * tv / math.pi * math.sin(math.pi * tau / (4.0 * tv)) ** 2,
                    v * math.sin(math.pi * tau / (2.0 * tv)),
                    math.pi * v / (2.0 * tv) * math.cos(math.pi * tau / (2.0 * tv)))
        rest = self.t_end - t
        if rest < tv:
            return (self.target
                    - 4.0 * v * tv / math.pi * math.sin(math.pi * rest / (4.0 * tv)) ** 2,
                    v * math.sin(math.pi * rest / (2.0 * tv)),
                    -math.pi * v / (2.0 * tv) * math.cos(math.pi * rest / (2.0 * tv)))
        return self.start + v * (tau - tv * (1.0 - 2.0 / math.pi)), v, 0.0

    def time_at_length(self, length: float) -> float:
        """The time at which the (monotonic) law passes `length`, by Brent's method."""
        low, high = sorted((self.start, self.target))
        if not low <= length <= high:
            raise ConfigurationError('release_length_m', length,
                                     f'must lie between {low:g} and {high:g} m, the reel travel')
        if length == self.target:
            return self.t_end
        if length == self.start:
            return self.t0
        return brentq(lambda t: self(t)[0] - length, self.t0, self.t_end, xtol=1e-9, rtol=1e-15)
