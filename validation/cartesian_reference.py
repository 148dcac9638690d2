"""Independent second formulation of the tethered two-mass system, used as a test oracle.

Everything here is written in the INERTIAL barycentric perifocal frame (x towards the
periapsis of Phobos's orbit about Mars, z along the orbital angular momentum), with Cartesian
positions and velocities of both masses as the state:
    s = (x1, y1, x2, y2, vx1, vy1, vx2, vy2).
None of the main formulation's equations are reused: only the parameters are read from its
dataclasses (`Elevator`, `MarsPhobosOrbit`) and the prescribed length laws are called.

Orbit (Kepler): M = M0 + n t, E - e sin E = M (Newton), Phobos relative to Mars
    d = (a (cos E - e), b sin E),  b = a sqrt(1 - e^2),
Mars sits at -mu d and Phobos at nu d (mu = GM2 / GM, nu = GM1 / GM). The anchor is on the
Mars-Phobos line, R_A from Phobos's centre towards Mars: A = nu d - R_A d / |d|.

Dynamics (Lagrange multipliers): with s1 = P1 - A, s2 = P2 - P1 and unit vectors u_i = s_i / |s_i|,
    m1 P1'' = m1 G(P1) - T1 u1 + T2 u2,    m2 P2'' = m2 G(P2) - T2 u2,
subject to h_i = (|s_i|^2 - l_i^2) / 2 = 0. The tensions solve the 2x2 linear system
h_i'' + 2 alpha h_i' + beta^2 h_i = 0 (Baumgarte-stabilised second derivative of the constraints).
"""

import math

import numpy as np
from scipy.integrate import solve_ivp

# Baumgarte gains (1/s): about 4 times the orbital mean motion (~2.3e-4 rad/s), so drift is
# pulled back on a ~1000 s time scale and stays <= ~1e-9 relative over three orbits (measured).
# Larger gains are not better here: with 1e-2 DOP853 needed ~10x more steps for the same result.
ALPHA = 1.0e-3
BETA = 1.0e-3


class KeplerOrbit:
    """Analytic Kepler motion of the primaries, with f(t = 0) = f0."""

    def __init__(self, orbit, f0: float):
        self.gm1 = orbit.gm_mars
        self.gm2 = orbit.gm_phobos
        self.gm = self.gm1 + self.gm2
        self.mu = self.gm2 / self.gm
        self.nu = self.gm1 / self.gm
        self.a = orbit.semi_major_axis
        self.e = orbit.eccentricity
        self.b = self.a * math.sqrt(1.0 - self.e * self.e)
        self.n = math.sqrt(self.gm / self.a ** 3)
        # eccentric anomaly at t = 0 on the same revolution as f0 (tan(E/2) relation)
        e0 = 2.0 * math.atan(math.sqrt((1.0 - self.e) / (1.0 + self.e)) * math.tan(0.5 * f0))
        e0 += 2.0 * math.pi * round((f0 - e0) / (2.0 * math.pi))
        self.m0 = e0 - self.e * math.sin(e0)

    def eccentric_anomaly(self, t: float) -> float:
        """Solve Kepler's equation E - e sin E = M0 + n t by Newton's method."""
        m = self.m0 + self.n * t
        ecc = m + self.e * math.sin(m)
        for _ in range(50):
            step = (ecc - self.e * math.sin(ecc) - m) / (1.0 - self.e * math.cos(ecc))
            ecc -= step
            if abs(step) < 1e-15 * max(1.0, abs(ecc)):
                break
        return ecc

    def true_anomaly(self, t: float) -> float:
        """Continuous (unwrapped) f(t): f = E + 2 atan(beta sin E / (1 - beta cos E))."""
        ecc = self.eccentric_anomaly(t)
        beta = self.e / (1.0 + math.sqrt(1.0 - self.e * self.e))
        return ecc + 2.0 * math.atan(beta * math.sin(ecc) / (1.0 - beta * math.cos(ecc)))

    def relative(self, t: float):
        """Return Phobos minus Mars: d, d', d'' (each an (x, y) tuple) from E(t).

        E' = n / (1 - e cos E), E'' = -e sin E E'^2 / (1 - e cos E).
        """
        ecc = self.eccentric_anomaly(t)
        c, s = math.cos(ecc), math.sin(ecc)
        k = 1.0 - self.e * c
        ed = self.n / k
        edd = -self.e * s * ed * ed / k
        d = (self.a * (c - self.e), self.b * s)
        dd = (-self.a * s * ed, self.b * c * ed)
        ddd = (-self.a * (c * ed * ed + s * edd), self.b * (-s * ed * ed + c * edd))
        return d, dd, ddd

    def anchor(self, t: float, anchor_radius: float):
        """Return A, A', A'' for A = nu d - R_A u, u = d / |d| (unit-vector derivatives by hand).

        r' = u.d', u' = (d' - r' u) / r, r'' = (|d'|^2 + d.d'' - r'^2) / r,
        u'' = (d'' - r'' u - 2 r' u') / r.
        """
        d, dd, ddd = self.relative(t)
        r = math.hypot(d[0], d[1])
        u = (d[0] / r, d[1] / r)
        rd = u[0] * dd[0] + u[1] * dd[1]
        ud = ((dd[0] - rd * u[0]) / r, (dd[1] - rd * u[1]) / r)
        rdd = (dd[0] ** 2 + dd[1] ** 2 + d[0] * ddd[0] + d[1] * ddd[1] - rd * rd) / r
        udd = ((ddd[0] - rdd * u[0] - 2.0 * rd * ud[0]) / r,
               (ddd[1] - rdd * u[1] - 2.0 * rd * ud[1]) / r)
        nu, ra = self.nu, anchor_radius
        return ((nu * d[0] - ra * u[0], nu * d[1] - ra * u[1]),
                (nu * dd[0] - ra * ud[0], nu * dd[1] - ra * ud[1]),
                (nu * ddd[0] - ra * udd[0], nu * ddd[1] - ra * udd[1]))

    def gravity(self, d, x: float, y: float):
        """Point-mass gravity of Mars at -mu d and Phobos at nu d, at inertial (x, y)."""
        dx1, dy1 = x + self.mu * d[0], y + self.mu * d[1]
        dx2, dy2 = x - self.nu * d[0], y - self.nu * d[1]
        q1 = dx1 * dx1 + dy1 * dy1
        q2 = dx2 * dx2 + dy2 * dy2
        k1 = self.gm1 / (q1 * math.sqrt(q1))
        k2 = self.gm2 / (q2 * math.sqrt(q2))
        return -k1 * dx1 - k2 * dx2, -k1 * dy1 - k2 * dy2


def _solve(el, kep: KeplerOrbit, t: float, s):
    """Accelerations of both masses and (T1, T2) from the Baumgarte-stabilised constraints.

    With s1'' = P1'' - A'' and s2'' = P2'' - P1'', h_i'' = |s_i'|^2 + s_i.s_i'' - l_i'^2
    - l_i l_i'' is linear in (T1, T2); h_i'' = -2 alpha h_i' - beta^2 h_i gives two equations.
    """
    x1, y1, x2, y2, vx1, vy1, vx2, vy2 = s
    m1, m2 = el.m1, el.m2
    (ax, ay), (avx, avy), (aax, aay) = kep.anchor(t, el.anchor_radius)
    d, _, _ = kep.relative(t)
    l1, l1d, l1dd = el.law1(t)
    l2, l2d, l2dd = el.law2(t)
    g1x, g1y = kep.gravity(d, x1, y1)
    g2x, g2y = kep.gravity(d, x2, y2)
    s1x, s1y = x1 - ax, y1 - ay
    s2x, s2y = x2 - x1, y2 - y1
    w1x, w1y = vx1 - avx, vy1 - avy
    w2x, w2y = vx2 - vx1, vy2 - vy1
    n1 = math.hypot(s1x, s1y)
    n2 = math.hypot(s2x, s2y)
    u1x, u1y = s1x / n1, s1y / n1
    u2x, u2y = s2x / n2, s2y / n2
    h1 = 0.5 * (n1 * n1 - l1 * l1)
    h2 = 0.5 * (n2 * n2 - l2 * l2)
    h1d = s1x * w1x + s1y * w1y - l1 * l1d
    h2d = s2x * w2x + s2y * w2y - l2 * l2d
    # targets for s_i . s_i''
    b1 = l1d * l1d + l1 * l1dd - (w1x * w1x + w1y * w1y) - 2.0 * ALPHA * h1d - BETA ** 2 * h1
    b2 = l2d * l2d + l2 * l2dd - (w2x * w2x + w2y * w2y) - 2.0 * ALPHA * h2d - BETA ** 2 * h2
    # s1'' = G1 - A'' + (-T1 u1 + T2 u2) / m1
    # s2'' = G2 - G1 - T2 u2 / m2 - (-T1 u1 + T2 u2) / m1
    s1u1 = s1x * u1x + s1y * u1y
    s1u2 = s1x * u2x + s1y * u2y
    s2u1 = s2x * u1x + s2y * u1y
    s2u2 = s2x * u2x + s2y * u2y
    a11, a12 = -s1u1 / m1, s1u2 / m1
    a21, a22 = s2u1 / m1, -s2u2 * (1.0 / m1 + 1.0 / m2)
    c1 = b1 - (s1x * (g1x - aax) + s1y * (g1y - aay))
    c2 = b2 - (s2x * (g2x - g1x) + s2y * (g2y - g1y))
    det = a11 * a22 - a12 * a21
    t1 = (c1 * a22 - a12 * c2) / det
    t2 = (a11 * c2 - a21 * c1) / det
    acc1 = (g1x + (-t1 * u1x + t2 * u2x) / m1, g1y + (-t1 * u1y + t2 * u2y) / m1)
    acc2 = (g2x - t2 * u2x / m2, g2y - t2 * u2y / m2)
    return acc1, acc2, t1, t2


def rhs(t: float, s, el, kep: KeplerOrbit) -> np.ndarray:
    """ds/dt = (v1, v2, P1'', P2'') of the constrained Newton equations."""
    acc1, acc2, _, _ = _solve(el, kep, t, s)
    return np.array((s[4], s[5], s[6], s[7], acc1[0], acc1[1], acc2[0], acc2[1]))


def _rotate(c: float, s: float, x: float, y: float):
    return c * x - s * y, s * x + c * y


def initial_state(el, t0: float, f0: float, th1: float, th2: float,
                  w1: float, w2: float) -> np.ndarray:
    """Inertial state at t0 from rotating-frame angles and rates (f0 = f at t = 0).

    In rotating components s_i = l_i e_i and ds_i/dt|rot = l_i' e_i + l_i w_i n_i with
    e_i = (-cos th_i, -sin th_i), n_i = (sin th_i, -cos th_i); the inertial rate adds
    omega x s_i = f' (-s_iy, s_ix), then both are turned by f(t0).
    """
    kep = KeplerOrbit(el.orbit, f0)
    f = kep.true_anomaly(t0)
    d, dd, _ = kep.relative(t0)
    # f' from the angular momentum: f' = (d x d') / |d|^2 (no use of the polar formulas)
    fdot = (d[0] * dd[1] - d[1] * dd[0]) / (d[0] ** 2 + d[1] ** 2)
    (ax, ay), (avx, avy), _ = kep.anchor(t0, el.anchor_radius)
    cf, sf = math.cos(f), math.sin(f)
    pos = [ax, ay]
    vel = [avx, avy]
    out = []
    for law, th, w in ((el.law1, th1, w1), (el.law2, th2, w2)):
        length, rate, _ = law(t0)
        ex, ey = -math.cos(th), -math.sin(th)
        nx, ny = math.sin(th), -math.cos(th)
        sx, sy = length * ex, length * ey
        vx = rate * ex + length * w * nx - fdot * sy
        vy = rate * ey + length * w * ny + fdot * sx
        sx, sy = _rotate(cf, sf, sx, sy)
        vx, vy = _rotate(cf, sf, vx, vy)
        pos = [pos[0] + sx, pos[1] + sy]
        vel = [vel[0] + vx, vel[1] + vy]
        out.append((pos, vel))
    (p1, v1), (p2, v2) = out
    return np.array((p1[0], p1[1], p2[0], p2[1], v1[0], v1[1], v2[0], v2[1]))


def integrate(el, f0: float, y0, t_span, t_eval, rtol: float = 1e-13,
              atol_position: float = 1e-7, atol_velocity: float = 1e-10):
    """solve_ivp(DOP853) of `rhs` from the inertial state y0 at t_span[0] (f0 = f at t = 0).

    The positions are ~9.4e6 m from the barycentre while the segments are >= 1 km, so the
    relative tolerance is tightened below the 1e-11 of the main model (an error rtol |P| in an
    inertial position is an angle error rtol |P| / l): at 1e-13 that is <= 1e-9 rad per step.
    """
    kep = KeplerOrbit(el.orbit, f0)
    atol = np.array([atol_position] * 4 + [atol_velocity] * 4)
    sol = solve_ivp(rhs, t_span, np.asarray(y0, dtype=float), method='DOP853', t_eval=t_eval,
                    args=(el, kep), rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(sol.message)
    return sol


def to_angles(el, f0: float, t: float, state):
    """(th1, th2, w1, w2, T1, T2) from an inertial state at t (f0 = f at t = 0).

    The inertial polar angle phi_i of s_i and its rate (s_i x s_i') / |s_i|^2 give
    th_i = phi_i - f - pi (wrapped to (-pi, pi]) and w_i = phi_i' - f'.
    """
    kep = KeplerOrbit(el.orbit, f0)
    f = kep.true_anomaly(t)
    d, dd, _ = kep.relative(t)
    fdot = (d[0] * dd[1] - d[1] * dd[0]) / (d[0] ** 2 + d[1] ** 2)
    (ax, ay), (avx, avy), _ = kep.anchor(t, el.anchor_radius)
    x1, y1, x2, y2, vx1, vy1, vx2, vy2 = state
    result = []
    for sx, sy, wx, wy in ((x1 - ax, y1 - ay, vx1 - avx, vy1 - avy),
                           (x2 - x1, y2 - y1, vx2 - vx1, vy2 - vy1)):
        phi = math.atan2(sy, sx)
        th = math.remainder(phi - f - math.pi, 2.0 * math.pi)
        w = (sx * wy - sy * wx) / (sx * sx + sy * sy) - fdot
        result.append((th, w))
    _, _, t1, t2 = _solve(el, kep, t, state)
    (th1, w1), (th2, w2) = result
    return th1, th2, w1, w2, t1, t2


def constraint_errors(el, f0: float, t: float, state):
    """(|P1 - A| - l1) / l1 and (|P2 - P1| - l2) / l2 at t."""
    kep = KeplerOrbit(el.orbit, f0)
    (ax, ay), _, _ = kep.anchor(t, el.anchor_radius)
    x1, y1, x2, y2 = state[0], state[1], state[2], state[3]
    l1 = el.law1(t)[0]
    l2 = el.law2(t)[0]
    return (math.hypot(x1 - ax, y1 - ay) - l1) / l1, (math.hypot(x2 - x1, y2 - y1) - l2) / l2
