"""Mass of the lumped tether (issue 12, item 6).

The tether between the anchor and each node weighs rho times its unstretched length at every
instant, through reeling and through the splits and merges; splits and merges conserve mass and
momentum.
"""

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.lumped.integrator import ChainIntegrator
from phobos_elevator_ros.core.lumped.simulation import (
    chain_options,
    initial_chain,
    tether_properties,
)
from phobos_elevator_ros.core.lumped.tether import (
    CM_POINT_MASS,
    m1_node,
    node_masses,
    unstretched_lengths,
    velocities,
)
from phobos_elevator_ros.core.rigid.simulation import build_elevator
import pytest

CASES = {   # climbing up and down, reeling out and in: (scenario, values, splits, merges)
    'classical up': ('classical-ascent', {'reel_target_m': 50e3}, True, True),
    'classical down': ('classical-descent', {'reel_target_m': 40e3}, True, True),
    'hovering out': ('hovering-ascent', {'reel_target_m': 60e3}, True, False),
    # reeling in: a merged element longer than the longest allowed is split again
    'hovering in': ('hovering-descent', {'reel_start_m': 60e3, 'reel_target_m': 5e3,
                                         'on_slack': 'continue'}, True, True),
}


def _integrator(case):
    name, values = CASES[case][:2]
    s = scenario.load(name, {'tether_model': 'lumped', 'tether_max_element_m': 20e3, **values})
    el, law = build_elevator(s)
    chain = ChainIntegrator(s.orbit.packed, s.anchor_radius_m, tether_properties(s), el.law1,
                            el.law2, initial_chain(s, el), chain_options(s))
    return s, el, law, chain


def _tether_between(t, model, rho):
    """Tether mass from the anchor to each node, from the node masses.

    The anchor holds half of the first element, each node the halves of its two elements.
    """
    L = unstretched_lengths(t, model)
    own = node_masses(t, model) - model[CM_POINT_MASS]   # the tether part of each node's mass
    return 0.5 * rho * L[0] + np.cumsum(own) - 0.5 * rho * np.append(L[1:], 0.0)


@pytest.mark.parametrize('case', list(CASES))
def test_tether_mass_to_each_node_is_density_times_unstretched_length(case):
    s, el, law, chain = _integrator(case)
    rho = s.tether_linear_density_kg_per_m
    ts = np.linspace(0.0, law.t_end, 400)[1:]
    for mark in np.linspace(0.0, law.t_end, 40)[1:]:
        chain.advance(mark, ts)
    assert (chain.log.splits > 0, chain.log.merges > 0) == CASES[case][2:]
    for t, model in zip(chain.log.t, chain.log.models):
        i1 = m1_node(model)
        arc = np.cumsum(unstretched_lengths(t, model))
        l1, l2 = el.law1(t)[0], el.law2(t)[0]
        assert arc[i1] == pytest.approx(l1, rel=1e-12)
        assert arc[-1] == pytest.approx(l1 + l2, rel=1e-12)
        assert np.all(np.diff(arc) > 0.0)
        between = _tether_between(t, model, rho)
        np.testing.assert_allclose(between, rho * arc, rtol=1e-12)


@pytest.mark.parametrize('which', [0, 1])
def test_split_and_merge_conserve_mass_and_momentum(which):
    s, el, law, chain = _integrator('classical up')
    chain.advance(0.9 * law.t_end)
    assert chain.chain.i1 >= 2 and chain.chain.nodes >= chain.chain.i1 + 3   # away from A
    for change in (chain.split, chain.merge):
        before = node_masses(chain.t, chain.model)
        momentum = before @ velocities(chain.y)
        nodes = chain.chain.nodes
        change(which)
        after = node_masses(chain.t, chain.model)
        assert chain.chain.nodes != nodes
        assert after.sum() == pytest.approx(before.sum(), rel=1e-14)
        np.testing.assert_allclose(after @ velocities(chain.y), momentum, rtol=1e-12,
                                   atol=1e-12 * np.abs(momentum).max())
