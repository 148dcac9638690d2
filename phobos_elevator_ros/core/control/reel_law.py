"""Prescribed tether-length laws l(t), each returning (l, dl/dt, d2l/dt2) in m, m/s, m/s^2.

`ThreePhaseReel` is the law of paper eqs. (37)-(39) and (44)-(46): a sinusoidal acceleration
over the ramp time t_v, constant speed V, and a sinusoidal braking over t_v. With tau = t - t0,
    accelerating  l = l_s + (4 V t_v / pi) sin^2(pi tau / (4 t_v)),
                  dl/dt = V sin(pi tau / (2 t_v))
    constant      l = l_s + V (tau - t_v (1 - 2/pi))
    braking       l = l_e - (4 V t_v / pi) sin^2(pi (t_f - t) / (4 t_v)),
                  dl/dt = +V sin(pi (t_f - t) / (2 t_v))
The braking form is eq. (39) rewritten about the end length l_e (identical algebraically), so
that the target is reached exactly; eq. (39) prints its speed with a minus sign, which is a
slip: the speed keeps the sign of V until it reaches zero at t_f. V carries the sign of
l_e - l_s; the travel fixes t_f = t0 + |l_e - l_s| / |V| + 2 t_v (1 - 2/pi).
"""

from dataclasses import dataclass, field
from functools import cached_property
import math
from typing import Protocol

import numpy as np
from scipy.optimize import brentq

from ..errors import ConfigurationError
from ..integration.kernel_cache import njit

# A law's compiled form `spec` = (head, times, values): the law is
# head[L_OFFSET] + head[L_SCALE] * base(t) (a complement is the same base with another offset
# and sign), base the kind's law of its arguments from L_ARGS on; `times` and `values` (t, and
# rows of (l, l', l'')) are the samples of a SAMPLED law.
L_KIND = 0           # CONSTANT, THREE_PHASE or SAMPLED
L_OFFSET = 1         # m
L_SCALE = 2          # 1 or -1
L_ARGS = 3           # CONSTANT: l (m); THREE_PHASE: the fields of `ThreePhaseReel.spec`
L_SIZE = 9
CONSTANT, THREE_PHASE, SAMPLED = 0.0, 1.0, 2.0
_NO_SAMPLES = (np.zeros(1), np.zeros((1, 3)))


def _spec(kind: float, *args, times=None, values=None) -> tuple:
    head = np.zeros(L_SIZE)
    head[L_KIND], head[L_OFFSET], head[L_SCALE] = kind, 0.0, 1.0
    head[L_ARGS:L_ARGS + len(args)] = args
    if times is None:
        return (head, *_NO_SAMPLES)
    return (head, np.ascontiguousarray(times, dtype=float),
            np.ascontiguousarray(values, dtype=float))


@njit(cache=True)
def _three_phase(start, target, v, tv, t0, t_end, t):
    if t <= t0:
        return start, 0.0, 0.0
    if t >= t_end:
        return target, 0.0, 0.0
    tau = t - t0
    if tau < tv:
        return (start + 4.0 * v * tv / math.pi * math.sin(math.pi * tau / (4.0 * tv)) ** 2,
                v * math.sin(math.pi * tau / (2.0 * tv)),
                math.pi * v / (2.0 * tv) * math.cos(math.pi * tau / (2.0 * tv)))
    rest = t_end - t
    if rest < tv:
        return (target - 4.0 * v * tv / math.pi * math.sin(math.pi * rest / (4.0 * tv)) ** 2,
                v * math.sin(math.pi * rest / (2.0 * tv)),
                -math.pi * v / (2.0 * tv) * math.cos(math.pi * rest / (2.0 * tv)))
    return start + v * (tau - tv * (1.0 - 2.0 / math.pi)), v, 0.0


@njit(cache=True)
def _quintic_hermite(ts, vals, t):
    """Return the quintic through (l, l', l'') at the two samples around t; held outside them."""
    n = ts.shape[0]
    if t < ts[0]:
        return vals[0, 0], 0.0, 0.0
    if t > ts[n - 1]:
        return vals[n - 1, 0], 0.0, 0.0
    if t == ts[n - 1]:
        return vals[n - 1, 0], vals[n - 1, 1], vals[n - 1, 2]
    k = np.searchsorted(ts, t, side='right') - 1
    h = ts[k + 1] - ts[k]
    s = (t - ts[k]) / h
    p0, v0, a0 = vals[k, 0], vals[k, 1] * h, vals[k, 2] * h * h
    p1, v1, a1 = vals[k + 1, 0], vals[k + 1, 1] * h, vals[k + 1, 2] * h * h
    s2, s3 = s * s, s * s * s
    s4, s5 = s3 * s, s3 * s2
    h00 = 1 - 10 * s3 + 15 * s4 - 6 * s5
    h10 = s - 6 * s3 + 8 * s4 - 3 * s5
    h20 = 0.5 * (s2 - 3 * s3 + 3 * s4 - s5)
    h01 = 10 * s3 - 15 * s4 + 6 * s5
    h11 = -4 * s3 + 7 * s4 - 3 * s5
    h21 = 0.5 * (s3 - 2 * s4 + s5)
    d00 = -30 * s2 + 60 * s3 - 30 * s4
    d10 = 1 - 18 * s2 + 32 * s3 - 15 * s4
    d20 = 0.5 * (2 * s - 9 * s2 + 12 * s3 - 5 * s4)
    d11 = -12 * s2 + 28 * s3 - 15 * s4
    d21 = 0.5 * (3 * s2 - 8 * s3 + 5 * s4)
    e00 = -60 * s + 180 * s2 - 120 * s3
    e10 = -36 * s + 96 * s2 - 60 * s3
    e20 = 0.5 * (2 - 18 * s + 36 * s2 - 20 * s3)
    e11 = -24 * s + 84 * s2 - 60 * s3
    e21 = 0.5 * (6 * s - 24 * s2 + 20 * s3)
    pos = h00 * p0 + h10 * v0 + h20 * a0 + h01 * p1 + h11 * v1 + h21 * a1
    vel = (d00 * p0 + d10 * v0 + d20 * a0 - d00 * p1 + d11 * v1 + d21 * a1) / h
    acc = (e00 * p0 + e10 * v0 + e20 * a0 - e00 * p1 + e11 * v1 + e21 * a1) / (h * h)
    return pos, vel, acc


@njit(cache=True)
def law_eval(spec, t):
    """(l, dl/dt, d2l/dt2) of a law's compiled form at t."""
    p, ts, vals = spec
    if p[L_KIND] == CONSTANT:
        base = (p[L_ARGS], 0.0, 0.0)
    elif p[L_KIND] == THREE_PHASE:
        base = _three_phase(p[L_ARGS], p[L_ARGS + 1], p[L_ARGS + 2], p[L_ARGS + 3],
                            p[L_ARGS + 4], p[L_ARGS + 5], t)
    else:
        base = _quintic_hermite(ts, vals, t)
    offset, scale = p[L_OFFSET], p[L_SCALE]
    return offset + scale * base[0], scale * base[1], scale * base[2]


class _CompiledLaw:
    """A law evaluated through its compiled form, so Python and the integrator agree exactly."""

    def __call__(self, t: float) -> tuple[float, float, float]:
        return law_eval(self.spec, float(t))


class LengthLaw(Protocol):
    """Anything the dynamics can ask for a segment's length and its two derivatives at t.

    `spec` is the same law in the compiled form `law_eval` reads.
    """

    spec: tuple

    def __call__(self, t: float) -> tuple[float, float, float]:
        ...


@dataclass(frozen=True)
class ConstantLength(_CompiledLaw):
    """A segment of fixed length."""

    length: float

    @cached_property
    def spec(self) -> tuple:
        return _spec(CONSTANT, self.length)


@dataclass(frozen=True)
class ComplementLength(_CompiledLaw):
    """total - law(t): the other segment of a classical elevator of constant total length."""

    total: float
    law: LengthLaw

    @cached_property
    def spec(self) -> tuple:
        head, times, values = self.law.spec
        head = head.copy()
        head[L_OFFSET], head[L_SCALE] = self.total - head[L_OFFSET], -head[L_SCALE]
        return head, times, values


def ramps_fit(travel: float, speed: float, ramp_time: float) -> bool:
    """Whether a travel leaves room for both ramps.

    |l_e - l_s| >= 4 V t_v / pi (to 1e-12, so that t_v = pi |l_e - l_s| / (4 V) itself fits
    whatever the rounding).
    """
    return travel >= 4.0 * speed * ramp_time / math.pi * (1.0 - 1e-12)


def _check_positive(name: str, value: float) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise ConfigurationError(name, value, 'must be a finite number > 0')
    return float(value)


@dataclass(frozen=True)
class ThreePhaseReel(_CompiledLaw):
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
        if not ramps_fit(travel, speed, ramp):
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

    @cached_property
    def spec(self) -> tuple:
        """The arguments at L_ARGS: l_s (m), l_e (m), V (m/s), t_v (s), t0 (s), t_f (s)."""
        return _spec(THREE_PHASE, self.start, self.target, self.velocity, self.ramp_time,
                     self.t0, self.t_end)

    @cached_property
    def _ramp_times(self) -> dict:
        """per_ramp -> the instants sampled on the two ramps, found at their first use."""
        return {}

    def command_points(self, t_a: float, t_b: float, per_ramp: int = 8) -> list:
        """Sample (t, l, l', l'') of the law over [t_a, t_b] for a reel command.

        The constant-speed phase needs only its ends (the Hermite interpolant is then exact);
        each ramp gets `per_ramp` intervals. Where l'' jumps (t0 and t_f) the instant appears
        twice, first with the value before the jump, then with the value after it.
        """
        t0, t1, t2, tf = self.phase_boundaries
        times = {t_a, t_b} | {b for b in (t0, t1, t2, tf) if t_a < b < t_b}
        ramps = self._ramp_times.get(per_ramp)
        if ramps is None:
            ramps = self._ramp_times[per_ramp] = [
                t for lo, hi in ((t0, t1), (t2, tf))
                for t in np.linspace(lo, hi, per_ramp + 1).tolist()]
        times |= {t for t in ramps if t_a < t < t_b}
        jump = math.pi * self.velocity / (2.0 * self.ramp_time)
        points = []
        for t in sorted(times):
            l, v, a = self(t)  # noqa: E741 (l: a length, the paper's symbol)
            if t == t0 and t_a < t <= t_b:
                points.append((t, l, v, 0.0))
            if t == tf and t_a <= t < t_b:
                points.append((t, l, v, -jump))
            if t == t0 and t < t_b:
                a = jump
            points.append((t, l, v, a))
        return points

    def time_at_length(self, length: float) -> float:
        """Return the time at which the (monotonic) law passes `length`, by Brent's method."""
        low, high = sorted((self.start, self.target))
        if not low <= length <= high:
            raise ConfigurationError('release_length_m', length,
                                     f'must lie between {low:g} and {high:g} m, the reel travel')
        if length == self.target:
            return self.t_end
        if length == self.start:
            return self.t0
        return brentq(lambda t: self(t)[0] - length, self.t0, self.t_end, xtol=1e-9, rtol=1e-15)


@dataclass(frozen=True)
class SampledLengthLaw(_CompiledLaw):
    """A length law through samples (t, l, dl/dt, d2l/dt2), as a reel command carries them.

    Between two samples the law is the quintic Hermite polynomial matching l, l' and l'' at
    both ends; before the first sample it holds the first length, after the last the last
    length at rest (the dynamics node's "hold the last command").
    """

    times: tuple
    lengths: tuple
    rates: tuple
    accels: tuple

    @classmethod
    def from_law(cls, law: LengthLaw, times) -> 'SampledLengthLaw':
        """Sample another law at `times` (how a controller builds its command)."""
        values = [law(t) for t in times]
        return cls(tuple(times), *(tuple(v[i] for v in values) for i in range(3)))

    @cached_property
    def spec(self) -> tuple:
        return _spec(SAMPLED, times=self.times,
                     values=np.column_stack((self.lengths, self.rates, self.accels)))
