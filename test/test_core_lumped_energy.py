"""The lumped tether's Jacobi integral (issue 12, item 2).

Conserved without damping on fixed lengths in the circular problem, only decreasing with damping.
"""

from lumped_helpers import fixed_chain
import numpy as np
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.lumped.tether import jacobi_energy, positions, TetherProperties
from phobos_elevator_ros.core.scenario import TETHER_AXIAL_STIFFNESS, TETHER_LINEAR_DENSITY

CIRCULAR = MarsPhobosOrbit(eccentricity=0.0)
ANGLES = (0.1, 0.05, -0.1, -0.05)        # in-plane and out-of-plane swings of both segments


def test_jacobi_integral_of_the_chain_is_conserved_over_ten_orbits():
    tether = TetherProperties(TETHER_LINEAR_DENSITY, TETHER_AXIAL_STIFFNESS, 0.0, 40e3)
    chain = fixed_chain(CIRCULAR, 13e3, 10.0, 100.0, 30e3, 70e3, ANGLES, tether)
    h0 = jacobi_energy(0.0, chain.y, chain.model)
    span = 10.0 * CIRCULAR.period
    chain.advance(span, np.linspace(span / 400, span, 400))
    h = np.array([jacobi_energy(0.0, y, chain.model) for y in chain.log.y])
    drift = np.abs(h - h0).max()
    assert chain.chain.nodes == 3            # m1, then 70 km in two elements
    assert drift / abs(h0) < 1e-8
    # the swing's own energy: H above the same chain at rest on the primary line, stretched
    rest = fixed_chain(CIRCULAR, 13e3, 10.0, 100.0, 30e3, 70e3, (0.0, 0.0, 0.0, 0.0), tether)
    swing = h0 - jacobi_energy(0.0, rest.y, rest.model)
    assert swing > 0.0 and drift / swing < 1e-6
    z = np.array([positions(y)[:, 2] for y in chain.log.y])
    assert np.ptp(z) > 1e3                  # it really swung out of the plane and back


def test_with_damping_the_jacobi_integral_only_decreases():
    tether = TetherProperties(TETHER_LINEAR_DENSITY, TETHER_AXIAL_STIFFNESS, 0.2, 40e3)
    chain = fixed_chain(CIRCULAR, 13e3, 10.0, 100.0, 30e3, 70e3, ANGLES, tether)
    h0 = jacobi_energy(0.0, chain.y, chain.model)
    span = 2.0 * CIRCULAR.period
    chain.advance(span, np.linspace(span / 2000, span, 2000))
    h = np.array([h0] + [jacobi_energy(0.0, y, chain.model) for y in chain.log.y])
    rounding = 1e-13 * abs(h0)
    assert np.all(np.diff(h) <= rounding)
    assert h[0] - h[-1] > 1e3 * rounding    # and it did dissipate
