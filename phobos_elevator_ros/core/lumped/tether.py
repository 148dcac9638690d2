"""The elastic lumped-mass tether: two segments as chains of point masses, in 3D.

Nodes j = 0..N-1 hang from the anchor A (node -1, moving with Phobos); element e joins node
e - 1 to node e. Node `i1` is the climber/station m1, node N - 1 the station/end-mass m2.
Segment 1 is elements 0..i1, segment 2 elements i1+1..N-1. Every element has an unstretched
length L_e; two of them follow the length laws, the ones that meet at m1 (where tether passes
the reel or the climber):
    L_i1(t) = l1(t) - (sum of segment 1's other elements),
    L_i1+1(t) = l2(t) - (sum of segment 2's other elements).
Node masses: m_j = M_j + rho (L_j + L_j+1) / 2 (M_j the point mass, rho the linear density).
The state is (f, u_0, u'_0, ..., u_N-1, u'_N-1): positions u_j = P_j - A and velocities
relative to the anchor, in the rotating frame of `rotating_frame` with z normal to the orbit.

Element e pulls its two ends together with (zero when slack: it never pushes)
    T_e = max(0, EA (d_e - L_e) / L_e + c_e L_e eps_e'),   d_e > L_e, else 0,
    eps_e = d_e / L_e - 1 (strain),  L_e eps_e' = d_e' - d_e L_e' / L_e,
    c_e = 2 zeta sqrt(EA / L_e * mu_e),  mu_e = m_in m_out / (m_in + m_out) (m_out at A),
zeta the damping ratio of the element's own axial mode. Each node obeys
    m_j (u_j'' + A'' + C(P_j, v_j)) = m_j g(P_j) + sum of element pulls + q_j,
with A'' = (nu r'', 0, 0), C the frame terms (in-plane; none along z) and q_j the momentum that
tether reaching the node brings: mass arriving at rate m_j' > 0 arrives with m1's velocity (the
reel or the climber it passed), q_j = m_j' (v_m1 - v_j); mass leaving leaves with the node's
own velocity (no force).
"""

from dataclasses import dataclass
import math

from numba import types
from numba.extending import overload
import numpy as np

from ..control.reel_law import law_eval
from ..environment.orbit import ORBIT_SIZE, P_GM_MARS, P_GM_PHOBOS, P_MU, P_NU, packed_kinematics
from ..environment.rotating_frame import frame_terms, gravity_3d
from ..integration import dop853
from ..integration.kernel_cache import njit

# the layout of `pack`'s model tuple
CM_PARAMS = 0        # the parameters below
CM_POINT_MASS = 1    # M_j per node, kg
CM_LENGTHS = 2       # L_e per element at the last topology change, m
CM_WORK = 3          # the kernels' scratch: tensions (N), masses, rates, lengths, N each
CM_LAW1, CM_LAW2 = 4, 5      # the length laws' specs
# its parameters: orbit.packed (P_SEMILATUS..P_NU of `orbit`), then
CP_R_A = ORBIT_SIZE          # R_A, m: the anchor's distance from Phobos's centre
CP_RHO = ORBIT_SIZE + 1      # rho, kg/m
CP_EA = ORBIT_SIZE + 2       # EA, N
CP_ZETA = ORBIT_SIZE + 3     # damping ratio of an element's axial mode
CP_I1 = ORBIT_SIZE + 4       # i1, m1's node (an integer as a float)
CP_OFF1 = ORBIT_SIZE + 5     # sum of segment 1's fixed elements, m
CP_OFF2 = ORBIT_SIZE + 6     # sum of segment 2's fixed elements, m
CP_BREAK = ORBIT_SIZE + 7    # breaking load, N
# a node's six entries in the state, after f at 0: position, then velocity relative to A
NODE_SIZE = 6


@dataclass
class Chain:
    """The chain's topology: point masses and unstretched lengths per node/element, m1's node.

    `lengths[i1]` and `lengths[i1 + 1]` are the variable elements; their stored values are
    those at the last topology change (the kernels take them from the laws).
    """

    point_mass: np.ndarray
    lengths: np.ndarray
    i1: int

    @property
    def nodes(self) -> int:
        return self.point_mass.shape[0]

    def offsets(self) -> tuple[float, float]:
        """Return the sums of each segment's fixed elements.

        The laws' lengths minus them give the variable ones.
        """
        L = self.lengths
        return float(L[:self.i1].sum()), float(L[self.i1 + 2:].sum())


@dataclass(frozen=True)
class TetherProperties:
    """rho (kg/m), EA (N), zeta (damping ratio), the longest element (m), breaking load (N)."""

    linear_density: float
    axial_stiffness: float
    damping_ratio: float
    max_element: float
    breaking_load: float = math.inf

    @property
    def min_element(self) -> float:
        """A variable element shorter than this is merged with its neighbour."""
        return 0.25 * self.max_element


def pack(orbit_packed, anchor_radius, tether: TetherProperties, chain: Chain, law1, law2):
    """Return the model tuple the kernels take.

    (params, point masses, lengths, work, law1, law2) at CM_PARAMS..CM_LAW2; work is the
    kernels' scratch (tensions, masses, rates, lengths of the last call).
    """
    off1, off2 = chain.offsets()
    params = np.concatenate((orbit_packed, (anchor_radius, tether.linear_density,
                                            tether.axial_stiffness, tether.damping_ratio,
                                            float(chain.i1), off1, off2,
                                            tether.breaking_load)))
    work = np.zeros(4 * chain.nodes)
    return (params, np.ascontiguousarray(chain.point_mass, dtype=float),
            np.ascontiguousarray(chain.lengths, dtype=float), work, law1, law2)


@njit(cache=True)
def element_lengths(t, params, lengths, law1, law2, out_len, out_rate):
    """Unstretched lengths L_e and their rates at t (only the two at m1 move)."""
    i1 = int(params[CP_I1])
    l1, l1d, _ = law_eval(law1, t)
    l2, l2d, _ = law_eval(law2, t)
    for e in range(lengths.shape[0]):
        out_len[e] = lengths[e]
        out_rate[e] = 0.0
    out_len[i1] = l1 - params[CP_OFF1]
    out_rate[i1] = l1d
    out_len[i1 + 1] = l2 - params[CP_OFF2]
    out_rate[i1 + 1] = l2d


@njit(cache=True)
def chain_forces(t, y, model, out):
    """dy/dt into `out` and the element tensions into model's work[:N].

    Returns the shortest unstretched element (the guard, > 0).
    """
    params, point_mass, lengths, work, law1, law2 = model
    n = point_mass.shape[0]
    tension = work[:n]
    mass = work[n:2 * n]
    rate = work[2 * n:3 * n]
    length = work[3 * n:]
    element_lengths(t, params, lengths, law1, law2, length, rate)
    rho, ea, zeta = params[CP_RHO], params[CP_EA], params[CP_ZETA]
    i1 = int(params[CP_I1])
    shortest = math.inf
    for j in range(n):
        right = length[j + 1] if j + 1 < n else 0.0
        mass[j] = point_mass[j] + 0.5 * rho * (length[j] + right)
        shortest = min(shortest, length[j])
    for e in range(n):
        le = length[e]
        b = 1 + NODE_SIZE * e
        dx, dy, dz = y[b], y[b + 1], y[b + 2]
        dvx, dvy, dvz = y[b + 3], y[b + 4], y[b + 5]
        if e > 0:
            a = b - NODE_SIZE
            dx -= y[a]
            dy -= y[a + 1]
            dz -= y[a + 2]
            dvx -= y[a + 3]
            dvy -= y[a + 4]
            dvz -= y[a + 5]
            mu_e = mass[e - 1] * mass[e] / (mass[e - 1] + mass[e])
        else:
            mu_e = mass[e]
        d = math.sqrt(dx * dx + dy * dy + dz * dz)
        te = 0.0
        if d > le and le > 0.0:
            k = ea / le
            ddot = (dx * dvx + dy * dvy + dz * dvz) / d
            strain_rate = ddot - rate[e] * d / le        # L_e eps_e'
            te = max(0.0, k * (d - le) + 2.0 * zeta * math.sqrt(k * mu_e) * strain_rate)
        tension[e] = te
    r, rdot, rddot, fdot, fddot = packed_kinematics(params, y[0])
    gm_mars, gm_phobos, mu, nu = params[P_GM_MARS], params[P_GM_PHOBOS], params[P_MU], params[P_NU]
    ax = nu * r - params[CP_R_A]
    avx = nu * rdot
    out[0] = fdot
    b1 = 1 + NODE_SIZE * i1
    vm1x, vm1y, vm1z = y[b1 + 3], y[b1 + 4], y[b1 + 5]
    for j in range(n):
        b = 1 + NODE_SIZE * j
        ux, uy, uz = y[b], y[b + 1], y[b + 2]
        vx, vy, vz = y[b + 3], y[b + 4], y[b + 5]
        fx, fy, fz = 0.0, 0.0, 0.0
        for e, sign in ((j, -1.0), (j + 1, 1.0)):   # element above pulls up, below pulls down
            if e >= n or tension[e] == 0.0:
                continue
            o = 1 + NODE_SIZE * e
            ex, ey, ez = y[o], y[o + 1], y[o + 2]
            if e > 0:
                ex -= y[o - NODE_SIZE]
                ey -= y[o - NODE_SIZE + 1]
                ez -= y[o - NODE_SIZE + 2]
            s = sign * tension[e] / math.sqrt(ex * ex + ey * ey + ez * ez)
            fx += s * ex
            fy += s * ey
            fz += s * ez
        m = mass[j]
        gx, gy, gz = gravity_3d(gm_mars, gm_phobos, mu, nu, r, ax + ux, uy, uz)
        cx, cy = frame_terms(fdot, fddot, ax + ux, uy, avx + vx, vy)
        arriving = 0.0                   # m_j' of mass that reaches node j through m1
        if j == i1 - 1:
            arriving = 0.5 * rho * rate[i1]
        elif j == i1 + 1:
            arriving = 0.5 * rho * rate[i1 + 1]
        if arriving > 0.0:
            fx += arriving * (vm1x - vx)
            fy += arriving * (vm1y - vy)
            fz += arriving * (vm1z - vz)
        out[b + 3] = fx / m + gx - cx - nu * rddot
        out[b + 4] = fy / m + gy - cy
        out[b + 5] = fz / m + gz
    for j in range(n):
        b = 1 + NODE_SIZE * j
        out[b], out[b + 1], out[b + 2] = y[b + 3], y[b + 4], y[b + 5]
    return shortest


@overload(dop853.derivative)
def _derivative(t, y, model, out):
    """dop853's right-hand side for the chain's model = `pack(...)`, a 6-tuple."""
    if not (isinstance(model, types.BaseTuple) and len(model) == 6):
        return None

    def implementation(t, y, model, out):
        return chain_forces(t, y, model, out)
    return implementation


def tensions(t: float, y, model) -> np.ndarray:
    """Element tensions at (t, y), N."""
    out = np.empty_like(y)
    chain_forces(float(t), np.ascontiguousarray(y, dtype=float), model, out)
    return model[CM_WORK][:model[CM_POINT_MASS].shape[0]].copy()


def m1_node(model) -> int:
    """i1, the index of m1's node (and of segment 1's last element)."""
    return int(model[CM_PARAMS][CP_I1])


def node_masses(t: float, model) -> np.ndarray:
    """m_j = M_j + rho (L_j + L_j+1) / 2 at t (kg)."""
    return node_mass(model[CM_POINT_MASS], unstretched_lengths(t, model), model[CM_PARAMS][CP_RHO])


def node_mass(point_mass, lengths, rho: float) -> np.ndarray:
    """m_j = M_j + rho (L_j + L_j+1) / 2 (kg) for point masses M_j and lengths L_e."""
    return point_mass + 0.5 * rho * (lengths + np.append(lengths[1:], 0.0))


def unstretched_lengths(t: float, model) -> np.ndarray:
    """L_e at t (m)."""
    lengths = model[CM_LENGTHS]
    n = lengths.shape[0]
    L, rate = np.empty(n), np.empty(n)
    element_lengths(float(t), model[CM_PARAMS], lengths, model[CM_LAW1], model[CM_LAW2], L,
                    rate)
    return L


def positions(y) -> np.ndarray:
    """Node positions relative to the anchor, (N, 3)."""
    return np.reshape(np.asarray(y)[1:], (-1, NODE_SIZE))[:, :3]


def velocities(y) -> np.ndarray:
    return np.reshape(np.asarray(y)[1:], (-1, NODE_SIZE))[:, 3:]


def jacobi_energy(t: float, y, model) -> float:
    """Return the Jacobi integral of the chain (circular problem, fixed lengths).

    H = sum_j m_j (|v_j|^2/2 - n^2 (x_j^2 + y_j^2)/2 - GM1/d1 - GM2/d2)
    + sum_e EA (d_e - L_e)^2 / (2 L_e) over taut elements; v in the rotating frame.
    """
    params = model[CM_PARAMS]
    r, rdot, _, fdot, _ = packed_kinematics(params, float(y[0]))
    gm_mars, gm_phobos, mu, nu = params[P_GM_MARS], params[P_GM_PHOBOS], params[P_MU], params[P_NU]
    anchor = np.array((nu * r - params[CP_R_A], 0.0, 0.0))
    p = positions(y) + anchor
    v = velocities(y) + np.array((nu * rdot, 0.0, 0.0))
    m = node_masses(t, model)
    d1 = np.linalg.norm(p - np.array((-mu * r, 0.0, 0.0)), axis=1)
    d2 = np.linalg.norm(p - np.array((nu * r, 0.0, 0.0)), axis=1)
    h = np.sum(m * (0.5 * np.sum(v * v, axis=1) - 0.5 * fdot ** 2 * (p[:, 0] ** 2 + p[:, 1] ** 2)
                    - gm_mars / d1 - gm_phobos / d2))
    L = unstretched_lengths(t, model)
    chords = np.linalg.norm(np.diff(np.vstack((np.zeros(3), positions(y))), axis=0), axis=1)
    stretch = np.maximum(chords - L, 0.0)
    return float(h + np.sum(params[CP_EA] * stretch ** 2 / (2.0 * L)))


def direction(theta: float, phi: float) -> np.ndarray:
    """Return the unit vector along a segment (from its inner end towards its mass).

    The rigid model's e = (-cos th, -sin th) tilted by phi out of the orbit plane (towards +z).
    """
    return np.array((-math.cos(theta) * math.cos(phi), -math.sin(theta) * math.cos(phi),
                     math.sin(phi)))


def divide(length: float, max_element: float) -> np.ndarray:
    """Cut a segment of unstretched `length` into the fewest equal elements <= max_element."""
    count = max(1, math.ceil(length / max_element * (1.0 - 1e-12)))
    return np.full(count, length / count)


@dataclass
class ChainStart:
    """Initial layout: the chain, node positions (N, 3) and velocities (N, 3) rel. to A."""

    chain: Chain
    u: np.ndarray
    v: np.ndarray
    f0: float = 0.0

    def state(self) -> np.ndarray:
        return np.concatenate(([self.f0], np.hstack((self.u, self.v)).ravel()))


def straight_start(m1, m2, l1, l2, l1_rate, l2_rate, angles, rates, tension, tether, f0=0.0):
    """Nodes on the straight chords of the angles (th1, phi1, th2, phi2).

    Each segment stretched by its tension T_i / EA, moving as the rigid chords do at rates (th1',
    th2').
    """
    th1, ph1, th2, ph2 = angles
    w1, w2 = rates
    seg1, seg2 = divide(l1, tether.max_element), divide(l2, tether.max_element)
    point_mass = np.zeros(seg1.size + seg2.size)
    i1 = seg1.size - 1
    point_mass[i1], point_mass[-1] = m1, m2
    chain = Chain(point_mass, np.concatenate((seg1, seg2)), i1)
    u = np.empty((chain.nodes, 3))
    v = np.empty((chain.nodes, 3))
    e1, e2 = direction(th1, ph1), direction(th2, ph2)
    n1 = np.array((math.sin(th1) * math.cos(ph1), -math.cos(th1) * math.cos(ph1), 0.0))
    n2 = np.array((math.sin(th2) * math.cos(ph2), -math.cos(th2) * math.cos(ph2), 0.0))
    k1 = 1.0 + max(tension[0], 0.0) / tether.axial_stiffness
    k2 = 1.0 + max(tension[1], 0.0) / tether.axial_stiffness
    s1 = np.cumsum(seg1) * k1
    u[:i1 + 1] = s1[:, None] * e1
    v[:i1 + 1] = s1[:, None] * w1 * n1
    v[i1] += l1_rate * k1 * e1
    s2 = np.cumsum(seg2) * k2
    u[i1 + 1:] = u[i1] + s2[:, None] * e2
    v[i1 + 1:] = v[i1] + s2[:, None] * w2 * n2 + l2_rate * k2 * e2
    return ChainStart(chain, u, v, f0)
