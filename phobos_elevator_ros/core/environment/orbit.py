"""Keplerian relative orbit of Mars (M1) and Phobos (M2) about their barycentre.

The primaries move on a fixed ellipse, r = p / (1 + e cos f) (paper eq. 1). With
GM = G (M1 + M2), the true anomaly obeys df/dt = sqrt(GM p) / r^2 (paper eq. 3, where the printed
G (m1 + m2) is a slip for G (M1 + M2)); from it follow dr/dt = e sin f sqrt(GM/p),
d2r/dt2 = r (df/dt)^2 - GM / r^2 and d2f/dt2 = -2 (dr/dt)(df/dt) / r.
"""

from dataclasses import dataclass
from functools import cached_property
import math

import numpy as np

from . import constants
from ..integration.kernel_cache import njit

# the layout of `MarsPhobosOrbit.packed`, which the compiled kernels read
P_SEMILATUS = 0      # p = a (1 - e^2), m
P_ECCENTRICITY = 1   # e
P_GM = 2             # G (M1 + M2), m^3/s^2
P_GM_MARS = 3        # G M1, m^3/s^2
P_GM_PHOBOS = 4      # G M2, m^3/s^2
P_MU = 5             # M2 / (M1 + M2)
P_NU = 6             # M1 / (M1 + M2)
ORBIT_SIZE = 7       # fields; a model's own parameters follow them


@njit(cache=True)
def kinematics_kernel(p: float, e: float, gm: float, f: float):
    """(r, dr/dt, d2r/dt2, df/dt, d2f/dt2) at true anomaly f, for semilatus rectum p.

    Eccentricity e and GM = G (M1 + M2); compiled, so the integrator's loop can call it.
    """
    r = p / (1.0 + e * math.cos(f))
    fdot = math.sqrt(gm * p) / (r * r)
    rdot = e * math.sin(f) * math.sqrt(gm / p)
    rddot = r * fdot * fdot - gm / (r * r)
    fddot = -2.0 * rdot * fdot / r
    return r, rdot, rddot, fdot, fddot


@njit(cache=True, inline='always')
def packed_kinematics(params, f: float):
    """`kinematics_kernel` for the orbit packed at the head of `params`."""
    return kinematics_kernel(params[P_SEMILATUS], params[P_ECCENTRICITY], params[P_GM], f)


@dataclass(frozen=True)
class MarsPhobosOrbit:
    """The two primaries' orbit; SI units, `eccentricity=0` gives the circular problem."""

    gm_mars: float = constants.GM_MARS
    gm_phobos: float = constants.GM_PHOBOS
    semi_major_axis: float = constants.PHOBOS_SEMI_MAJOR_AXIS
    eccentricity: float = constants.PHOBOS_ECCENTRICITY

    @property
    def gm(self) -> float:
        """G (M1 + M2), m^3 s^-2."""
        return self.gm_mars + self.gm_phobos

    @property
    def mu(self) -> float:
        """Mass ratio M2 / (M1 + M2) (paper eq. 11); Mars sits at x = -mu r."""
        return self.gm_phobos / self.gm

    @property
    def nu(self) -> float:
        """Mass ratio M1 / (M1 + M2) = 1 - mu; Phobos sits at x = nu r."""
        return self.gm_mars / self.gm

    @property
    def semilatus_rectum(self) -> float:
        """P = a (1 - e^2), m."""
        return self.semi_major_axis * (1.0 - self.eccentricity ** 2)

    @property
    def mean_motion(self) -> float:
        """N = sqrt(GM / a^3), rad/s."""
        return math.sqrt(self.gm / self.semi_major_axis ** 3)

    @property
    def period(self) -> float:
        """Orbital period of Phobos, s."""
        return 2.0 * math.pi / self.mean_motion

    @cached_property
    def packed(self) -> np.ndarray:
        """(p, e, GM, GM_Mars, GM_Phobos, mu, nu) at P_SEMILATUS..P_NU: what the kernels take."""
        return np.array((self.semilatus_rectum, self.eccentricity, self.gm, self.gm_mars,
                         self.gm_phobos, self.mu, self.nu))

    def kinematics(self, f: float) -> tuple[float, float, float, float, float]:
        """Return (r, dr/dt, d2r/dt2, df/dt, d2f/dt2) at true anomaly f."""
        return kinematics_kernel(self.semilatus_rectum, self.eccentricity, self.gm, float(f))

    def true_anomaly_at(self, t: float, f0: float = 0.0) -> float:
        """f(t) from Kepler's equation, continuous in t (f = f0 at t = 0)."""
        e = self.eccentricity

        def eccentric(f):
            return 2.0 * math.atan(math.sqrt((1.0 - e) / (1.0 + e)) * math.tan(0.5 * f))
        turns = math.floor((f0 + math.pi) / (2.0 * math.pi))
        e0 = eccentric(f0 - 2.0 * math.pi * turns)
        mean = e0 - e * math.sin(e0) + self.mean_motion * t
        big = mean
        for _ in range(50):
            step = (big - e * math.sin(big) - mean) / (1.0 - e * math.cos(big))
            big -= step
            if abs(step) < 1e-15:
                break
        revs = math.floor((big + math.pi) / (2.0 * math.pi))
        reduced = big - 2.0 * math.pi * revs
        f = 2.0 * math.atan(math.sqrt((1.0 + e) / (1.0 - e)) * math.tan(0.5 * reduced))
        return f + 2.0 * math.pi * (revs + turns)
