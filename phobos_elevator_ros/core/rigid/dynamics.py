"""Equations of motion of the two-segment tether anchored on Phobos, and its tensions.

Geometry (paper eqs. 21-22, dimensional): the anchor A = (nu r - R_A, 0) is fixed on Phobos
(it moves with the pulsating primary line). With the unit vectors e_i = (-cos th_i, -sin th_i)
along segment i (from its inner end towards its mass) and n_i = de_i/dth_i = (sin th_i, -cos th_i),
    P1 = A + l1 e1,   P2 = P1 + l2 e2,
    P1'' = A'' + (l1'' - l1 th1'^2) e1 + (l1 th1'' + 2 l1' th1') n1, and likewise for P2 - P1.
Newton for each mass, with the inertial frame terms C(P, P') of `rotating_frame` and the
gravity g(P) of both primaries; segment i pulls its outer mass towards its inner end with T_i:
    m1 (P1'' + C1) = m1 g1 - T1 e1 + T2 e2
    m2 (P2'' + C2) = m2 g2 - T2 e2
The four scalar equations are linear in (th1'', th2'', T1, T2). With Q_i = g_i - C_i,
R1 = Q1 - A'' - (l1'' - l1 th1'^2) e1 - 2 l1' th1' n1, D = Q2 - Q1 - (l2'' - l2 th2'^2) e2
- 2 l2' th2' n2, c = cos(th1 - th2) and s = sin(th1 - th2), projecting on e1, e2, n1, n2 gives
    T2 = m1 m2 (D.e2 + c R1.e1) / (m1 + m2 s^2),    T1 = m1 R1.e1 + c T2,
    th1'' = (R1.n1 - s T2 / m1) / l1,                th2'' = (D.n2 + s T1 / m1) / l2.
The state is y = (f, th1, th2, th1', th2'): true anomaly (rad), angles (rad), rates (rad/s).
`solve` is compiled with Numba, so that the integrator's compiled step loop can call it.
"""

from dataclasses import dataclass
from functools import cached_property
import math

from numba import types
from numba.extending import overload
import numpy as np

from ..control.reel_law import law_eval, LengthLaw
from ..environment.orbit import (
    kinematics_kernel,
    MarsPhobosOrbit,
    ORBIT_SIZE,
    P_ECCENTRICITY,
    P_GM,
    P_GM_MARS,
    P_GM_PHOBOS,
    P_MU,
    P_NU,
    P_SEMILATUS,
)
from ..environment.rotating_frame import frame_terms, gravity_kernel
from ..errors import IntegrationError
from ..integration import dop853
from ..integration.kernel_cache import njit

# the layout of `Elevator.packed` = (params, law1 spec, law2 spec)
M_PARAMS, M_LAW1, M_LAW2 = 0, 1, 2
# params: orbit.packed (P_SEMILATUS..P_NU of `orbit`), then
P_ANCHOR = ORBIT_SIZE        # R_A, m: the anchor's distance from Phobos's centre
P_M1 = ORBIT_SIZE + 1        # m1, kg
P_M2 = ORBIT_SIZE + 2        # m2, kg
# the state y
Y_F, Y_TH1, Y_TH2, Y_W1, Y_W2 = 0, 1, 2, 3, 4    # f, th1, th2 (rad), th1', th2' (rad/s)
# what `solve` returns
S_TH1DD, S_TH2DD = 0, 1                  # th1'', th2'', rad/s^2
S_T1, S_T2 = 2, 3                        # T1, T2, N
S_FDOT = 4                               # df/dt, rad/s
S_X1, S_Y1, S_X2, S_Y2 = 5, 6, 7, 8      # positions of m1, m2, m
S_VX1, S_VY1, S_VX2, S_VY2 = 9, 10, 11, 12   # their velocities, m/s
S_L1, S_L2 = 13, 14                      # l1, l2, m


@dataclass(frozen=True)
class Elevator:
    """The tethered system: the primaries' orbit, the anchor, the two masses and length laws."""

    orbit: MarsPhobosOrbit
    anchor_radius: float   # R_A, m: distance of the anchor from Phobos's centre, towards Mars
    m1: float              # kg, mass at the end of segment 1
    m2: float              # kg, mass at the end of segment 2
    law1: LengthLaw        # l1(t)
    law2: LengthLaw        # l2(t)

    @cached_property
    def packed(self) -> tuple:
        """(parameters, law1.spec, law2.spec): the model as the compiled kernels take it.

        At M_PARAMS, M_LAW1, M_LAW2; parameters = orbit.packed followed by (R_A, m1, m2).
        """
        params = np.concatenate((self.orbit.packed, (self.anchor_radius, self.m1, self.m2)))
        return params, self.law1.spec, self.law2.spec


@dataclass(frozen=True)
class Kinematics:
    """Positions (m) and velocities (m/s) of both masses in the rotating frame, and tensions."""

    x1: float
    y1: float
    x2: float
    y2: float
    vx1: float
    vy1: float
    vx2: float
    vy2: float


@njit(cache=True)
def solve(t, y, params, law1, law2):
    """Core of the model, compiled.

    (th1'', th2'', T1, T2, df/dt, x1, y1, x2, y2, vx1, vy1, vx2, vy2, l1, l2) at (t, y), at
    S_TH1DD..S_L2; the caller checks that l1, l2 > 0.
    """
    f, th1, th2, w1, w2 = y[Y_F], y[Y_TH1], y[Y_TH2], y[Y_W1], y[Y_W2]
    gm_mars, gm_phobos, mu, nu = params[P_GM_MARS], params[P_GM_PHOBOS], params[P_MU], params[P_NU]
    anchor, m1, m2 = params[P_ANCHOR], params[P_M1], params[P_M2]
    r, rdot, rddot, fdot, fddot = kinematics_kernel(params[P_SEMILATUS], params[P_ECCENTRICITY],
                                                    params[P_GM], f)
    l1, l1d, l1dd = law_eval(law1, t)
    l2, l2d, l2dd = law_eval(law2, t)
    c1, s1 = math.cos(th1), math.sin(th1)
    c2, s2 = math.cos(th2), math.sin(th2)
    # e_i = (-c_i, -s_i), n_i = (s_i, -c_i)
    ax = nu * r - anchor
    x1 = ax - l1 * c1
    y1 = -l1 * s1
    vx1 = nu * rdot - l1d * c1 + l1 * w1 * s1
    vy1 = -l1d * s1 - l1 * w1 * c1
    x2 = x1 - l2 * c2
    y2 = y1 - l2 * s2
    vx2 = vx1 - l2d * c2 + l2 * w2 * s2
    vy2 = vy1 - l2d * s2 - l2 * w2 * c2
    g1x, g1y = gravity_kernel(gm_mars, gm_phobos, mu, nu, r, x1, y1)
    g2x, g2y = gravity_kernel(gm_mars, gm_phobos, mu, nu, r, x2, y2)
    k1x, k1y = frame_terms(fdot, fddot, x1, y1, vx1, vy1)
    k2x, k2y = frame_terms(fdot, fddot, x2, y2, vx2, vy2)
    q1x, q1y = g1x - k1x, g1y - k1y
    # R1 = Q1 - A'' - (l1'' - l1 w1^2) e1 - 2 l1' w1 n1
    a1 = l1dd - l1 * w1 * w1
    b1 = 2.0 * l1d * w1
    r1x = q1x - nu * rddot + a1 * c1 - b1 * s1
    r1y = q1y + a1 * s1 + b1 * c1
    a2 = l2dd - l2 * w2 * w2
    b2 = 2.0 * l2d * w2
    dx = g2x - k2x - q1x + a2 * c2 - b2 * s2
    dy = g2y - k2y - q1y + a2 * s2 + b2 * c2
    r1_e1 = -(r1x * c1 + r1y * s1)
    r1_n1 = r1x * s1 - r1y * c1
    d_e2 = -(dx * c2 + dy * s2)
    d_n2 = dx * s2 - dy * c2
    c12 = math.cos(th1 - th2)
    s12 = math.sin(th1 - th2)
    t2 = m1 * m2 * (d_e2 + c12 * r1_e1) / (m1 + m2 * s12 * s12)
    t1 = m1 * r1_e1 + c12 * t2
    th1dd = (r1_n1 - s12 * t2 / m1) / l1
    th2dd = (d_n2 + s12 * t1 / m1) / l2
    return (th1dd, th2dd, t1, t2, fdot, x1, y1, x2, y2, vx1, vy1, vx2, vy2, l1, l2)


@overload(dop853.derivative)
def _derivative(t, y, model, out):
    """dop853's right-hand side for the elevator's model = Elevator.packed.

    The guard it returns is min(l1, l2).
    """
    if not (isinstance(model, types.BaseTuple) and len(model) == 3):
        return None

    def implementation(t, y, model, out):
        s = solve(t, y, model[M_PARAMS], model[M_LAW1], model[M_LAW2])
        out[Y_F] = s[S_FDOT]
        out[Y_TH1] = y[Y_W1]
        out[Y_TH2] = y[Y_W2]
        out[Y_W1] = s[S_TH1DD]
        out[Y_W2] = s[S_TH2DD]
        return min(s[S_L1], s[S_L2])
    return implementation


@njit(cache=True)
def sampled_columns(ts, ys, params, law1, law2):
    """For states ys (N, 5) at times ts.

    Rows (t, y, l1, l1', l2, l2', T1, T2, x1, y1, x2, y2) and the shortest length met (the caller
    checks it is > 0).
    """
    out = np.empty((ts.shape[0], 16))
    shortest = np.inf
    for k in range(ts.shape[0]):
        s = solve(ts[k], ys[k], params, law1, law2)
        out[k, 0] = ts[k]
        out[k, 1:6] = ys[k]
        out[k, 6:8] = law_eval(law1, ts[k])[:2]
        out[k, 8:10] = law_eval(law2, ts[k])[:2]
        out[k, 10], out[k, 11] = s[S_T1], s[S_T2]
        out[k, 12], out[k, 13], out[k, 14], out[k, 15] = s[S_X1], s[S_Y1], s[S_X2], s[S_Y2]
        shortest = min(shortest, s[S_L1], s[S_L2])
    return out, shortest


def _solve(el: Elevator, t: float, y) -> tuple:
    out = solve(float(t), np.ascontiguousarray(y, dtype=float), *el.packed)
    if not (out[S_L1] > 0.0 and out[S_L2] > 0.0):
        raise IntegrationError(length_error(min(out[S_L1], out[S_L2]), t))
    return out


def length_error(length: float, t: float) -> str:
    return (f'segment length reached {length:.6g} m at t = {t:.6g} s: '
            'the prescribed lengths must stay > 0')


def rhs(t: float, y, el: Elevator) -> np.ndarray:
    """dy/dt for y = (f, th1, th2, th1', th2')."""
    out = _solve(el, t, y)
    return np.array((out[S_FDOT], y[Y_W1], y[Y_W2], out[S_TH1DD], out[S_TH2DD]))


def tensions(t: float, y, el: Elevator) -> tuple[float, float]:
    """(T1, T2) in newtons, positive when the segment pulls."""
    out = _solve(el, t, y)
    return out[S_T1], out[S_T2]


def evaluate(t: float, y, el: Elevator) -> tuple[float, float, float, float, Kinematics]:
    """(th1'', th2'', T1, T2, kinematics) at (t, y), for output and checks."""
    out = _solve(el, t, y)
    return (out[S_TH1DD], out[S_TH2DD], out[S_T1], out[S_T2],
            Kinematics(*out[S_X1:S_VY2 + 1]))
