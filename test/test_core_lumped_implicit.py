"""The implicit chain integrators (`lumped_integrator: implicit` and `radau`).

Its block Thomas solve against a dense one, its chain Jacobian against finite differences, the
W-method's order for a Jacobian that is not the system's, and the agreement of both implicit
schemes (ROS34PW2, core/lumped/implicit.py; Radau IIA, core/lumped/radau.py) with the explicit
DOP853 on shortened hovering and classical ascents at the default elements (the issue's
tolerances: 1e-4 rad on the chord angles, 0.1 % on the largest element tension, slack intervals
to 1 s, snaps to 1 %; the full-length comparison is in `make validation`).
"""

import functools

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.integration import block_tridiagonal
from phobos_elevator_ros.core.lumped import implicit as lumped_implicit
from phobos_elevator_ros.core.lumped.implicit import ImplicitChainIntegrator
from phobos_elevator_ros.core.lumped.integrator import ChainIntegrator
from phobos_elevator_ros.core.lumped.radau import RadauChainIntegrator
from phobos_elevator_ros.core.lumped.simulation import (
    chain_integrator,
    IMPLICIT_TOLERANCE,
    RADAU_TOLERANCE,
)
from phobos_elevator_ros.core.lumped.tether import chain_forces, NODE_SIZE
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.run import simulate
import pytest


def _blocks(n, rng):
    lower, upper = rng.normal(size=(n, 3, 3)), rng.normal(size=(n, 3, 3))
    diag = rng.normal(size=(n, 3, 3)) + 8.0 * np.eye(3)
    return lower, diag, upper


def test_block_thomas_solves_as_a_dense_solve():
    rng = np.random.default_rng(23)
    n = 40
    lower, diag, upper = _blocks(n, rng)
    dense = np.zeros((3 * n, 3 * n))
    for j in range(n):
        dense[3 * j:3 * j + 3, 3 * j:3 * j + 3] = diag[j]
        if j > 0:
            dense[3 * j:3 * j + 3, 3 * j - 3:3 * j] = lower[j]
        if j + 1 < n:
            dense[3 * j:3 * j + 3, 3 * j + 3:3 * j + 6] = upper[j]
    rhs = rng.normal(size=(n, 3))
    expected = np.linalg.solve(dense, rhs.ravel())
    inverse, reduced = np.empty((n, 3, 3)), np.empty((n, 3, 3))
    quality = block_tridiagonal.factor(lower, diag.copy(), upper, inverse, reduced)
    x = rhs.copy()
    block_tridiagonal.solve(lower, inverse, reduced, x)
    assert quality > 1e-3
    assert np.abs(x.ravel() - expected).max() < 1e-12 * np.abs(expected).max()


def _chain_state(**overrides):
    """Return the hovering ascent's chain at 3 km elements after 20,000 s."""
    s = scenario.load('hovering-ascent', {'tether_model': 'lumped', 'tether_max_element_m': 3e3,
                                          'reel_target_m': 12e3, **overrides})
    el, _ = simulation.build_elevator(s)
    integ = chain_integrator(s, el)
    integ.advance(2e4)
    return integ


def test_element_jacobians_are_the_derivatives_of_the_pulls():
    integ = _chain_state()
    t, y, model = integ.t, integ.y.copy(), integ.model
    nodes = integ.chain.nodes
    assert nodes > 4
    out = np.empty_like(y)
    chain_forces(t, y, model, out)
    K, D = np.zeros((nodes, 3, 3)), np.zeros((nodes, 3, 3))
    lumped_implicit.element_jacobians(y, model, K, D)
    assert np.abs(K).max() > 0.0

    def pulls(state):
        chain_forces(t, state, model, out)
        tension = model[3][:nodes].copy()
        u = np.reshape(state[1:], (-1, NODE_SIZE))[:, :3]
        chords = np.diff(np.vstack((np.zeros(3), u)), axis=0)
        return tension[:, None] * chords / np.linalg.norm(chords, axis=1)[:, None]

    e = nodes // 2                          # element e's chord: node e - 1 to node e
    for part, blocks, step in ((0, K, 1e-3), (3, D, 1e-6)):
        numeric = np.empty((3, 3))
        for q in range(3):
            plus, minus = y.copy(), y.copy()
            plus[1 + NODE_SIZE * e + part + q] += step
            minus[1 + NODE_SIZE * e + part + q] -= step
            numeric[:, q] = (pulls(plus)[e] - pulls(minus)[e]) / (2.0 * step)
        assert np.abs(blocks[e] - numeric).max() < 1e-6 * np.abs(numeric).max()


def test_the_w_method_keeps_order_three_with_a_wrong_jacobian():
    """A forced, damped Duffing oscillator, W built on J = 0 and on a wrong linear J."""
    def f(t, y):
        return np.array((y[1], -y[0] - 0.1 * y[1] ** 3 + np.cos(t)))

    def integrate(steps, jac):
        h, y, t = 2.0 / steps, np.array((1.0, 0.0)), 0.0
        w = np.eye(2) - h * lumped_implicit.GAMMA * jac
        for _ in range(steps):
            u = []
            for i in range(lumped_implicit.STAGES):
                stage = y + sum(lumped_implicit.A[i, j] * u[j] for j in range(i))
                r = (h * lumped_implicit.GAMMA * f(t + lumped_implicit.C_T[i] * h, stage)
                     + lumped_implicit.GAMMA * sum(lumped_implicit.C[i, j] * u[j]
                                                   for j in range(i)))
                u.append(np.linalg.solve(w, r))
            y = y + sum(lumped_implicit.M[i] * u[i] for i in range(lumped_implicit.STAGES))
            t += h
        return y

    for jac in (np.zeros((2, 2)), np.array(((0.0, 1.0), (-5.0, -3.0)))):
        y = [integrate(n, jac) for n in (50, 100, 200)]
        ratio = np.linalg.norm(y[0] - y[1]) / np.linalg.norm(y[1] - y[2])
        assert 2.8 < np.log2(ratio) < 3.2


def _run(name, kind, **overrides):
    s = scenario.load(name, {'tether_model': 'lumped', 'lumped_integrator': kind, **overrides})
    return simulate(s)


@functools.cache
def _explicit(name, reel_target_m):
    return _run(name, 'explicit', reel_target_m=reel_target_m)


def _agreement(explicit, implicit):
    """Return the largest difference of each figure the issue compares.

    Chord angles (rad), largest element tension (relative), slack starts and ends (s), snaps
    (relative).
    """
    n = min(explicit.series['t_s'].size, implicit.series['t_s'].size)
    assert n > 10
    angle = max(np.abs(explicit.series[c][:n] - implicit.series[c][:n]).max()
                for c in ('theta1_rad', 'theta2_rad'))
    a, b = explicit.summary['lumped'], implicit.summary['lumped']
    tension = abs(b['largest_element_tension']['tension_N']
                  / a['largest_element_tension']['tension_N'] - 1.0)
    assert len(a['slack_intervals']) == len(b['slack_intervals'])
    times, snaps = [0.0], [0.0]
    for p, q in zip(a['slack_intervals'], b['slack_intervals']):
        assert p['segment'] == q['segment']
        times += [abs(p['start_s'] - q['start_s']), abs(p['end_s'] - q['end_s'])]
        if p['snap_tension_N'] is not None:
            snaps.append(abs(q['snap_tension_N'] / p['snap_tension_N'] - 1.0))
    return angle, tension, max(times), max(snaps), a


@pytest.mark.parametrize('kind', ('implicit', 'radau'))
@pytest.mark.parametrize('name, target', (
    ('hovering-ascent', 120e3),       # 2.8 days, the start's slack, a split
    ('classical-ascent', 20e3),       # 11 hours
))
def test_implicit_and_explicit_runs_agree(name, target, kind):
    explicit = _explicit(name, target)
    implicit = _run(name, kind, reel_target_m=target)
    angle, tension, times, snaps, block = _agreement(explicit, implicit)
    assert angle < 1e-4
    assert tension < 1e-3
    assert times < 1.0
    assert snaps < 1e-2
    assert implicit.summary['lumped']['nodes_final'] == block['nodes_final']
    if name == 'hovering-ascent':         # the start's slack and snaps, and a split on the way
        assert len(block['slack_intervals']) > 5
        assert block['splits'] >= 1


def test_lumped_integrator_chooses_the_scheme_and_its_tolerances():
    for kind, expected, factor in (('explicit', ChainIntegrator, 1.0),
                                   ('implicit', ImplicitChainIntegrator, IMPLICIT_TOLERANCE),
                                   ('radau', RadauChainIntegrator, RADAU_TOLERANCE)):
        s = scenario.load('hovering-ascent', {'tether_model': 'lumped', 'lumped_integrator': kind})
        integ = chain_integrator(s, simulation.build_elevator(s)[0])
        assert type(integ) is expected
        assert integ.options.rtol == pytest.approx(s.rtol * factor)
    assert scenario.SPECS['lumped_integrator'].default == 'explicit'
