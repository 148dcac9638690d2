"""Out of the orbit plane (issue 12, item 4).

Small out-of-plane swings of the hovering elevator have the frequencies of the linearised
equations, and a chain started in the plane stays in it exactly.

Linearised about the static state on the primary line (circular problem), with the tensions
T1, T2 and chord lengths d1, d2 of that state and G_i = GM1 / |P_i - Mars|^3 + GM2 /
|P_i - Phobos|^3 (the pull back towards the plane per metre off it; no centrifugal term along
z), the out-of-plane offsets z1, z2 of m1 and m2 obey
    m1 z1'' = -m1 G1 z1 - T1 z1 / d1 + T2 (z2 - z1) / d2
    m2 z2'' = -m2 G2 z2 - T2 (z2 - z1) / d2,
two normal modes; the chain is started in each mode's shape.
"""

import math

from lumped_helpers import fixed_chain, period
import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.lumped.tether import positions, tensions, TetherProperties
from phobos_elevator_ros.core.run import simulate
import pytest
from scipy.linalg import eigh

CIRCULAR = MarsPhobosOrbit(eccentricity=0.0)
M1, M2, L1, L2, R_A = 100.0, 10.0, 10e3, 100e3, 13e3
STIFF = TetherProperties(1e-9, 1e5, 1.0, 1e7)


def _modes():
    """(omega^2, shapes) of the linearised out-of-plane equations about the static chain."""
    rest = fixed_chain(CIRCULAR, R_A, M1, M2, L1, L2, (0.0, 0.0, 0.0, 0.0), STIFF)
    u = positions(rest.y)
    t1, t2 = tensions(0.0, rest.y, rest.model)
    d1, d2 = abs(u[0, 0]), abs(u[1, 0] - u[0, 0])
    o = CIRCULAR
    a = o.semi_major_axis
    x = o.nu * a - R_A + u[:, 0]
    g = o.gm_mars / np.abs(x + o.mu * a) ** 3 + o.gm_phobos / np.abs(x - o.nu * a) ** 3
    stiffness = np.array([[M1 * g[0] + t1 / d1 + t2 / d2, -t2 / d2],
                          [-t2 / d2, M2 * g[1] + t2 / d2]])
    omega2, shapes = eigh(stiffness, np.diag((M1, M2)))
    return omega2, shapes, (d1, d2)


@pytest.mark.parametrize('mode', [0, 1])
def test_small_out_of_plane_swing_has_the_linearised_frequency(mode):
    omega2, shapes, (d1, d2) = _modes()
    z = 1e-3 * L2 * shapes[:, mode] / np.abs(shapes[:, mode]).max()
    angles = (0.0, math.asin(z[0] / d1), 0.0, math.asin((z[1] - z[0]) / d2))
    chain = fixed_chain(CIRCULAR, R_A, M1, M2, L1, L2, angles, STIFF)
    expected = 2.0 * math.pi / math.sqrt(omega2[mode])
    span = 6.0 * expected
    chain.advance(span, np.linspace(span / 3000, span, 3000))
    zs = np.array([positions(y)[:, 2] for y in chain.log.y])
    measured = period(chain.log.t, zs[:, 1])
    assert abs(measured / expected - 1.0) < 0.01
    assert abs(measured / expected - 1.0) < 1e-4       # what it achieves: 6e-7 and 1.5e-5
    # a single mode: the two offsets keep the mode's ratio
    assert np.ptp(zs[:, 0]) / np.ptp(zs[:, 1]) == pytest.approx(abs(z[0] / z[1]), rel=0.02)


def test_a_chain_started_in_the_plane_stays_in_it_exactly():
    s = scenario.load('hovering-ascent', {'tether_model': 'lumped', 'reel_target_m': 150e3,
                                          'tether_max_element_m': 25e3})
    result = simulate(s)
    assert result.summary['lumped']['splits'] > 0        # through topology changes too
    assert np.all(result.nodes['dz_m'] == 0.0)
    assert result.summary['lumped']['largest_out_of_plane_rad'] == {'segment1': 0.0,
                                                                    'segment2': 0.0}
