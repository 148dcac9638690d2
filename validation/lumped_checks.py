"""The lumped-mass tether's own checks.

Its integral, its waves, its out-of-plane modes, its mass, and the stiff, light limit against the
rigid model, each computed once per process.
"""

from functools import cache
import math

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.control.reel_law import ConstantLength
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.lumped.integrator import ChainIntegrator, ChainOptions
from phobos_elevator_ros.core.lumped.simulation import (
    chain_options,
    initial_chain,
    tether_properties,
)
from phobos_elevator_ros.core.lumped.tether import (
    CM_POINT_MASS,
    jacobi_energy,
    node_masses,
    positions,
    straight_start,
    tensions,
    TetherProperties,
    unstretched_lengths,
    velocities,
)
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.rigid.dynamics import Elevator, evaluate
from phobos_elevator_ros.core.run import simulate
from phobos_elevator_ros.core.scenario import TETHER_AXIAL_STIFFNESS, TETHER_LINEAR_DENSITY
from scipy.linalg import eigh

from . import runs
from .measures import ANCHOR, CIRCULAR


def fixed_chain(m1, m2, l1, l2, angles, tether: TetherProperties, orbit=CIRCULAR):
    """Return a chain on constant lengths.

    On straight chords stretched to the rigid model's tensions there (rtol 1e-12, atol 1e-9 m).
    """
    law1, law2 = ConstantLength(l1), ConstantLength(l2)
    el = Elevator(orbit, ANCHOR, m1, m2, law1, law2)
    t1, t2 = evaluate(0.0, np.array((0.0, angles[0], angles[2], 0.0, 0.0)), el)[2:4]
    start = straight_start(m1, m2, l1, l2, 0.0, 0.0, angles, (0.0, 0.0), (t1, t2), tether)
    return ChainIntegrator(orbit.packed, ANCHOR, tether, law1, law2, start,
                           ChainOptions(rtol=1e-12, atol=1e-9))


def mean_period(t, x) -> float:
    """Mean period of x from its upward zero crossings, interpolated between samples."""
    t, x = np.asarray(t), np.asarray(x)
    k = np.nonzero((x[:-1] < 0.0) & (x[1:] >= 0.0))[0]
    crossings = t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])
    return float((crossings[-1] - crossings[0]) / (len(crossings) - 1))


# -- the Jacobi integral -------------------------------------------------------------------------
ENERGY_ANGLES = (0.1, 0.05, -0.1, -0.05)     # in- and out-of-plane swings of both segments


@cache
def chain_energy(damping_ratio: float) -> dict:
    """Climber 10 kg at 30 km, station 100 kg 70 km further (two 35 km elements), default tether.

    Circular problem. Undamped, 10 orbits: the drift of H relative to |H| and to the swing's own
    energy. Damped, 2 orbits at 2,000 samples: the largest rise of H from one sample to the next
    relative to |H|, and the total fall.
    """
    tether = TetherProperties(TETHER_LINEAR_DENSITY, TETHER_AXIAL_STIFFNESS, damping_ratio,
                              40e3)
    chain = fixed_chain(10.0, 100.0, 30e3, 70e3, ENERGY_ANGLES, tether)
    h0 = jacobi_energy(0.0, chain.y, chain.model)
    orbits, count = (10.0, 400) if damping_ratio == 0.0 else (2.0, 2000)
    span = orbits * CIRCULAR.period
    chain.advance(span, np.linspace(span / count, span, count))
    h = np.array([h0] + [jacobi_energy(0.0, y, chain.model) for y in chain.log.y])
    rest = fixed_chain(10.0, 100.0, 30e3, 70e3, (0.0, 0.0, 0.0, 0.0), tether)
    swing = h0 - jacobi_energy(0.0, rest.y, rest.model)
    return {'nodes': chain.chain.nodes, 'drift': float(np.abs(h - h0).max() / abs(h0)),
            'drift_of_swing': float(np.abs(h - h0).max() / swing),
            'largest_rise': float(np.diff(h).max() / abs(h0)),
            'fall_of_swing': float((h[0] - h[-1]) / swing)}


# -- waves on a stretched segment ---------------------------------------------------------------
WAVE_ELEMENTS, WAVE_ELEMENT_M, WAVE_TENSION_N, HEAVY_KG = 10, 1000.0, 1.0, 1e12
FREE_SPACE = MarsPhobosOrbit(1e-30, 1e-42, 9376e3, 0.0)     # gravity and rotation negligible


@cache
def wave_mode(direction: str) -> dict:
    """Return the first axial or transverse mode of segment 2, measured.

    Segment 2 is 10 elements of 1 km stretched by 1 N between two 1e12 kg ends, in free space:
    the measured angular frequency relative to the chain's 2 sqrt(k / m) sin(pi / 2N) (axial) or
    2 sqrt(T0 / (m d)) sin(pi / 2N) (transverse), and to the continuous string's.
    """
    n, length, t0 = WAVE_ELEMENTS, WAVE_ELEMENT_M, WAVE_TENSION_N
    ea, rho = TETHER_AXIAL_STIFFNESS, TETHER_LINEAR_DENSITY
    tether = TetherProperties(rho, ea, 0.0, length)
    start = straight_start(HEAVY_KG, HEAVY_KG, length, n * length, 0.0, 0.0, (0.0,) * 4,
                           (0.0, 0.0), (t0, t0), tether)
    rest = start.u.copy()
    m = rho * length
    stretched = length * (1.0 + t0 / ea)
    if direction == 'axial':
        chain_omega = 2.0 * math.sqrt(ea / length / m) * math.sin(math.pi / (2 * n))
        string_omega = math.pi / (n * length) * math.sqrt(ea / rho)
        axis, amplitude = 0, 1e-2 * t0 / ea * length
    else:
        chain_omega = 2.0 * math.sqrt(t0 / (m * stretched)) * math.sin(math.pi / (2 * n))
        string_omega = math.pi / (n * stretched) * math.sqrt(t0 * stretched / m)
        axis, amplitude = 2, 1e-3 * length
    for j in range(1, n):
        start.u[j, axis] += amplitude * math.sin(math.pi * j / n)
    chain = ChainIntegrator(FREE_SPACE.packed, ANCHOR, tether, ConstantLength(length),
                            ConstantLength(n * length), start, ChainOptions(rtol=1e-10,
                                                                            atol=1e-7))
    span = 8.0 * 2.0 * math.pi / chain_omega
    chain.advance(span, np.linspace(0.0, span, 4001)[1:])
    x = np.array([positions(y)[n // 2, axis] for y in chain.log.y]) - rest[n // 2, axis]
    measured = 2.0 * math.pi / mean_period(chain.log.t, x)
    return {'chain': measured / chain_omega - 1.0, 'string': measured / string_omega - 1.0}


# -- out of the orbit plane ---------------------------------------------------------------------
OOP_M1, OOP_M2, OOP_L1, OOP_L2 = 100.0, 10.0, 10e3, 100e3
OOP_TETHER = TetherProperties(1e-9, 1e5, 1.0, 1e7)            # stiff and light


@cache
def out_of_plane_modes() -> tuple:
    """(omega^2, shapes, chord lengths) of the linearised out-of-plane equations.

    About the static chain (circular problem): with
    G_i = GM1 / |P_i - Mars|^3 + GM2 / |P_i - Phobos|^3,
    m1 z1'' = -m1 G1 z1 - T1 z1 / d1 + T2 (z2 - z1) / d2, m2 z2'' = -m2 G2 z2 - T2 (z2 - z1) / d2.
    """
    rest = fixed_chain(OOP_M1, OOP_M2, OOP_L1, OOP_L2, (0.0,) * 4, OOP_TETHER)
    u = positions(rest.y)
    t1, t2 = tensions(0.0, rest.y, rest.model)
    d1, d2 = abs(u[0, 0]), abs(u[1, 0] - u[0, 0])
    a = CIRCULAR.semi_major_axis
    x = CIRCULAR.nu * a - ANCHOR + u[:, 0]
    g = (CIRCULAR.gm_mars / np.abs(x + CIRCULAR.mu * a) ** 3
         + CIRCULAR.gm_phobos / np.abs(x - CIRCULAR.nu * a) ** 3)
    stiffness = np.array([[OOP_M1 * g[0] + t1 / d1 + t2 / d2, -t2 / d2],
                          [-t2 / d2, OOP_M2 * g[1] + t2 / d2]])
    omega2, shapes = eigh(stiffness, np.diag((OOP_M1, OOP_M2)))
    return omega2, shapes, (d1, d2)


@cache
def out_of_plane_period(mode: int) -> dict:
    """Return the chain started in mode `mode`'s shape (end-mass 100 m out of the plane).

    The linearised period and the measured one over six periods, s.
    """
    omega2, shapes, (d1, d2) = out_of_plane_modes()
    z = 1e-3 * OOP_L2 * shapes[:, mode] / np.abs(shapes[:, mode]).max()
    angles = (0.0, math.asin(z[0] / d1), 0.0, math.asin((z[1] - z[0]) / d2))
    chain = fixed_chain(OOP_M1, OOP_M2, OOP_L1, OOP_L2, angles, OOP_TETHER)
    expected = 2.0 * math.pi / math.sqrt(omega2[mode])
    span = 6.0 * expected
    chain.advance(span, np.linspace(span / 3000, span, 3000))
    zs = np.array([positions(y)[-1, 2] for y in chain.log.y])
    return {'expected': expected, 'measured': mean_period(chain.log.t, zs)}


def in_plane_deployment() -> dict:
    """Return the hovering ascent to 150 km with 25 km elements, started in the orbit plane.

    The largest |z| of any node at any sample (m), and the splits on the way.
    """
    result = runs.run('hovering-ascent', tether_model='lumped', reel_target_m=150e3,
                      tether_max_element_m=25e3)
    return {'largest_z': float(np.abs(result.nodes['dz_m']).max()),
            'splits': result.summary['lumped']['splits']}


# -- the tether's mass --------------------------------------------------------------------------
MASS_CASES = {     # climbing up and down, reeling out and in, 20 km elements
    'classical up': ('classical-ascent', {'reel_target_m': 50e3}),
    'classical down': ('classical-descent', {'reel_target_m': 40e3}),
    'hovering out': ('hovering-ascent', {'reel_target_m': 60e3}),
    'hovering in': ('hovering-descent', {'reel_start_m': 60e3, 'reel_target_m': 5e3,
                                         'on_slack': 'continue'}),
}


def _mass_chain(case: str):
    name, values = MASS_CASES[case]
    s = scenario.load(name, {'tether_model': 'lumped', 'tether_max_element_m': 20e3, **values})
    el, law = simulation.build_elevator(s)
    chain = ChainIntegrator(s.orbit.packed, s.anchor_radius_m, tether_properties(s), el.law1,
                            el.law2, initial_chain(s, el), chain_options(s))
    return s, law, chain


@cache
def tether_mass_error() -> dict:
    """Over the four reelings, 400 samples each.

    The largest relative difference between the tether mass from the anchor to each node (from the
    node masses: the anchor holds half of the first element, each node halves of its two) and rho
    times the unstretched arc; and the splits and merges seen.
    """
    worst, splits, merges = 0.0, 0, 0
    for case in MASS_CASES:
        s, law, chain = _mass_chain(case)
        rho = s.tether_linear_density_kg_per_m
        ts = np.linspace(0.0, law.t_end, 400)[1:]
        for mark in np.linspace(0.0, law.t_end, 40)[1:]:
            chain.advance(mark, ts)
        splits, merges = splits + chain.log.splits, merges + chain.log.merges
        for t, model in zip(chain.log.t, chain.log.models):
            lengths = unstretched_lengths(t, model)
            own = node_masses(t, model) - model[CM_POINT_MASS]
            between = 0.5 * rho * lengths[0] + np.cumsum(own) \
                - 0.5 * rho * np.append(lengths[1:], 0.0)
            worst = max(worst, float(np.abs(between / (rho * np.cumsum(lengths)) - 1.0).max()))
    return {'error': worst, 'splits': splits, 'merges': merges}


@cache
def split_merge_conservation() -> dict:
    """Return a split and a merge of each variable element at 90 % of a 50 km climb.

    The largest relative change of the total mass and of the momentum (relative to its largest
    component).
    """
    mass, momentum = 0.0, 0.0
    for which in (0, 1):
        _, law, chain = _mass_chain('classical up')
        chain.advance(0.9 * law.t_end)
        for change in (chain.split, chain.merge):
            before = node_masses(chain.t, chain.model)
            p_before = before @ velocities(chain.y)
            change(which)
            after = node_masses(chain.t, chain.model)
            mass = max(mass, abs(after.sum() / before.sum() - 1.0))
            momentum = max(momentum, float(np.abs(after @ velocities(chain.y) - p_before).max()
                                           / np.abs(p_before).max()))
    return {'mass': mass, 'momentum': momentum}


# -- the stiff, light limit ---------------------------------------------------------------------
def stiff_light(name: str, **values) -> scenario.Scenario:
    """Return a built-in scenario with a very light tether (1e-9 kg/m).

    Critically damped elements and one element per segment.
    """
    return scenario.load(name, {'tether_model': 'lumped', 'tether_linear_density_kg_per_m': 1e-9,
                                'tether_damping_ratio': 1.0, 'tether_max_element_m': 6e6,
                                **values})


@cache
def rigid_difference(name: str, span: float, count: int, items: tuple) -> dict:
    """Return the lumped run of stiff_light(name, **items) against the same scenario's rigid run.

    Both sampled at `count` instants (k + 1/2) span / count, off the laws' jumps in l'': the
    largest |d theta_i| (rad) and |T_i / T_i,rigid - 1|, over all instants and over those where
    segment 2 is at least 100 m long.
    """
    s = stiff_light(name, **dict(items))
    times = ((np.arange(count) + 0.5) * (span / count)).tolist()
    lumped = simulate(s, sample_times=times).series
    rigid = simulate(s.with_values(tether_model='rigid'), sample_times=times).series
    a = {key: v[np.isin(rigid['t_s'], times)] for key, v in rigid.items()}
    b = {key: v[np.isin(lumped['t_s'], times)] for key, v in lumped.items()}
    long = a['l2_m'] >= 100.0
    out = {}
    for i in (1, 2):
        angle = np.abs(b[f'theta{i}_rad'] - a[f'theta{i}_rad'])
        tension = np.abs(b[f'tension{i}_N'] / a[f'tension{i}_N'] - 1.0)
        out[f'theta{i}'], out[f'tension{i}'] = float(angle.max()), float(tension.max())
        out[f'theta{i}_long'] = float(angle[long].max())
        out[f'tension{i}_long'] = float(tension[long].max())
    out['samples'] = int(len(a['t_s']))
    return out


# -- issue 23: the implicit integrator against the explicit one, and the convergence study ------
# elements of the convergence table, m: 5 and 1 km (the issue's) would take hours with
# the implicit integrator as it stands (docs/model.md), so the table stops at 25 km
CONVERGENCE_M = (100e3, 25e3, 5e3, 1e3)
AGREEMENT = {'angle': 1e-4, 'tension': 1e-3, 'slack': 1.0, 'snap': 1e-2}   # the issue's


def lumped_with(name: str, integrator: str, **overrides):
    """Run the built-in scenario with the lumped tether and `lumped_integrator`, once a process."""
    return runs.run(name, tether_model='lumped', lumped_integrator=integrator, **overrides)


@cache
def agreement(name: str) -> dict:
    """Return the largest differences between the implicit and the explicit run of `name`.

    On the chord angles at the samples (rad), the largest element tension (relative), the slack
    intervals' starts and ends (s) and the snaps (relative), as test_core_lumped_implicit.
    """
    a, b = lumped_with(name, 'explicit'), lumped_with(name, 'implicit')
    n = min(a.series['t_s'].size, b.series['t_s'].size)
    angle = max(float(np.abs(a.series[c][:n] - b.series[c][:n]).max())
                for c in ('theta1_rad', 'theta2_rad'))
    la, lb = a.summary['lumped'], b.summary['lumped']
    tension = abs(lb['largest_element_tension']['tension_N']
                  / la['largest_element_tension']['tension_N'] - 1.0)
    slack, snap = 0.0, 0.0
    for p, q in zip(la['slack_intervals'], lb['slack_intervals']):
        slack = max(slack, abs(p['start_s'] - q['start_s']), abs(p['end_s'] - q['end_s']))
        if p['snap_tension_N'] and q['snap_tension_N']:
            snap = max(snap, abs(q['snap_tension_N'] / p['snap_tension_N'] - 1.0))
    same = len(la['slack_intervals']) == len(lb['slack_intervals'])
    return {'angle': angle, 'tension': tension, 'slack': slack if same else math.inf,
            'snap': snap, 'walls': (a.summary['solver']['wall_s'], b.summary['solver']['wall_s'])}


@cache
def convergence_row(length: float) -> dict:
    """One row of the convergence table: the 35-day hovering ascent, radau, elements <= length.

    Nodes at the end, the largest anchor (top element) tension, the largest element tension with
    its arc position (km) and segment, the largest |theta_i| of each chord, the slack intervals
    (count, first start, last end).
    """
    r = lumped_with('hovering-ascent', 'radau', tether_max_element_m=length)
    block = r.summary['lumped']
    largest = block['largest_element_tension']
    intervals = block['slack_intervals']
    return {'nodes': block['nodes_final'], 'anchor': float(r.series['tension1_N'].max()),
            'largest': largest['tension_N'], 'where': largest['arc_from_anchor_m'] / 1e3,
            'segment': largest['segment'],
            'swing1': float(np.abs(r.series['theta1_rad']).max()),
            'swing2': float(np.abs(r.series['theta2_rad']).max()),
            'slack': len(intervals),
            'slack_first': intervals[0]['start_s'] if intervals else math.nan,
            'slack_last': intervals[-1]['end_s'] if intervals else math.nan,
            'wall': r.summary['solver']['wall_s']}


CONVERGENCE_COLUMNS = (('nodes', 'nodes', '0'), ('anchor', 'largest anchor tension', 'N'),
                       ('largest', 'largest element tension', 'N'),
                       ('where', 'at, from the anchor', 'km'), ('swing1', 'largest |th1|', 'rad'),
                       ('swing2', 'largest |th2|', 'rad'), ('slack', 'slack intervals', '0'),
                       ('slack_first', 'first slack from', 's'),
                       ('slack_last', 'last taut again at', 's'))


def convergence_difference(length: float, key: str) -> float:
    """Return a row's figure minus the previous (coarser) row's."""
    k = CONVERGENCE_M.index(length)
    return convergence_row(length)[key] - convergence_row(CONVERGENCE_M[k - 1])[key]
