"""Waves on a stretched lumped segment (issue 12, item 3).

The first axial and the first transverse mode of a segment between two fixed ends have the
frequencies of the analytic chain, 2 sqrt(k / m) sin(pi / 2N) axially and 2 sqrt(T0 / (m d)) sin(pi
/ 2N) transversely (N elements of unstretched length L, stretched to d, node mass m = rho L, k = EA
/ L), which are those of the continuous string to 0.4 % for N = 10.

The ends are m1 and m2, made 1e12 kg heavy, with gravity and the frame's rotation made
negligible (GM of 1e-30 m^3/s^2): the 1 N pretension moves them by 1e-12 m/s^2.
"""

import math

from lumped_helpers import period
import numpy as np
from phobos_elevator_ros.core.control.reel_law import ConstantLength
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.lumped.integrator import ChainIntegrator, ChainOptions
from phobos_elevator_ros.core.lumped.tether import positions, straight_start, TetherProperties
from phobos_elevator_ros.core.scenario import TETHER_AXIAL_STIFFNESS, TETHER_LINEAR_DENSITY
import pytest

FREE_SPACE = MarsPhobosOrbit(1e-30, 1e-42, 9376e3, 0.0)
N, L_E, T0, HEAVY = 10, 1000.0, 1.0, 1e12


@pytest.mark.parametrize('direction', ['axial', 'transverse'])
def test_first_mode_of_a_stretched_segment_has_the_chain_frequency(direction):
    tether = TetherProperties(TETHER_LINEAR_DENSITY, TETHER_AXIAL_STIFFNESS, 0.0, L_E)
    law1, law2 = ConstantLength(L_E), ConstantLength(N * L_E)
    start = straight_start(HEAVY, HEAVY, L_E, N * L_E, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0),
                           (0.0, 0.0), (T0, T0), tether)
    u = start.u                                # along -x from the anchor
    rest = u.copy()
    m = TETHER_LINEAR_DENSITY * L_E
    stretched = L_E * (1.0 + T0 / TETHER_AXIAL_STIFFNESS)
    if direction == 'axial':
        omega = 2.0 * math.sqrt(TETHER_AXIAL_STIFFNESS / L_E / m) * math.sin(math.pi / (2 * N))
        string = math.pi / (N * L_E) * math.sqrt(TETHER_AXIAL_STIFFNESS / TETHER_LINEAR_DENSITY)
        axis = 0
    else:
        omega = 2.0 * math.sqrt(T0 / (m * stretched)) * math.sin(math.pi / (2 * N))
        string = math.pi / (N * stretched) * math.sqrt(T0 * stretched / m)
        axis = 2
    amplitude = (1e-2 * T0 / TETHER_AXIAL_STIFFNESS * L_E) if axis == 0 else 1e-3 * L_E
    for j in range(1, N):                      # nodes 1..N-1: segment 2's interior
        u[j, axis] += amplitude * math.sin(math.pi * j / N)
    chain = ChainIntegrator(FREE_SPACE.packed, 13e3, tether, law1, law2, start,
                            ChainOptions(rtol=1e-10, atol=1e-7))
    span = 8.0 * 2.0 * math.pi / omega
    ts = np.linspace(0.0, span, 4001)[1:]
    chain.advance(span, ts)
    middle = N // 2
    x = np.array([positions(y)[middle, axis] for y in chain.log.y]) - rest[middle, axis]
    measured = 2.0 * math.pi / period(chain.log.t, x)
    assert abs(measured / omega - 1.0) < 1e-4
    assert abs(measured / string - 1.0) < 0.01
    assert np.ptp(x) > amplitude                # it oscillated
