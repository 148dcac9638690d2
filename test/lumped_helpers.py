"""Shared set-up of the lumped-tether tests.

A scenario's rigid and lumped integrations side by side, and a chain integrator on fixed lengths.
"""

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.control.reel_law import ConstantLength
from phobos_elevator_ros.core.lumped.integrator import ChainIntegrator, ChainOptions
from phobos_elevator_ros.core.lumped.simulation import (
    chain_options,
    chord_state,
    initial_chain,
    tether_properties,
)
from phobos_elevator_ros.core.lumped.tether import (
    m1_node,
    straight_start,
    tensions as chain_tensions,
    TetherProperties,
)
from phobos_elevator_ros.core.rigid.dynamics import Elevator, evaluate, tensions
from phobos_elevator_ros.core.rigid.integrator import ElevatorIntegrator
from phobos_elevator_ros.core.rigid.simulation import (
    build_elevator,
    initial_state,
    sample_instants,
    solver_options,
)


def rigid_and_lumped(s, span: float, rigid_from: float = 0.0):
    """Both models of scenario `s` over [rigid_from, span], at the scenario's telemetry instants.

    Rows (t, th1 rigid, th2 rigid, T1 rigid, T2 rigid, th1, th2, T1, T2 lumped, l1,
    l2). The chain runs from t = 0; the rigid model from its own start when rigid_from = 0,
    else from the chain's chord angles and rates at rigid_from.
    """
    el, law = build_elevator(s)
    ts = [t for t in sample_instants(s.telemetry_period_ns, span) if t > rigid_from]
    marks = sorted(set(np.linspace(rigid_from, span, 51)[1:].tolist())
                   | {b for b in law.phase_boundaries if rigid_from < b < span})
    chain = ChainIntegrator(s.orbit.packed, s.anchor_radius_m, tether_properties(s), el.law1,
                            el.law2, initial_chain(s, el), chain_options(s))
    y0 = initial_state(s)
    if rigid_from > 0.0:
        chain.advance(rigid_from)
        y0 = np.array((chain.y[0], *chord_state(chain.y, chain.model)[:4]))
    rigid = ElevatorIntegrator(el, rigid_from, y0, solver_options(s))
    for mark in marks:
        rigid.advance(mark, ts)
        chain.advance(mark, ts)
    rows = []
    for t, yr, y, model in zip(chain.log.t, rigid.log.y, chain.log.y, chain.log.models):
        t1, t2 = tensions(t, yr, el)
        tc = chain_tensions(t, y, model)
        th1, th2 = chord_state(y, model)[:2]
        rows.append((t, yr[1], yr[2], t1, t2, th1, th2, tc[0], tc[m1_node(model) + 1],
                     el.law1(t)[0], el.law2(t)[0]))
    return np.array(rows), chain


def differences(rows):
    """Of rigid_and_lumped's rows.

    |lumped - rigid| of the chord angles (rad) and |lumped / rigid - 1| of the top tensions, per
    row and segment.
    """
    return np.abs(rows[:, 5:7] - rows[:, 1:3]), np.abs(rows[:, 7:9] / rows[:, 3:5] - 1.0)


def stiff_light(name: str, **values):
    """Return a built-in scenario with a very stiff, very light tether (EA given in `values`).

    The tether's elements are critically damped, one element per segment, that never
    breaks.
    """
    return scenario.load(name, {'tether_model': 'lumped', 'tether_linear_density_kg_per_m': 1e-12,
                                'tether_damping_ratio': 1.0, 'tether_max_element_m': 6e6,
                                'tether_breaking_load_N': 1e12, **values})


def fixed_chain(orbit, anchor_radius, m1, m2, l1, l2, angles, tether: TetherProperties,
                options=ChainOptions(rtol=1e-12, atol=1e-9), rates=(0.0, 0.0)):
    """Return a chain on constant lengths.

    Started on straight chords stretched to the rigid model's tensions there.
    """
    law1, law2 = ConstantLength(l1), ConstantLength(l2)
    el = Elevator(orbit, anchor_radius, m1, m2, law1, law2)
    t1, t2 = evaluate(0.0, np.array((0.0, angles[0], angles[2], *rates)), el)[2:4]
    start = straight_start(m1, m2, l1, l2, 0.0, 0.0, angles, rates, (t1, t2), tether)
    return ChainIntegrator(orbit.packed, anchor_radius, tether, law1, law2, start, options)


def crossings(t, x):
    """Instants where x changes sign upwards, by linear interpolation between samples."""
    t, x = np.asarray(t), np.asarray(x)
    k = np.nonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))[0]
    return t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])


def period(t, x) -> float:
    """Mean period of x from its upward zero crossings."""
    c = crossings(t, x)
    assert len(c) >= 3
    return float((c[-1] - c[0]) / (len(c) - 1))
