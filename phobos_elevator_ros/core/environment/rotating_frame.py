"""The working frame: origin at the Mars-Phobos barycentre, x from Mars towards Phobos.

Z along the orbital angular momentum, rotating with the primary line at df/dt.

For a point at (x, y) with rotating-frame velocity (vx, vy), its inertial acceleration written
in this frame is (ax + cx, ay + cy) with the frame terms (paper eqs. 4-7, left-hand sides)
    cx = -fdot^2 x - 2 fdot vy - fddot y,
    cy = -fdot^2 y + 2 fdot vx + fddot x.
Mars is at (-mu r, 0) and Phobos at (nu r, 0).
"""

import math

from ..integration.kernel_cache import njit


@njit(cache=True)
def gravity_kernel(gm_mars: float, gm_phobos: float, mu: float, nu: float, r: float,
                   x: float, y: float):
    """Acceleration (m/s^2) of Mars's (at -mu r) and Phobos's (at nu r) point-mass gravity."""
    dx1 = x + mu * r
    dx2 = x - nu * r
    y2 = y * y
    d1 = dx1 * dx1 + y2
    d2 = dx2 * dx2 + y2
    k1 = gm_mars / (d1 * math.sqrt(d1))
    k2 = gm_phobos / (d2 * math.sqrt(d2))
    return -k1 * dx1 - k2 * dx2, -(k1 + k2) * y


@njit(cache=True)
def frame_terms(fdot: float, fddot: float, x: float, y: float,
                vx: float, vy: float) -> tuple[float, float]:
    """Centrifugal, Coriolis and Euler terms (cx, cy) that turn (ax, ay) into inertial."""
    w2 = fdot * fdot
    return (-w2 * x - 2.0 * fdot * vy - fddot * y,
            -w2 * y + 2.0 * fdot * vx + fddot * x)


@njit(cache=True)
def to_mars_inertial(mu: float, f: float, r: float, rdot: float, fdot: float,
                     x: float, y: float, vx: float, vy: float):
    """Rotating-frame state to Mars-centred, non-rotating axes (x towards Phobos's periapsis).

    Mars sits at (-mu r, 0), so it moves along the primary line at -mu dr/dt; the point's
    velocity relative to Mars in rotating axes is (vx + mu rdot - fdot y, vy + fdot (x + mu r)),
    and both vectors are then turned by the true anomaly f.
    """
    px = x + mu * r
    py = y
    wx = vx + mu * rdot - fdot * py
    wy = vy + fdot * px
    c, s = math.cos(f), math.sin(f)
    return c * px - s * py, s * px + c * py, c * wx - s * wy, s * wx + c * wy


@njit(cache=True)
def gravity_3d(gm_mars: float, gm_phobos: float, mu: float, nu: float, r: float,
               x: float, y: float, z: float):
    """gravity_kernel off the orbit plane.

    The pull of Mars (at (-mu r, 0, 0)) and Phobos (at (nu r, 0, 0)) on a point at (x, y, z),
    m/s^2.
    """
    dx1 = x + mu * r
    dx2 = x - nu * r
    s2 = y * y + z * z
    d1 = dx1 * dx1 + s2
    d2 = dx2 * dx2 + s2
    k1 = gm_mars / (d1 * math.sqrt(d1))
    k2 = gm_phobos / (d2 * math.sqrt(d2))
    return -k1 * dx1 - k2 * dx2, -(k1 + k2) * y, -(k1 + k2) * z
