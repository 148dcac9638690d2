"""Checks of a reel command.

Its points (t, l, l', l'') against the reel's current state, the reel's limits and the scenario's
geometry, over the whole quintic Hermite law they define.

Between two points t_k < t_k+1 (h = t_k+1 - t_k, s = (t - t_k) / h) the length is the quintic
p(s) = sum of the Hermite basis times (l_k, h l'_k, h^2 l''_k, l_k+1, h l'_k+1, h^2 l''_k+1)
that `reel_law.SampledLengthLaw` integrates, so l' = p'(s) / h and l'' = p''(s) / h^2. A command
is accepted only if
- its first point continues the current length and rate (within LENGTH_TOL_M and
  RATE_TOL_MPS, plus 1e-9 relative), the acceleration being free to jump;
- two points at the same instant agree on length and rate (they may differ in acceleration);
- everywhere between its points, |l'| <= max_reel_speed_mps, |l''| <= max_reel_accel_mps2 and
  the length stays inside `scenario.reel_length_bounds` (the rules `--set` enforces).
The extremes of p, p' and p'' on each interval are found at the interval's ends and at the
roots of the next derivative (sign changes on a 64-cell grid, refined by bisection).
"""

import math

import numpy as np

from ..integration.kernel_cache import njit
from ..scenario import reel_length_bounds, Scenario

LENGTH_TOL_M = 1e-6        # continuity of the first point with the current length
RATE_TOL_MPS = 1e-6        # ... and with the current rate
_RELATIVE = 1e-9
_GRID = 64

# power-basis coefficients (s^0 .. s^5) of the six quintic Hermite basis polynomials
_BASIS = np.array((
    (1.0, 0.0, 0.0, -10.0, 15.0, -6.0),       # l_k
    (0.0, 1.0, 0.0, -6.0, 8.0, -3.0),         # h l'_k
    (0.0, 0.0, 0.5, -1.5, 1.5, -0.5),         # h^2 l''_k
    (0.0, 0.0, 0.0, 10.0, -15.0, 6.0),        # l_k+1
    (0.0, 0.0, 0.0, -4.0, 7.0, -3.0),         # h l'_k+1
    (0.0, 0.0, 0.0, 0.5, -1.0, 0.5),          # h^2 l''_k+1
))


class CommandError(ValueError):
    """A reel command that must not be integrated; the message says why."""


@njit(cache=True)
def _horner(c, s):
    value = 0.0
    for i in range(c.shape[0] - 1, -1, -1):
        value = value * s + c[i]
    return value


@njit(cache=True)
def _derivative(c):
    d = np.zeros(max(c.shape[0] - 1, 1))
    for i in range(1, c.shape[0]):
        d[i - 1] = i * c[i]
    return d


@njit(cache=True)
def _unit_range(c):
    """(min, max) of the polynomial with coefficients c on [0, 1]."""
    lo = min(_horner(c, 0.0), _horner(c, 1.0))
    hi = max(_horner(c, 0.0), _horner(c, 1.0))
    d = _derivative(c)
    a, fa = 0.0, _horner(d, 0.0)
    for k in range(1, _GRID + 1):
        b = k / _GRID
        fb = _horner(d, b)
        if fa == 0.0 or (fa > 0.0) != (fb > 0.0):
            x0, x1, f0 = a, b, fa
            for _ in range(60):
                m = 0.5 * (x0 + x1)
                fm = _horner(d, m)
                if (fm > 0.0) == (f0 > 0.0):
                    x0, f0 = m, fm
                else:
                    x1 = m
            value = _horner(c, 0.5 * (x0 + x1))
            lo, hi = min(lo, value), max(hi, value)
        a, fa = b, fb
    return lo, hi


@njit(cache=True)
def hermite_ranges(ts, vals, basis):
    """Extremes over the law through samples ts (n,) of vals (n, 3) = (l, l', l'').

    (l min, l max, l' min, l' max, l'' min, l'' max), the samples included.
    """
    out = np.empty(6)
    for j in range(3):
        out[2 * j] = vals[:, j].min()
        out[2 * j + 1] = vals[:, j].max()
    for k in range(ts.shape[0] - 1):
        h = ts[k + 1] - ts[k]
        if h <= 0.0:
            continue
        weights = np.array((vals[k, 0], h * vals[k, 1], h * h * vals[k, 2],
                            vals[k + 1, 0], h * vals[k + 1, 1], h * h * vals[k + 1, 2]))
        c = weights @ basis
        dc = _derivative(c)
        ddc = _derivative(dc)
        for j, (poly, scale) in enumerate(((c, 1.0), (dc, 1.0 / h), (ddc, 1.0 / (h * h)))):
            lo, hi = _unit_range(poly)
            out[2 * j] = min(out[2 * j], lo * scale)
            out[2 * j + 1] = max(out[2 * j + 1], hi * scale)
    return out


def warm_up() -> None:
    """Compile (or load from Numba's cache) the range kernel now.

    Not inside the first lockstep period, where seconds of compilation would stall the run.
    """
    hermite_ranges(np.array((0.0, 1.0)), np.array(((1.0, 0.0, 0.0), (1.0, 0.0, 0.0))), _BASIS)


def _close(a: float, b: float, tolerance: float) -> bool:
    return abs(a - b) <= tolerance + _RELATIVE * max(abs(a), abs(b))


def check_points(points, current, s: Scenario) -> None:
    """Raise CommandError unless the points (t, l, l', l'') of one command fit the reel.

    The points, ascending in t, must continue `current` = (l, l') of the reel at points[0]'s
    instant and keep the whole law inside the scenario's limits and geometry (see the module's
    docstring).
    """
    t0, l0, v0, _ = points[0]
    if not _close(l0, current[0], LENGTH_TOL_M):
        raise CommandError(f'first point: length {l0!r} m does not continue the current '
                           f'length {current[0]!r} m (tolerance {LENGTH_TOL_M:g} m)')
    if not _close(v0, current[1], RATE_TOL_MPS):
        raise CommandError(f'first point: rate {v0!r} m/s does not continue the current '
                           f'rate {current[1]!r} m/s (tolerance {RATE_TOL_MPS:g} m/s)')
    for i in range(1, len(points)):
        t, l, v, _ = points[i]  # noqa: E741 (l: a length, the paper's symbol)
        if t == points[i - 1][0] and not (_close(l, points[i - 1][1], LENGTH_TOL_M) and
                                          _close(v, points[i - 1][2], RATE_TOL_MPS)):
            raise CommandError(f'points {i - 1} and {i}: the same instant t = {t:g} s with '
                               'different lengths or rates (only the acceleration may jump)')
    ts = np.array([p[0] for p in points], dtype=float)
    vals = np.array([p[1:] for p in points], dtype=float).reshape(-1, 3)
    lmin, lmax, vmin, vmax, amin, amax = hermite_ranges(ts, vals, _BASIS)
    speed = s.max_reel_speed_mps * (1.0 + _RELATIVE)
    if max(-vmin, vmax) > speed:
        raise CommandError(f'rate reaches {max(-vmin, vmax):.6g} m/s between the points, beyond '
                           f'max_reel_speed_mps = {s.max_reel_speed_mps:g}')
    accel = s.max_reel_accel_mps2 * (1.0 + _RELATIVE)
    if max(-amin, amax) > accel:
        raise CommandError(f'acceleration reaches {max(-amin, amax):.6g} m/s^2 between the '
                           f'points, beyond max_reel_accel_mps2 = {s.max_reel_accel_mps2:g}')
    low, high, rule = reel_length_bounds(s)
    if not (lmin > low and lmax < high) or not math.isfinite(lmin + lmax):
        raise CommandError(f'length runs over [{lmin:.6g}, {lmax:.6g}] m between the points: '
                           f'it must stay in ({low:g}, {high:.6g}) m ({rule})')
