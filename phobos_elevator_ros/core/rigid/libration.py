"""The collinear libration point L1 of the Mars-Phobos restricted problem.

On the primary line between the bodies, at x in (-mu a, nu a), a point at rest in the frame
rotating at the mean motion n is in equilibrium when (circular problem, separation a)
    n^2 x - GM1 / (x + mu a)^2 + GM2 / (nu a - x)^2 = 0,
solved here by Brent's method (no Hill approximation). For the elliptic problem the same point
is fixed in Nechvile's pulsating coordinates; its height above the anchor is quoted at r = a.
"""


from scipy.optimize import brentq

from ..environment.orbit import MarsPhobosOrbit


def l1_position(orbit: MarsPhobosOrbit) -> float:
    """Barycentric x of L1 (m) at separation a."""
    a, mu, nu, n = orbit.semi_major_axis, orbit.mu, orbit.nu, orbit.mean_motion

    def balance(x):
        return n * n * x - orbit.gm_mars / (x + mu * a) ** 2 + orbit.gm_phobos / (nu * a - x) ** 2

    hill = a * (mu / 3.0) ** (1.0 / 3.0)
    return brentq(balance, nu * a - 10.0 * hill, nu * a - 1e-6 * hill, xtol=1e-9, rtol=1e-15)


def l1_distance_from_phobos(orbit: MarsPhobosOrbit) -> float:
    """Distance (m) of L1 from Phobos's centre."""
    return orbit.nu * orbit.semi_major_axis - l1_position(orbit)


def hill_radius(orbit: MarsPhobosOrbit) -> float:
    """Return the L1 distance to first order, a (mu / 3)^(1/3) with a the semi-major axis, m."""
    return orbit.semi_major_axis * (orbit.mu / 3.0) ** (1.0 / 3.0)


def l1_height_above_anchor(orbit: MarsPhobosOrbit, anchor_radius: float) -> float:
    """Height (m) of L1 above an anchor `anchor_radius` from Phobos's centre."""
    return l1_distance_from_phobos(orbit) - anchor_radius
