"""Small swings of the end segment and their adiabatic invariant (paper section 5.2).

For a pendulum of length l hanging towards Mars from the station B at barycentric x = b on the
primary line (circular problem, separation a, mean motion n), eq. (59) linearised gives
th'' + omega^2 th = 0 with
    omega^2(l) = (1/l) [GM1 (b + mu a)/(b + mu a - l)^3 + GM2 (b - nu a)/|b - nu a - l|^3 - b n^2].
The bracket is the restoring acceleration per radian of swing (it equals the net pull towards
Mars on a mass at the station itself, l -> 0, and is positive when B lies beyond L1). Eq. (64)
as printed has
(b - nu a - l)^3 without the absolute value; since b - nu a - l < 0 that flips the sign of
Phobos's term, which in truth opposes Mars's pull (see docs/model.md). For slow reeling
J = A^2 l^2 omega is an adiabatic invariant (eq. 70), so A(l) = C / sqrt(l^2 omega(l)) (eq. 71).
"""

import math

import numpy as np

from ..environment.orbit import MarsPhobosOrbit


def restoring_pull(orbit: MarsPhobosOrbit, b: float, l: float) -> float:  # noqa: E741 (length)
    """Return the bracket of eq. (64): restoring acceleration per radian of swing, m/s^2."""
    a = orbit.semi_major_axis
    to_mars = b + orbit.mu * a
    to_phobos = b - orbit.nu * a     # negative: B is on Mars's side of Phobos
    n2 = orbit.mean_motion ** 2
    return (orbit.gm_mars * to_mars / (to_mars - l) ** 3
            + orbit.gm_phobos * to_phobos / abs(to_phobos - l) ** 3 - b * n2)


def omega(orbit: MarsPhobosOrbit, b: float, l: float) -> float:  # noqa: E741 (l: a length)
    """Small-swing angular frequency at length l, rad/s (eq. 64, corrected)."""
    return math.sqrt(restoring_pull(orbit, b, l) / l)


def amplitude(orbit: MarsPhobosOrbit, b: float, l: float,  # noqa: E741 (l: a length)
              constant: float) -> float:
    """A(l) = C / sqrt(l^2 omega(l)) (eq. 71)."""
    return constant / math.sqrt(l * l * omega(orbit, b, l))


def invariant_constant(orbit: MarsPhobosOrbit, b: float, l0: float, a0: float) -> float:
    """C fixed by an amplitude a0 at length l0."""
    return a0 * math.sqrt(l0 * l0 * omega(orbit, b, l0))


def envelope(extrema) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Swing amplitude at each inner extremum of [(t, theta, l), ...], as (t, l, amplitude).

    The amplitude at extremum k is |theta_k - (theta_(k-1) + theta_(k+1)) / 2| / 2: the mean
    of the two neighbouring opposite extrema estimates the swing's centre, which the Coriolis
    force of reeling (the 2 l' n term of eq. 59) moves slowly off the primary line.
    """
    if len(extrema) < 3:
        empty = np.empty(0)
        return empty, empty, empty
    data = np.asarray(extrema, dtype=float)
    centre = 0.5 * (data[:-2, 1] + data[2:, 1])
    amp = 0.5 * np.abs(data[1:-1, 1] - centre)
    return data[1:-1, 0], data[1:-1, 2], amp
