"""The lumped-mass tether's parts of a run (`tether_model: lumped`), for `plant.LumpedPlant`.

The chain of a scenario (`chain_integrator`: its start, tolerances and scheme), its chords, its
release state, and what a run's samples become: the time series keeps the rigid model's columns
(chord angles and their rates, the top element's tension of each segment, m1's and m2's in-plane
positions) and the node table holds every node's position and the tension of the element above
it at each sample (`sample_rows`); summary.json's `lumped` block.
"""

import math

import numpy as np

from .implicit import ImplicitChainIntegrator
from .integrator import (
    ChainIntegrator,
    ChainOptions,
    ST_PHI,
    ST_TMAX,
    ST_TMAX_S,
    ST_TMAX_SEG,
    ST_TMAX_T,
    ST_TMIN,
)
from .radau import RadauChainIntegrator
from .tether import (
    CM_LAW1,
    CM_LAW2,
    m1_node,
    node_masses,
    positions,
    straight_start,
    tensions,
    TetherProperties,
    unstretched_lengths,
    velocities,
)
from ..control.reel_law import law_eval
from ..rigid.dynamics import evaluate
from ..rigid.simulation import (
    COLUMNS,
    initial_state,
    release_state,
)
from ..scenario import Scenario
from ..status import EventKind

# per sample and node: unstretched arc from the anchor, position relative to the anchor in the
# rotating frame's axes, tension of the element above the node
NODE_COLUMNS = ('t_s', 'node', 'arc_m', 'dx_m', 'dy_m', 'dz_m', 'tension_above_N')


def tether_properties(s: Scenario) -> TetherProperties:
    return TetherProperties(s.tether_linear_density_kg_per_m, s.tether_axial_stiffness_N,
                            s.tether_damping_ratio, s.tether_max_element_m,
                            s.tether_breaking_load_N)


# The implicit scheme's tolerances over the scenario's (rtol, and atol on positions and, times
# 1e-3 / s, on velocities): the largest factor at which it still agrees with DOP853 on the
# classical ascent's final whip to 1e-4 rad (4e-5 at 10, 4e-4 at 100; test_core_lumped_implicit).
IMPLICIT_TOLERANCE = 10.0
# Likewise for Radau IIA (order 5): on the classical ascent 3.5e-5 rad at 1e3, 5e-4 at 1e4.
RADAU_TOLERANCE = 1e3


def chain_options(s: Scenario) -> ChainOptions:
    """Return the scenario's rtol; atol (rad on the rigid angles) times 1e4 m on node positions.

    Both times IMPLICIT_TOLERANCE for `lumped_integrator: implicit`, RADAU_TOLERANCE for radau.
    """
    scale = {'explicit': 1.0, 'implicit': IMPLICIT_TOLERANCE,
             'radau': RADAU_TOLERANCE}[s.lumped_integrator]
    return ChainOptions(rtol=s.rtol * scale, atol=s.atol * 1e4 * scale)


def initial_chain(s: Scenario, el):
    """Return the rigid model's start (angles, rates, lengths) with the out-of-plane angles.

    Each segment stretched by the rigid model's tension at t = 0.
    """
    y0 = initial_state(s)
    t1, t2 = evaluate(0.0, y0, el)[2:4]
    l1, l1d, _ = el.law1(0.0)
    l2, l2d, _ = el.law2(0.0)
    angles = (s.theta1_rad, s.theta1_out_of_plane_rad, s.theta2_rad, s.theta2_out_of_plane_rad)
    return straight_start(s.m1_kg, s.m2_kg, l1, l2, l1d, l2d, angles,
                          (s.theta1_rate_radps, s.theta2_rate_radps), (t1, t2),
                          tether_properties(s), y0[0])


def node_bound(s: Scenario) -> int:
    """Return the most nodes the chain of `s` can reach in the run (an upper bound).

    Each segment starts as `tether.divide` cuts it (ceil(l / max_element) elements);
    reeling out adds at most two per max_element of travel (a split leaves two halves), plus
    one each for the variable elements at m1.
    """
    low, high = sorted((s.reel_start_m, s.reel_target_m))
    if s.configuration == 'classical':
        spans = ((s.reel_start_m, high), (s.total_length_m - s.reel_start_m,
                                          s.total_length_m - low))
    else:
        spans = ((s.l1_m, s.l1_m), (s.reel_start_m, high))
    step = s.tether_max_element_m
    return sum(math.ceil(start / step) + 2 * math.ceil((peak - start) / step) + 1
               for start, peak in spans)


def chord_state(y, model):
    """(th1, th2, th1', th2', phi1, phi2) of the chords anchor-m1 and m1-m2."""
    i1 = m1_node(model)
    u, v = positions(y), velocities(y)
    chords = (u[i1], u[-1] - u[i1])
    rates = (v[i1], v[-1] - v[i1])
    out = []
    for c, w in zip(chords, rates):
        rate = (c[0] * w[1] - c[1] * w[0]) / (c[0] ** 2 + c[1] ** 2)
        out.append((math.atan2(-c[1], -c[0]), rate, math.asin(c[2] / np.linalg.norm(c))))
    return out[0][0], out[1][0], out[0][1], out[1][1], out[0][2], out[1][2]


def sample_rows(s: Scenario, log):
    """Return the rigid columns and the node table from the logged samples.

    The lengths come from the laws each sample's model carries. The node table is one array
    block (nodes x NODE_COLUMNS) per sample, joined once: no per-node Python objects.
    """
    rows, blocks = [], []
    orbit = s.orbit
    for t, y, model in zip(log.t, log.y, log.models):
        r = orbit.kinematics(y[0])[0]
        anchor = np.array((orbit.nu * r - s.anchor_radius_m, 0.0, 0.0))
        i1 = m1_node(model)
        T = tensions(t, y, model)
        th1, th2, w1, w2, _, _ = chord_state(y, model)
        l1, l1d, _ = law_eval(model[CM_LAW1], t)
        l2, l2d, _ = law_eval(model[CM_LAW2], t)
        u = positions(y)
        p = u + anchor
        rows.append((t, y[0], th1, th2, w1, w2, l1, l1d, l2, l2d, T[0], T[i1 + 1],
                     p[i1, 0], p[i1, 1], p[-1, 0], p[-1, 1]))
        block = np.empty((u.shape[0], len(NODE_COLUMNS)))
        block[:, 0] = t
        block[:, 1] = np.arange(u.shape[0])
        block[:, 2] = np.cumsum(unstretched_lengths(t, model))
        block[:, 3:6] = u
        block[:, 6] = T
        blocks.append(block)
    series = {name: np.array([row[i] for row in rows]) for i, name in enumerate(COLUMNS)}
    table = np.concatenate(blocks) if blocks else np.empty((0, len(NODE_COLUMNS)))
    del blocks
    return series, {name: table[:, i] for i, name in enumerate(NODE_COLUMNS)}


def slack_intervals(events, t_end: float) -> list[dict]:
    """Slack intervals per segment from the loop's events, with the snap tension after each."""
    intervals = []
    open_ = {}
    for kind, t, seg, value in events:
        if kind == EventKind.SLACK_START:
            open_[seg] = {'segment': seg, 'start_s': t, 'end_s': None,
                          'snap_tension_N': None, 'snap_t_s': None}
            intervals.append(open_[seg])
        elif kind == EventKind.TAUT_AGAIN and seg in open_:
            open_[seg]['end_s'] = t
        elif kind == EventKind.SNAP and seg in open_:
            open_[seg]['snap_tension_N'] = value
            open_[seg]['snap_t_s'] = t
            del open_[seg]
    for interval in intervals:
        if interval['end_s'] is None:
            interval['end_s'] = t_end
            interval['still_slack_at_end'] = True
    return intervals


def lumped_summary(s: Scenario, integ: ChainIntegrator) -> dict:
    """summary.json's `lumped` block."""
    st = integ.stats
    y, model = integ.y, integ.model
    masses = node_masses(integ.t, model)
    return {
        'tether': {'linear_density_kg_per_m': s.tether_linear_density_kg_per_m,
                   'axial_stiffness_N': s.tether_axial_stiffness_N,
                   'damping_ratio': s.tether_damping_ratio,
                   'max_element_m': s.tether_max_element_m},
        'largest_element_tension': {'tension_N': float(st[ST_TMAX]), 't_s': float(st[ST_TMAX_T]),
                                    'arc_from_anchor_m': float(st[ST_TMAX_S]),
                                    'segment': int(st[ST_TMAX_SEG])},
        'smallest_element_tension_N': float(st[ST_TMIN]),
        'slack_intervals': slack_intervals(integ.log.events, integ.t),
        'largest_out_of_plane_rad': {'segment1': float(st[ST_PHI]),
                                     'segment2': float(st[ST_PHI + 1])},
        'nodes_final': int(integ.chain.nodes),
        'splits': int(integ.log.splits), 'merges': int(integ.log.merges),
        'tether_mass_kg': float(np.sum(masses) - s.m1_kg - s.m2_kg),
        'final_chord_state': dict(zip(('theta1_rad', 'theta2_rad'), chord_state(y, model)[:2])),
        'ended_by': (None if integ.ended is None else
                     {'reason': integ.ended.kind.label, 't_s': integ.ended.t,
                      'arc_from_anchor_m': integ.ended.value,
                      'l2_m': float(integ.laws[1](integ.ended.t)[0])}),
    }


def chain_release_state(s: Scenario, integ: ChainIntegrator, el) -> np.ndarray:
    """Return the end-mass's state (f, x, y, vx, vy) at release.

    Rest release as the rigid model's, else the end node's actual in-plane position and velocity.
    """
    if s.probe_release_velocity == 'rotating_rest':
        return release_state(s, el, integ.t, integ.y)
    r, rdot = s.orbit.kinematics(integ.y[0])[:2]
    p = positions(integ.y)[-1]
    v = velocities(integ.y)[-1]
    return np.array((integ.y[0], s.orbit.nu * r - s.anchor_radius_m + p[0], p[1],
                     s.orbit.nu * rdot + v[0], v[1]))


def chain_integrator(s: Scenario, el, defer_signals: bool = False) -> ChainIntegrator:
    """Return the chain of scenario `s` on the length laws of `el`.

    Integrated by the scheme `lumped_integrator` names; `defer_signals` as `ChainIntegrator`.
    """
    kind = {'explicit': ChainIntegrator, 'implicit': ImplicitChainIntegrator,
            'radau': RadauChainIntegrator}[s.lumped_integrator]
    return kind(s.orbit.packed, s.anchor_radius_m, tether_properties(s), el.law1, el.law2,
                initial_chain(s, el), chain_options(s), defer_signals=defer_signals)
