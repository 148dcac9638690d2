"""Row 7: the lumped-mass tether (issues 12 and 23).

The 35-day hovering ascent with the default tether (target < 60 s), its cost against the number of
elements (tether_max_element_m 500 km down to 25 km), the stiff, light limit against the rigid
model for several EA and densities, and every built-in scenario in full with the default lumped
tether beside the rigid model. Issue 23: the wall of the three integrators (`lumped_integrator`)
against the node count, 100 km down to 1 km elements (the explicit one to 25 km: its cost grows
as N^2), fitted as wall ~ N^p, with a figure (docs/figures/lumped-wall-vs-nodes.png); the speed
targets are the fastest implicit one's (radau).
"""

import math
from pathlib import Path
import sys
import time

import numpy as np
from phobos_elevator_ros.core import scenario as scenario_mod
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.run import simulate

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / 'test'))
from lumped_helpers import differences, rigid_and_lumped, stiff_light  # noqa: E402, I100

TARGET_S = 60.0
ELEMENTS_M = (500e3, 250e3, 100e3, 50e3, 25e3)
# issue 23: elements of the wall-against-nodes measurement, per integrator, and its targets
SCALING_M = {'radau': (100e3, 50e3, 25e3, 10e3, 5e3, 2e3, 1e3),
             'implicit': (100e3, 50e3, 25e3, 10e3, 5e3, 2e3, 1e3),
             'explicit': (100e3, 50e3, 25e3)}
TARGETED = 'radau'           # the integrator the speed targets are measured on
FINE_TARGET_S, POWER_TARGET, DEFAULT_TARGET_S = 120.0, 1.2, 10.7
SCALING_BUDGET_S = 900.0     # a run predicted (wall ~ N^p so far) to take longer is not started
FIGURE = Path(__file__).resolve().parent.parent / 'docs' / 'figures' / 'lumped-wall-vs-nodes.png'


def _run(sc):
    t0 = time.perf_counter()
    result = simulate(sc)
    return time.perf_counter() - t0, result


def row7(suite):
    """Add row 7's lines and target to `suite` (a bench.suite.Suite)."""
    raw = {'hovering_ascent': {}, 'elements': {}}
    base = scenario_mod.load('hovering-ascent', {'tether_model': 'lumped'})
    _run(base.with_values(reel_target_m=2e3))       # loads the compiled kernels: untimed
    walls = []
    for _ in range(suite.args.reps):
        wall, result = _run(base)
        walls.append(wall)
    lumped = result.summary['lumped']
    wall = float(np.median(walls))
    raw['hovering_ascent'] = {'wall_s': walls, 'nfev': result.summary['solver']['rhs_evals'],
                              'steps': result.log.steps, 'summary': lumped}
    suite.add(7, 'hovering ascent 35 d, lumped default tether', 'core wall',
              {'wall s': wall, 'nfev': result.summary['solver']['rhs_evals'],
               'steps': result.log.steps, 'nodes': lumped['nodes_final'],
               'largest T N': lumped['largest_element_tension']['tension_N']})
    suite.target('lumped_hovering_ascent', '35-day hovering ascent, lumped default tether',
                 wall, TARGET_S, wall < TARGET_S, 's')
    first = None
    for length in ELEMENTS_M:
        wall, result = _run(base.with_values(tether_max_element_m=length))
        lumped = result.summary['lumped']
        entry = {'max_element_m': length, 'wall_s': wall, 'nodes': lumped['nodes_final'],
                 'nfev': result.summary['solver']['rhs_evals'], 'steps': result.log.steps,
                 'largest_tension_N': lumped['largest_element_tension']['tension_N'],
                 'final_theta2_rad': float(result.series['theta2_rad'][-1])}
        raw['elements'][str(length)] = entry
        first = first or entry
        suite.add(7, f'hovering ascent 35 d, elements <= {length / 1e3:.0f} km',
                  'cost vs elements',
                  {'nodes': entry['nodes'], 'wall s': wall, 'steps': entry['steps'],
                   'nfev': entry['nfev'], 'largest T N': entry['largest_tension_N'],
                   'th2 end rad': entry['final_theta2_rad']},
                  wall / first['wall_s'], 'wall / wall(500 km)')
    raw['integrators'] = integrator_scaling(suite, base)
    raw['rigid_limit'] = rigid_limit(suite)
    raw['builtins'] = builtins(suite)
    suite.raw['7'] = raw


def _limit(suite, case, sc, span, rigid_from=0.0):
    """One stiff, light run against the rigid model: a table line and its raw figures."""
    t0 = time.perf_counter()
    rows, chain = rigid_and_lumped(sc, span, rigid_from)
    wall = time.perf_counter() - t0
    angle, tension = differences(rows)
    worst = int(np.argmax(angle.max(axis=1)))
    values = {'wall s': wall, 'steps': chain.log.steps, 'dth1 rad': angle[:, 0].max(),
              'dth2 rad': angle[:, 1].max(), 'dT1 rel': tension[:, 0].max(),
              'dT2 rel': tension[:, 1].max(), 'worst at l2 m': rows[worst, 10]}
    suite.add(7, case, 'stiff light limit', values)
    return {'samples': len(rows), **values}


def rigid_limit(suite) -> dict:
    """Return the stiff, light limit against the rigid model at the telemetry instants.

    As test_core_lumped_rigid_limit compares them: the whole classical ascent for EA = 1e7, 3e7
    (the test's) and 1e8 N at 1e-12 kg/m, and 3e7 N at 1e-9 kg/m (the chord-angle difference falls
    as 1/EA, then as the tether's mass); the hovering ascent's first 5 days with EA = 1e5 N, the
    rigid model from the chain's state at 400 s (the test's) and from t = 0, where it pushes for
    116 s while the chain is slack.
    """
    raw = {}
    for ea, rho in ((1e7, 1e-12), (3e7, 1e-12), (1e8, 1e-12), (3e7, 1e-9)):
        sc = stiff_light('classical-ascent', tether_axial_stiffness_N=ea,
                         tether_damping_ratio=0.3, tether_linear_density_kg_per_m=rho)
        raw[f'classical EA {ea:g} rho {rho:g}'] = _limit(
            suite, f'classical ascent, EA {ea:g} N, {rho:g} kg/m vs rigid', sc,
            simulation.build_elevator(sc)[1].t_end)
    sc = stiff_light('hovering-ascent', tether_axial_stiffness_N=1e5)
    for start in (400.0, 0.0):
        raw[f'hovering from {start:g} s'] = _limit(
            suite, f'hovering ascent 5 d, EA 1e5 N, rigid from t = {start:g} s', sc,
            5 * 86400.0, start)
    return raw


def builtins(suite) -> dict:
    """Every built-in scenario in full.

    Rigid and with `--set tether_model=lumped` (CI runs them shortened: test_cli_simulate_lumped):
    walls, ends, largest tensions, slack, and for the feedback laws the arrival and the final
    swing.
    """
    raw = {}
    for name in scenario_mod.builtin_names():
        sc = scenario_mod.load(name)
        rigid_wall, rigid = _run(sc)
        wall, lumped = _run(sc.with_values(tether_model='lumped'))
        su, block = lumped.summary, lumped.summary['lumped']
        values = {'wall s': wall, 'rigid wall s': rigid_wall,
                  'end': su['termination']['reason'],
                  'rigid end': rigid.summary['termination']['reason'],
                  'largest T N': block['largest_element_tension']['tension_N'],
                  'rigid T max N': max(rigid.summary['tension1_N']['max'],
                                       rigid.summary['tension2_N']['max']),
                  'slack intervals': len(block['slack_intervals'])}
        if 'reel_control' in su:
            values.update({'arrival s': su['reel_control']['arrival_s'],
                           'rigid arrival s': rigid.summary['reel_control']['arrival_s'],
                           'final swing rad': su['reel_control']['final_amplitude_rad'],
                           'rigid final swing rad':
                               rigid.summary['reel_control']['final_amplitude_rad']})
        suite.add(7, f'{name}, lumped default tether', 'built-in in full', values)
        raw[name] = {**values, 'lumped': block}
    return raw


def power_fit(nodes, walls) -> float:
    """Return p of the least-squares fit log wall = p log N + c."""
    return float(np.polyfit(np.log(nodes), np.log(walls), 1)[0])


def integrator_scaling(suite, base) -> dict:
    """Measure the integrators' walls on the 35-day hovering ascent against the nodes (issue 23).

    The targets, on TARGETED: the 1 km run within 120 s, the wall ~ N^p with p <= 1.2 from 30
    to 1,500 nodes, the default case within the explicit integrator's 10.7 s of issue 12; the
    figure of wall against nodes.
    """
    raw = {}
    for kind, lengths in SCALING_M.items():
        entries, skipped = [], []
        for length in lengths:
            predicted = _predicted(entries, length)
            if predicted > SCALING_BUDGET_S:
                skipped.append({'max_element_m': length, 'predicted_wall_s': predicted})
                suite.add(7, f'hovering ascent 35 d, {kind}, elements <= {length / 1e3:g} km',
                          'wall vs nodes', {'not run, predicted wall s': predicted})
                continue
            suite.log(f'row 7: {kind}, elements <= {length / 1e3:g} km')
            wall, result = _run(base.with_values(lumped_integrator=kind,
                                                 tether_max_element_m=length))
            lumped = result.summary['lumped']
            entries.append({'max_element_m': length, 'wall_s': wall,
                            'nodes': lumped['nodes_final'], 'steps': result.log.steps,
                            'nfev': result.summary['solver']['rhs_evals'],
                            'largest_tension_N': lumped['largest_element_tension']['tension_N']})
            suite.add(7, f'hovering ascent 35 d, {kind}, elements <= {length / 1e3:g} km',
                      'wall vs nodes', {k: v for k, v in entries[-1].items()
                                        if k != 'max_element_m'})
        p = (power_fit([e['nodes'] for e in entries], [e['wall_s'] for e in entries])
             if len(entries) > 1 else math.nan)
        raw[kind] = {'runs': entries, 'power': p, 'skipped': skipped}
        suite.add(7, f'hovering ascent 35 d, {kind}: wall ~ N^p', 'wall vs nodes', {'p': p})
    implicit = raw[TARGETED]
    fine = (implicit['skipped'][-1]['predicted_wall_s'] if implicit['skipped']
            else implicit['runs'][-1]['wall_s'])
    suite.target('lumped_implicit_1km', f'35-day hovering ascent, 1 km elements, {TARGETED} '
                 '(predicted if not run)', fine, FINE_TARGET_S, fine <= FINE_TARGET_S, 's')
    suite.target('lumped_implicit_power', f'{TARGETED} wall ~ N^p, 30 to 1,500 nodes',
                 implicit['power'], POWER_TARGET, implicit['power'] <= POWER_TARGET)
    wall = implicit['runs'][0]['wall_s']
    suite.target('lumped_default_case', f'35-day hovering ascent, default elements ({TARGETED})',
                 wall, DEFAULT_TARGET_S, wall <= DEFAULT_TARGET_S, 's')
    plot_scaling(raw, FIGURE)
    return raw


def _predicted(entries, length) -> float:
    """Return the wall a run at `length` would take: the fit of the runs so far (p = 2 on one)."""
    if not entries:
        return 0.0
    nodes = entries[-1]['nodes'] * entries[-1]['max_element_m'] / length
    p = (power_fit([e['nodes'] for e in entries], [e['wall_s'] for e in entries])
         if len(entries) > 1 else 2.0)
    return entries[-1]['wall_s'] * (nodes / entries[-1]['nodes']) ** p


def plot_scaling(raw, path, title='35-day hovering ascent, lumped tether: wall against nodes'):
    """Wall against nodes, the three integrators, log-log, with the fitted powers; to path."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(7.0, 5.0), layout='constrained')
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    for kind, marker in (('explicit', 'o'), ('implicit', 's'), ('radau', '^')):
        nodes = np.array([e['nodes'] for e in raw[kind]['runs']], dtype=float)
        walls = np.array([e['wall_s'] for e in raw[kind]['runs']])
        p, c = np.polyfit(np.log(nodes), np.log(walls), 1)
        points, = ax.loglog(nodes, walls, marker, label=f'{kind} (wall ~ N^{p:.2f})')
        ax.loglog(nodes, np.exp(c) * nodes ** p, '-', alpha=0.5, color=points.get_color())
    ax.axhline(FINE_TARGET_S, color='grey', ls=':', label='120 s (1 km target)')
    ax.set_xlabel('nodes at the end of the run')
    ax.set_ylabel('core wall, s')
    ax.set_title(title, fontsize=10)
    ax.grid(True, which='both', alpha=0.3)
    ax.legend()
    fig.savefig(path, dpi=120)
