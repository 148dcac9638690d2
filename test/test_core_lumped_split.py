"""Where a split puts its new node (issue 23: the kinks that made the chain ring).

`split_chain` places the node at the tether's material midpoint: moving with the material
(not with the two nodes' mean, off by L' / 2 along the chord while reeling) and on the curve
through the next node (not on the chord of a bowed string); mass and momentum unchanged.
"""

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.lumped.integrator import split_chain
from phobos_elevator_ros.core.lumped.simulation import chain_integrator
from phobos_elevator_ros.core.lumped.tether import Chain, node_mass, positions, velocities
from phobos_elevator_ros.core.rigid.simulation import build_elevator
import pytest

RHO = 1e-5


def _chain(shape, rate_velocity):
    """m1 at node 0 (10 kg), segment 2's nodes below at arcs 0, 3, 5, 6 km, the end 2 kg.

    Positions `shape(s)` of the unstretched arc s from m1, velocities `rate_velocity(s)`.
    """
    arcs = np.array((0.0, 3e3, 5e3, 6e3))
    nodes = np.array([np.concatenate((shape(s), rate_velocity(s))) for s in arcs])
    lengths = np.concatenate(((1e3,), np.diff(arcs)))
    return nodes, Chain(np.array((10.0, 0.0, 0.0, 2.0)), lengths, 0)


def _momentum(nodes, chain):
    return node_mass(chain.point_mass, chain.lengths, RHO) @ nodes[:, 3:]


@pytest.mark.parametrize('rate', [0.5, -0.5])
def test_the_new_node_moves_with_the_reeled_material_and_keeps_mass_and_momentum(rate):
    # steady reeling: m1 still, the paid-out tether (stretched 1e-3) moving with it
    stretch = 1.001
    nodes, chain = _chain(lambda s: np.array((-stretch * s, 0.0, 0.0)),
                          lambda s: np.array((-rate * stretch, 0.0, 0.0)) if s else np.zeros(3))
    out, split = split_chain(nodes, chain, chain.lengths, 1, rate, RHO)
    assert split.nodes == 5 and split.lengths[1] == split.lengths[2] == 1.5e3
    # the pair moved together by the momentum the old mean would have kept
    shift = out[0, 3:] - nodes[0, 3:]
    np.testing.assert_allclose(out[2, 3:] - nodes[1, 3:], shift, rtol=0, atol=1e-15)
    np.testing.assert_allclose(out[1, 3:], nodes[1, 3:], rtol=1e-12)   # the material's
    np.testing.assert_allclose(out[1, :3], (-stretch * 1.5e3, 0.0, 0.0), rtol=1e-12)
    mass = node_mass(split.point_mass, split.lengths, RHO).sum()
    assert mass == pytest.approx(node_mass(chain.point_mass, chain.lengths, RHO).sum(),
                                 rel=1e-14)
    np.testing.assert_allclose(_momentum(out, split), _momentum(nodes, chain), rtol=1e-12,
                               atol=1e-15)
    # what the chord's mean velocity gave: off by L' / 2 along the chord
    assert abs(0.5 * (nodes[0, 3] + nodes[1, 3]) - out[1, 3]) == pytest.approx(
        0.5 * abs(rate) * stretch, rel=1e-9)


def test_the_new_node_lies_on_the_bowed_string():
    # a bow quadratic in the arc (positions and velocities), not reeled: the node lands on it
    def bow(s):
        return np.array((-s, 2e-7 * s * (8e3 - s), 0.0))
    nodes, chain = _chain(bow, lambda s: 1e-3 * bow(s))
    out, split = split_chain(nodes, chain, chain.lengths, 1, 0.0, RHO)
    np.testing.assert_allclose(out[1, :3], bow(1.5e3), rtol=0, atol=1e-9)
    np.testing.assert_allclose(out[1, 3:], 1e-3 * bow(1.5e3), rtol=0, atol=1e-12)
    # the chord's midpoint is off the string by the sag (0.45 m here)
    assert np.linalg.norm(0.5 * (nodes[0, :3] + nodes[1, :3]) - bow(1.5e3)) > 0.4
    # the end mass has no smooth neighbour beyond: that split stays on the chord
    short = Chain(chain.point_mass[:2], chain.lengths[:2], 0)
    out, _ = split_chain(nodes[:2], short, short.lengths, 1, 0.0, RHO)
    np.testing.assert_allclose(out[1, :3], 0.5 * (nodes[0, :3] + nodes[1, :3]), rtol=1e-14)


def test_split_nodes_leave_little_element_scale_jitter_on_the_hovering_ascent():
    # 2 km elements, 12 h (13 splits): the in-plane transverse velocity of segment 2's nodes
    # off the line through their neighbours, mass-weighted RMS: 3.5e-4 m/s; the chord's
    # midpoint with the mean velocity left 1.3e-3 (docs/model.md, Radau IIA)
    s = scenario.load('hovering-ascent', {'tether_model': 'lumped', 'lumped_integrator': 'radau',
                                          'tether_max_element_m': 2e3})
    chain = chain_integrator(s, build_elevator(s)[0])
    chain.advance(12 * 3600.0)
    assert chain.log.splits >= 10
    u, v = positions(chain.y), velocities(chain.y)
    i1 = chain.chain.i1
    off, weights = [], []
    for j in range(i1 + 2, len(u) - 1):        # away from the reel's own velocity jump at m1
        before, after = np.linalg.norm(u[j] - u[j - 1]), np.linalg.norm(u[j + 1] - u[j])
        x = before / (before + after)
        n = (u[j + 1] - u[j - 1]) / (before + after)
        dv = v[j] - ((1 - x) * v[j - 1] + x * v[j + 1])
        off.append(dv[1] * n[0] - dv[0] * n[1])
        weights.append(before + after)
    jitter = np.sqrt(np.average(np.square(off), weights=weights))
    assert 0.0 < jitter < 7e-4
