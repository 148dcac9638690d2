"""Every figure of docs/validation.md, in the document's order.

What is measured, from which run, against which reference, at which tolerance (see `figures` for
the relations).

Tolerances are the stated precision of the document: where a figure agrees with its
reference, the tolerance keeps a margin of 1.1 to 10 over the measured difference; bounds and
targets are the paper's or the design's own.
"""

from dataclasses import replace
import math

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.control.controlled_run import final_amplitude, swing_window
from phobos_elevator_ros.core.control.libration_damping import net_pull, station_position
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.probe.propagator import propagate, rest_release_state
from phobos_elevator_ros.core.rigid import adiabatic, simulation
from phobos_elevator_ros.core.rigid.libration import (
    hill_radius,
    l1_distance_from_phobos,
    l1_height_above_anchor,
)
from scipy.integrate import quad

from . import lumped_checks as lumped, measures, runs, walls
from .figures import CHECKED, days, Figure, fixed, listing, LONG, MACHINE, percent, sci, sig, text

DAY = runs.DAY
FIGURES: dict[str, Figure] = {}


def add(key: str, label: str, measure, fmt=sig(4), unit: str = '', **options) -> None:
    if key in FIGURES:
        raise ValueError(f'figure {key} defined twice')
    FIGURES[key] = Figure(key, label, measure, fmt, unit, **options)


def seconds(v: float) -> str:
    return f'{fixed(0)(v)} s = {days(2)(v)}'


def run(name, **overrides):
    return runs.run(name, **overrides)


def summary(name, **overrides) -> dict:
    return runs.run(name, **overrides).summary


# == the paper's claims ===========================================================================
ORBIT = MarsPhobosOrbit()
R_A = measures.ANCHOR

add('l1.height', 'L1 above the anchor, R_A = 13.0 km (equilibrium root)',
    lambda: l1_height_above_anchor(ORBIT, R_A), fixed(0), 'm', reference=3.4e3,
    source='paper §1', relation='abs', tolerance=200.0, diff_fmt=fixed(0))
add('l1.hill', 'the same from the Hill radius a (mu/3)^(1/3)', lambda: hill_radius(ORBIT) - R_A,
    fixed(0), 'm', reference=lambda: l1_height_above_anchor(ORBIT, R_A),
    source='equilibrium root', relation='abs', tolerance=20.0, diff_fmt=fixed(0))
add('l1.anchor_for_paper', 'R_A that would put L1 3.4 km above the anchor',
    lambda: (l1_distance_from_phobos(ORBIT) - 3.4e3) / 1e3, fixed(2), 'km')

add('ca.t1_max', 'T1, largest over every step', lambda: summary('classical-ascent')
    ['tension1_N']['max'], fixed(3), 'N', reference=2.5, source='paper §4.1', relation='abs',
    tolerance=0.05, diff_fmt=fixed(3))
add('ca.t1_max_time', 'instant of the largest 1 s sample of T1',
    lambda: runs.fine_tension_maxima('classical-ascent', 1.0)['sampled']['tension1_N'][1],
    fixed(0), 's', reference=lambda: simulation.build_elevator(
        scenario.load('classical-ascent'))[1].phase_boundaries[2],
    source='start of the final braking', relation='min', diff_fmt=fixed(0))
add('ca.t1_max_before_end', 'the same, before the end of the run',
    lambda: summary('classical-ascent')['t_end_s']
    - runs.fine_tension_maxima('classical-ascent', 1.0)['sampled']['tension1_N'][1],
    fixed(0), 's')
add('ca.t2_max', 'T2, largest over every step', lambda: summary('classical-ascent')
    ['tension2_N']['max'], fixed(3), 'N', reference=2.5, source='paper §4.1', relation='max',
    diff_fmt=fixed(3))
add('ca.t2_max_time', 'instant of the largest 1 s sample of T2 (first 600 s)',
    lambda: float(_argmax_time(runs.fine_series('classical-ascent', 1.0, 600.0), 'tension2_N')),
    fixed(0), 's')


def _argmax_time(series: dict, key: str) -> float:
    return series['t_s'][int(np.argmax(series[key]))]


def _extreme_time(name: str, segment: int, pick) -> float:
    """Return the instant of the swing extremum of theta_segment chosen by `pick` (min or max)."""
    extrema = run(name).log.extrema[segment - 1]
    return pick(extrema, key=lambda e: e[1])[0]


add('ca.th1_min', 'th1, smallest', lambda: summary('classical-ascent')['theta1_rad']['min'],
    fixed(3), 'rad')
add('ca.th1_min_time', 'its instant', lambda: _extreme_time('classical-ascent', 1, min),
    fixed(0), 's')
add('ca.th1_max', 'th1, largest', lambda: summary('classical-ascent')['theta1_rad']['max'],
    fixed(3), 'rad')
add('ca.th2_min', 'th2, smallest', lambda: summary('classical-ascent')['theta2_rad']['min'],
    fixed(3), 'rad')
add('ca.th2_max', 'th2, largest', lambda: summary('classical-ascent')['theta2_rad']['max'],
    fixed(3), 'rad')
add('ca.th2_max_before_end', 'its instant, before the end',
    lambda: summary('classical-ascent')['t_end_s'] - _extreme_time('classical-ascent', 2, max),
    fixed(0), 's')
WHIP_S = 900.0       # the first and last 15 minutes, when a segment is tens of metres long


def _largest_swing_between(name: str) -> float:
    result = run(name)
    t_end = result.summary['t_end_s']
    return max(abs(v) for i in (1, 2) for v in runs.extremes(result, i, WHIP_S, t_end - WHIP_S))


add('ca.th_between', 'largest |th1|, |th2| after the first and before the last 15 min',
    lambda: _largest_swing_between('classical-ascent'), fixed(3), 'rad', reference=0.1,
    source='initial |th|', relation='abs', tolerance=0.025, diff_fmt=fixed(3))

add('cd.t1_max', 'T1, largest over every step', lambda: summary('classical-descent')
    ['tension1_N']['max'], fixed(3), 'N', reference=2.5, source='paper §4.2: at most',
    relation='min', diff_fmt=fixed(3))
add('cd.t2_max', 'T2, largest over every step', lambda: summary('classical-descent')
    ['tension2_N']['max'], fixed(3), 'N', reference=2.5, source='paper §4.2', relation='max',
    diff_fmt=fixed(4))
add('cd.t1_max_time', 'instant of the largest 0.1 s sample of T1',
    lambda: _argmax_time(runs.fine_series('classical-descent', 0.1, 600.0), 'tension1_N'),
    fixed(1), 's')
add('cd.t2_max_time', 'instant of the largest 0.1 s sample of T2',
    lambda: _argmax_time(runs.fine_series('classical-descent', 0.1, 600.0), 'tension2_N'),
    fixed(1), 's')
for _i in (1, 2):
    add(f'cd.t{_i}_after', f'T{_i}, largest 0.1 s sample after the first 200 s',
        lambda i=_i: runs.fine_tension_maxima('classical-descent', 0.1, 200.0)['sampled']
        [f'tension{i}_N'][0], fixed(3), 'N', reference=2.5, source='paper §4.2',
        relation='max', diff_fmt=fixed(3))


def _kink(name: str) -> float:
    s = scenario.load(name)
    return s.theta1_rad - s.theta2_rad


add('cd.kink', 'initial kink th1 - th2 at the station', lambda: _kink('classical-descent'),
    fixed(1), 'rad')
add('cd.half_swing', 'first swing extremum of th2 (half a swing period)',
    lambda: run('classical-descent').log.extrema[1][0][0], fixed(1), 's')

for _i in (1, 2):
    add(f'ha.t{_i}_max', f'T{_i}, largest over every step',
        lambda i=_i: summary('hovering-ascent')[f'tension{i}_N']['max'], fixed(3), 'N',
        reference=2.0, source='paper §5.3: at most', relation='min', diff_fmt=fixed(3))
    add(f'ha.t{_i}_2N', f'l2 where T{_i} first reaches 2 N',
        lambda i=_i: _length_at_tension('hovering-ascent', f'tension{i}_N', 2.0), fixed(0),
        'km')


def _length_at_tension(name: str, key: str, level: float) -> float:
    s = run(name).series
    return float(np.interp(runs.first_crossing(s['t_s'], s[key], level), s['t_s'],
                           s['l2_m'])) / 1e3


def _pull_at(name: str, l2: float) -> float:
    """Net pull on a mass at rest l2 below the station of scenario `name`, m/s^2.

    Circular problem: net_pull reads no eccentricity.
    """
    s = scenario.load(name)
    return net_pull(s.orbit, station_position(s), l2)


def _mars_distance(l2: float) -> float:
    s = scenario.load('hovering-ascent')
    return station_position(s) - l2 + s.orbit.mu * s.semi_major_axis_m


add('ha.pull_1500', 'net pull on the end-mass at rest at l2 = 1500 km (circular)',
    lambda: _pull_at('hovering-ascent', 1.5e6), fixed(4), 'm/s^2')
add('ha.mars_distance', 'its distance from Mars', lambda: _mars_distance(1.5e6) / 1e3, fixed(0),
    'km')
add('ha.static_t2', 'static T2 = m2 x net pull at l2 = 1500 km',
    lambda: scenario.load('hovering-ascent').m2_kg * _pull_at('hovering-ascent', 1.5e6),
    fixed(2), 'N',
    reference=2.0, source='paper §5.3: at most', relation='min', diff_fmt=fixed(2))
TWO_DAYS = 2.0 * DAY


def _half_range(name: str, segment: int, last: bool) -> float:
    result = run(name)
    t_end = result.summary['t_end_s']
    span = (t_end - TWO_DAYS, t_end) if last else (0.0, TWO_DAYS)
    return runs.half_range(result, segment, *span)


for _i in (1, 2):
    add(f'ha.th{_i}_first', f'th{_i}, half peak-to-peak over the first 2 days',
        lambda i=_i: _half_range('hovering-ascent', i, False), sig(3), 'rad')
    add(f'ha.th{_i}_last', f'th{_i}, half peak-to-peak over the last 2 days',
        lambda i=_i: _half_range('hovering-ascent', i, True), sig(3), 'rad')
    add(f'ha.th{_i}_damped', f'th{_i}: last 2 days over the first 2',
        lambda i=_i: (_half_range('hovering-ascent', i, True)
                      / _half_range('hovering-ascent', i, False)),
        sig(2), reference=0.2, source='damped five-fold', relation='max')
add('ha.a71_end', 'A(1500 km) of eq. (71), C from th2 = -0.1 at l0 = 10 m',
    lambda: summary('hovering-ascent')['adiabatic']['final_adiabatic_amplitude_rad'], sci(2),
    'rad')
add('ha.env_end', 'measured th2 envelope at the end',
    lambda: summary('hovering-ascent')['adiabatic']['final_numeric_amplitude_rad'], sig(3), 'rad')
add('ha.env_ratio', 'median of envelope / A(l) over the run',
    lambda: float(np.median(run('hovering-ascent').envelope['numeric_rad']
                            / run('hovering-ascent').envelope['adiabatic_rad'])),
    fixed(0), reference=100.0, source='orders of magnitude', relation='min', diff_fmt=fixed(0))

add('hd.env_slack', 'measured th2 envelope when segment 2 goes slack',
    lambda: summary('hovering-descent')['adiabatic']['final_numeric_amplitude_rad'], fixed(2),
    'rad', reference=1.0, source='paper §5.4', relation='abs', tolerance=0.1,
    diff_fmt=fixed(2))
add('hd.a71_slack', 'A(l) of eq. (71) there', lambda: summary('hovering-descent')['adiabatic']
    ['final_adiabatic_amplitude_rad'], fixed(2), 'rad')
add('hd.env_median', 'median |envelope / A(l) - 1| over the retrieval',
    lambda: summary('hovering-descent')['adiabatic']['median_relative_difference'],
    percent(1), reference=0.0, source='eq. (71)', relation='abs', tolerance=0.1,
    diff_fmt=percent(1))
add('hd.cycles', 'half-cycles measured', lambda: summary('hovering-descent')['adiabatic']
    ['cycles'], fixed(0))
add('hd.end', 'end of the run', lambda: summary('hovering-descent')['termination']['reason'],
    text, reference='slack_segment', source='segment 2 slack', relation='equal')
add('hd.slack_t', 'instant of the slack', lambda: summary('hovering-descent')['termination']
    ['t_s'], fixed(0), 's')
add('hd.slack_days', 'the same in days', lambda: summary('hovering-descent')['termination']
    ['t_s'], days(2))
add('hd.slack_l2', 'l2 there', lambda: summary('hovering-descent')['termination']['l2_m'] / 1e3,
    fixed(2), 'km')
add('hd.th2_max', 'largest |th2| before the slack',
    lambda: max(abs(v) for v in summary('hovering-descent')['theta2_rad'].values()), fixed(3),
    'rad')

PROBE_LENGTHS_KM = {500: 'orbit', 1000: 'orbit', 1400: 'entry_interface', 1500: 'mars_impact'}


def _probe(km: int) -> dict:
    if km == 1500:
        return summary('probe-release')['probe']
    return summary('probe-release', release_length_m=km * 1e3)['probe']


for _km, _outcome in PROBE_LENGTHS_KM.items():
    add(f'probe.{_km}.outcome', f'release at l2 = {_km} km: outcome',
        lambda km=_km: _probe(km)['outcome'], text, reference=_outcome,
        source='paper Fig. 7', relation='equal')
    add(f'probe.{_km}.periapsis', f'release at l2 = {_km} km: periapsis altitude',
        lambda km=_km: _probe(km)['periapsis_altitude_km'], fixed(0 if _km < 1400 else 1), 'km')
add('probe.1400.time', 'release at l2 = 1400 km: entry interface after',
    lambda: _probe(1400)['time_of_flight_s'], fixed(0), 's')
add('probe.1500.time', 'release at l2 = 1500 km: impact after',
    lambda: _probe(1500)['time_of_flight_s'], fixed(0), 's')
add('probe.shortest_surface', 'shortest rest release reaching the surface',
    lambda: _probe(1500)['shortest_release_to_surface_km'], fixed(1), 'km')
add('probe.shortest_entry', 'shortest rest release reaching the entry interface',
    lambda: _probe(1500)['shortest_release_to_entry_interface_km'], fixed(1), 'km')

# == where the project differs for reasons of physics =============================================


def _ascent() -> scenario.Scenario:
    return scenario.load('hovering-ascent')


def _last_push() -> float:
    series = runs.fine_series('hovering-ascent', 0.1, 600.0)
    return float(series['t_s'][series['tension2_N'] < 0.0][-1])


add('slack.asked', "the paper's ramp at t = 0: pi V / (2 t_v)",
    lambda: math.pi * _ascent().reel_speed_mps / (2.0 * _ascent().ramp_time_s) * 1e3,
    fixed(2), 'mm/s^2', reference=lambda: 1e3 * _pull_at('hovering-ascent', 10.0),
    source='net pull at 10 m', relation='min', diff_fmt=fixed(2))
add('slack.pull', 'net pull on the end-mass 10 m below the station',
    lambda: 1e3 * _pull_at('hovering-ascent', 10.0), fixed(2),
    'mm/s^2')
add('slack.last_push', 'last 0.1 s sample with T2 < 0',
    _last_push, fixed(0), 's')
add('slack.t2_min', 'smallest T2 (every step)', lambda: run('hovering-ascent').log
    .tension_min[1], fixed(4), 'N', reference=0.0, source='pushing', relation='max',
    diff_fmt=fixed(4))
add('slack.events', 'slack events of the run', lambda: summary('hovering-ascent')
    ['slack_events'], fixed(0), reference=1, source='one, at the start', relation='equal')


def shortest_taut_ramp() -> float:
    """Return the shortest ramp t_v (to 1 s) keeping the hovering ascent's segment 2 taut, s.

    Taut at the start; the ascent is shortened to 20 km, since the start is what matters.
    """
    def taut(ramp):
        return run('hovering-ascent', ramp_time_s=float(ramp),
                   reel_target_m=20e3).summary['slack_events'] == 0
    low, high = 200, 400
    while high - low > 1:
        middle = (low + high) // 2
        low, high = (low, middle) if taut(middle) else (middle, high)
    return float(high)


add('slack.shortest_ramp', 'shortest t_v that keeps segment 2 taut', shortest_taut_ramp,
    fixed(0), 's')

# == the project's own checks =====================================================================
add('own.jacobi', 'Jacobi integral, 10 orbits: drift / |H|',
    lambda: measures.jacobi_drift()['relative'], sci(1), reference=1e-12,
    source='round-off', relation='max', noise=True)
add('own.jacobi_swing', "the same drift / the swing's own energy",
    lambda: measures.jacobi_drift()['of_swing'], sci(1), reference=1e-8, relation='max',
    source='round-off', noise=True)
add('own.jacobi_range', 'range of th1 over the run', lambda: measures.jacobi_drift()
    ['theta1_range'], fixed(2), 'rad', reference=0.1, source='not a rest state',
    relation='min', diff_fmt=fixed(2))
for _c in ('classical', 'hovering'):
    add(f'own.work_{_c}', f'{_c}: largest residual of H - H0 + work / total work',
        lambda c=_c: measures.reel_work_residual(c)['residual'], sci(1), reference=1e-8,
        source='round-off', relation='max', noise=True)
    add(f'own.work_{_c}_J', f"{_c}: the reel's work", lambda c=_c: measures.reel_work_residual(c)
        ['work_J'], fixed(0), 'J', reference=1e3, source='real work', relation='min',
        diff_fmt=fixed(0))
for _key, _label, _tol in (('angle', 'th1, th2: largest difference', 5e-7),
                           ('rate', "th1', th2': largest difference / largest |rate|", 1e-6),
                           ('tension', 'T1, T2: largest difference / largest |T|', 2e-7)):
    add(f'own.second_{_key}', _label, lambda k=_key: measures.second_formulation_errors()[k],
        sci(1), 'rad' if _key == 'angle' else '', reference=0.0, source='same physics',
        relation='abs', tolerance=_tol, diff_fmt=sci(1), noise=True)
OMEGA_LENGTHS_KM = (0.5, 2, 20, 200, 1500)
for _km in OMEGA_LENGTHS_KM:
    add(f'own.omega_{_km:g}km', f'l2 = {_km:g} km: measured omega',
        lambda km=_km: measures.swing_frequency(km * 1e3), sci(5), 'rad/s',
        reference=lambda km=_km: measures.corrected_omega(km * 1e3), source='eq. (64)',
        relation='rel', tolerance=5e-6)
add('own.omega_printed', 'l2 = 2 km: printed eq. (64) / measured omega - 1',
    lambda: measures.printed_omega(2e3) / measures.swing_frequency(2e3) - 1.0, percent(2),
    reference=lambda: measures.printed_omega(2e3) / measures.corrected_omega(2e3) - 1.0,
    source='printed / corrected - 1', relation='abs', tolerance=1e-5, diff_fmt=sci(1))
for _key, (_start, _target) in (('deploy', (20e3, 300e3)), ('retrieve', (300e3, 20e3))):
    add(f'own.adiabatic_{_key}', f'{_start / 1e3:g} -> {_target / 1e3:g} km: spread of '
        'A^2 l^2 omega / its mean', lambda a=_start, b=_target:
        measures.adiabatic_invariant(a, b)['spread'], percent(1), reference=0.0,
        source='eq. (70)', relation='abs', tolerance=0.035, diff_fmt=percent(1))
    add(f'own.adiabatic_{_key}_ratio', 'the amplitude changes by a factor',
        lambda a=_start, b=_target: measures.adiabatic_invariant(a, b)['amplitude_ratio'],
        fixed(1), reference=3.0, source='not a constant swing', relation='min',
        diff_fmt=fixed(1))
    add(f'own.adiabatic_{_key}_heavy', 'the same spread with a 1e8 kg station',
        lambda a=_start, b=_target: measures.adiabatic_invariant(a, b, 1e8)['spread'],
        percent(1))
add('own.adiabatic_epsilon', "V / (l omega) at the window's short end",
    lambda: measures.adiabatic_invariant(20e3, 300e3)['epsilon'], percent(1))
add('own.adiabatic_short', 'that end: l2', lambda: measures.adiabatic_invariant(20e3, 300e3)
    ['shortest_m'] / 1e3, fixed(0), 'km')
add('own.statics', 'T1, T2 at rest on the primary line, 3 cases: largest relative difference',
    measures.statics_error, sci(1), reference=0.0, source='net pull by hand', relation='abs',
    tolerance=1e-12, diff_fmt=sci(1), noise=True)
add('own.l1_balance', 'L1: relative residual of the balance of forces', measures.l1_balance,
    sci(1), reference=0.0, source='equilibrium', relation='abs', tolerance=1e-12,
    diff_fmt=sci(1), noise=True)
for _km in (600, 1000, 1300):
    add(f'own.vis_viva_{_km}', f'l2 = {_km} km: flown periapsis - vis-viva periapsis',
        lambda km=_km: measures.probe_periapsis_error(km * 1e3), fixed(2), 'm', reference=0.0,
        source='two-body', relation='abs', tolerance=2.0, diff_fmt=fixed(2))
add('own.reel_end', 'four built-in laws: |l(t_f) - target|',
    lambda: measures.reel_law_errors()['end'], fixed(0), 'm', reference=0.0, source='exact',
    relation='equal')
add('own.reel_jump', "largest change of l' across a phase boundary (+-1e-7 s)",
    lambda: measures.reel_law_errors()['jump_v'], sci(1), 'm/s', reference=1e-6,
    source='continuous', relation='max', noise=True)
add('own.station_mode', "station's own swing on its 10 km segment, eq. (64) about the anchor",
    lambda: measures.station_swing_frequency() / measures.CIRCULAR.mean_motion, fixed(2), 'n')
add('own.resonance', "l2 where the end segment's frequency equals it",
    lambda: measures.resonant_length() / 1e3, fixed(1), 'km')

# == wall times (machine figures) and the integrator's extremes ==================================
TIMED = ('classical-ascent', 'classical-descent', 'hovering-ascent', 'hovering-descent',
         'probe-release')
for _name in TIMED:
    add(f'wall.{_name}.simulated', f'{_name}: simulated', lambda n=_name:
        summary(n)['t_end_s'], days(2))
    add(f'wall.{_name}.end', f'{_name}: end', lambda n=_name:
        summary(n)['termination']['reason'], text)
    add(f'wall.{_name}.slack', f'{_name}: slack events', lambda n=_name:
        summary(n)['slack_events'], fixed(0))
    add(f'wall.{_name}.nfev', f'{_name}: right-hand-side evaluations', lambda n=_name:
        summary(n)['solver']['rhs_evals'], fixed(0))


def _sampling_gaps() -> list:
    """(integrator extreme - largest 0.1 s sample) of T1 and T2 in both classical runs, N."""
    gaps = []
    for name in ('classical-ascent', 'classical-descent'):
        found = runs.fine_tension_maxima(name, 0.1)
        gaps += [found['integrator'][i] - found['sampled'][f'tension{i + 1}_N'][0]
                 for i in (0, 1)]
    return gaps


add('sampling.gap', 'classical runs: integrator maximum - largest 0.1 s sample, largest',
    lambda: max(_sampling_gaps()), sci(1), 'N')
add('sampling.never_above', "the same, smallest (no sample above the integrator's extreme)",
    lambda: min(_sampling_gaps()), sci(1), 'N', reference=0.0, source='extreme',
    relation='min', diff_fmt=sci(1), spread=1.0)       # a difference of two nearby maxima

# == feedback reel control (issue 13) =============================================================
RETRIEVAL = 'hovering-retrieval-controlled'
BOUNDS = {'arrival': 3 * DAY, 'swing': 0.15, 'final': 0.05}


def control(name, **overrides) -> dict:
    return summary(name, **overrides)['reel_control']


def t2_min(name, **overrides) -> float:
    return run(name, **overrides).log.tension_min[1]


def meets_bounds(name=RETRIEVAL, **overrides) -> bool:
    """Check the retrieval targets.

    At l0 within 3 days, |th2| <= 0.15 rad, final swing < 0.05 rad, segment 2 taut.
    """
    su = summary(name, **overrides)
    c = su['reel_control']
    return (su['termination']['reason'] == 'completed' and c['arrival_s'] is not None
            and c['arrival_s'] <= BOUNDS['arrival'] and c['max_abs_theta_rad'] <= BOUNDS['swing']
            and c['final_amplitude_rad'] < BOUNDS['final'] and su['slack_events'] == 0
            and t2_min(name, **overrides) > 0.0)


def _reel_rates(name) -> tuple:
    series = run(name).series
    v = series['l2_rate_mps']
    return np.abs(v).max(), np.abs(np.diff(v) / np.diff(series['t_s'])).max()


def _ramp_accel(name) -> float:
    s = scenario.load(name)
    return min(s.max_reel_accel_mps2, math.pi * s.reel_speed_mps / (2.0 * s.ramp_time_s))


add('fb.arrival', 'arrival at l0', lambda: control(RETRIEVAL)['arrival_s'], seconds,
    reference=BOUNDS['arrival'], source='target', relation='max', diff_fmt=days(2))
add('fb.end', "end of the run (after the hour's hold)", lambda: summary(RETRIEVAL)['t_end_s'],
    fixed(0), 's')
add('fb.swing', 'largest |th2|', lambda: control(RETRIEVAL)['max_abs_theta_rad'], fixed(3),
    'rad', reference=BOUNDS['swing'], source='target', relation='max', diff_fmt=fixed(3))
add('fb.swing_after_hour', 'largest |th2| after the first hour',
    lambda: max(abs(v) for v in runs.extremes(run(RETRIEVAL), 2, 3600.0)), fixed(3), 'rad')
add('fb.final', 'final swing (the hour at 10 m)', lambda: control(RETRIEVAL)
    ['final_amplitude_rad'], fixed(4), 'rad', reference=BOUNDS['final'], source='target',
    relation='max', diff_fmt=fixed(4))
add('fb.t2_min', 'smallest T2 (every step)', lambda: t2_min(RETRIEVAL), fixed(4), 'N',
    reference=0.0, source='taut', relation='min', diff_fmt=fixed(4))
add('fb.t2_static', 'm2 x net pull at 10 m',
    lambda: scenario.load(RETRIEVAL).m2_kg * _pull_at(RETRIEVAL, 10.0), fixed(4), 'N')
add('fb.slack', 'slack events', lambda: summary(RETRIEVAL)['slack_events'], fixed(0),
    reference=0, source='target', relation='equal')
add('fb.rate', "largest |l2'|", lambda: _reel_rates(RETRIEVAL)[0], fixed(2), 'm/s',
    reference=lambda: scenario.load(RETRIEVAL).max_reel_speed_mps, source='max_reel_speed_mps',
    relation='max', diff_fmt=fixed(2))
add('fb.accel', "largest |l2''|", lambda: _reel_rates(RETRIEVAL)[1], fixed(4), 'm/s^2',
    reference=lambda: _ramp_accel(RETRIEVAL) * (1.0 + 1e-9), source='pi V / (2 t_v)',
    relation='max', diff_fmt=sci(1))
add('fb.th1_min', 'th1 during the retrieval, smallest', lambda: summary(RETRIEVAL)['theta1_rad']
    ['min'], fixed(2), 'rad')
add('fb.th1_max', 'th1 during the retrieval, largest', lambda: summary(RETRIEVAL)['theta1_rad']
    ['max'], fixed(2), 'rad')


def _length_at_swing(name: str, level: float) -> float:
    """l2 where |th2| first reaches `level` (from the samples), m."""
    s = run(name).series
    t = runs.first_crossing(s['t_s'], np.abs(s['theta2_rad']), level)
    return float(np.interp(t, s['t_s'], s['l2_m']))


add('fb.descent_one_rad', 'constant speed: l2 where |th2| first reaches 1 rad',
    lambda: _length_at_swing('hovering-descent', 1.0) / 1e3, fixed(1), 'km')
add('fb.descent_on', 'constant speed, going on through the slack: end',
    lambda: summary('hovering-descent', on_slack='continue')['termination']['reason'], text,
    reference='swing_limit', source='pi/2', relation='equal')
add('fb.descent_on_l2', 'l2 there', lambda: summary('hovering-descent', on_slack='continue')
    ['termination']['l2_m'] / 1e3, fixed(1), 'km')

CASES = (('none (paper)', {}), ('m1 = 30 kg', {'m1_kg': 30.0}), ('m2 = 50 kg', {'m2_kg': 50.0}),
         ('m1 = 1000 kg (m2/m1 = 0.01)', {'m1_kg': 1000.0}),
         ('l1 = 5 km', {'l1_m': 5000.0}),
         ('l1 = 30 km', {'l1_m': 30000.0}), ('start 100 km', {'reel_start_m': 100e3}),
         ('start 400 km', {'reel_start_m': 400e3}),
         ('Phobos at f = 2 rad at t = 0', {'initial_true_anomaly_rad': 2.0}),
         ('control every 120 s', {'telemetry_rate_hz': 1 / 120, 'control_rate_hz': 1 / 120}))


def case_key(overrides: dict) -> str:
    return ','.join(f'{k}={v:g}' for k, v in overrides.items()) or 'paper'


for _label, _ov in CASES:
    _k = case_key(_ov)
    add(f'fb.case.{_k}.arrival', f'{_label}: arrival', lambda o=_ov: control(RETRIEVAL, **o)
        ['arrival_s'], days(2), reference=BOUNDS['arrival'], source='target', relation='max')
    add(f'fb.case.{_k}.swing', f'{_label}: largest |th2|', lambda o=_ov:
        control(RETRIEVAL, **o)['max_abs_theta_rad'], fixed(3), reference=BOUNDS['swing'],
        source='target', relation='max')
    add(f'fb.case.{_k}.final', f'{_label}: final swing', lambda o=_ov: control(RETRIEVAL, **o)
        ['final_amplitude_rad'], fixed(4), reference=BOUNDS['final'], source='target',
        relation='max')
    add(f'fb.case.{_k}.t2', f'{_label}: smallest T2', lambda o=_ov: t2_min(RETRIEVAL, **o),
        fixed(4), 'N', reference=0.0, source='taut', relation='min')
add('fb.station_height_5km', 'l1 = 5 km: station above L1',
    lambda: (5000.0 - l1_height_above_anchor(scenario.load(RETRIEVAL).orbit, R_A)) / 1e3,
    fixed(1), 'km')

add('fb.undamped', 'kappa = 0: end', lambda: summary(RETRIEVAL, damping_gain=0.0)['termination']
    ['reason'], text, reference='swing_limit', source='wind-up', relation='equal')
add('fb.undamped_t', 'kappa = 0: swing limit reached after', lambda: summary(
    RETRIEVAL, damping_gain=0.0)['termination']['t_s'], days(2))
add('fb.undamped_l2', 'kappa = 0: l2 there', lambda: summary(RETRIEVAL, damping_gain=0.0)
    ['termination']['l2_m'] / 1e3, fixed(1), 'km')

TAUT = 'hovering-ascent-taut'
add('taut.slack', 'slack events', lambda: summary(TAUT)['slack_events'], fixed(0), reference=0,
    source='target', relation='equal')
add('taut.t2_min', 'smallest T2', lambda: t2_min(TAUT), fixed(4), 'N', reference=0.0,
    source='taut', relation='min', diff_fmt=fixed(4))
add('taut.arrival', 'arrival at 1500 km', lambda: control(TAUT)['arrival_s'], seconds)
add('taut.final', "final swing over the day's hold", lambda: control(TAUT)['final_amplitude_rad'],
    fixed(4), 'rad', reference=0.02, source='target', relation='max', diff_fmt=fixed(4))
add('taut.final_undamped', 'the same, kappa = 0', lambda: control(TAUT, damping_gain=0.0)
    ['final_amplitude_rad'], fixed(4), 'rad')
add('taut.final_circular', 'the same, e = 0', lambda: control(TAUT, eccentricity=0.0)
    ['final_amplitude_rad'], sig(2), 'rad')
add('taut.circular_ratio', 'e = 0 over e = 0.0151', lambda: control(TAUT, eccentricity=0.0)
    ['final_amplitude_rad'] / control(TAUT)['final_amplitude_rad'], sig(2), reference=0.05,
    source='forced by e', relation='max')


def _end_segment_omega() -> float:
    s = scenario.load(TAUT)
    return adiabatic.omega(s.orbit, station_position(s), s.reel_target_m)


add('taut.omega', 'end segment at 1500 km: omega / n',
    lambda: _end_segment_omega() / scenario.load(TAUT).orbit.mean_motion, fixed(2), 'n')


def _forced_swing() -> float:
    """2 e n^2 / (omega^2 - n^2).

    The response of the end segment to the eccentricity's forcing at the orbital frequency, rad.
    """
    s = scenario.load(TAUT)
    n2, w = s.orbit.mean_motion ** 2, _end_segment_omega()
    return 2.0 * s.eccentricity * n2 / (w * w - n2)


add('taut.forced', 'forced swing 2 e n^2 / (omega^2 - n^2)', _forced_swing, sig(1), 'rad')

SHAPED = 'classical-ascent-shaped'


def three_phase_residual(**overrides) -> float:
    """Return the final swing of a three-phase classical ascent, measured as the feedback runs'."""
    result = run('classical-ascent', **overrides)
    return final_amplitude(result.series['t_s'], result.series['theta1_rad'],
                           result.log.extrema[0], swing_window(result.scenario))


add('shaped.final', 'final swing', lambda: control(SHAPED)['final_amplitude_rad'], fixed(4),
    'rad', reference=lambda: three_phase_residual() / 3.0, source='a third of three-phase',
    relation='max', diff_fmt=fixed(4))
add('shaped.three_phase', 'three-phase ascent: final swing', three_phase_residual, fixed(3),
    'rad')
add('shaped.share', 'shaped over three-phase', lambda: control(SHAPED)['final_amplitude_rad']
    / three_phase_residual(), percent(0))
add('shaped.arrival', 'arrival', lambda: control(SHAPED)['arrival_s'], seconds,
    reference=lambda: 1.1 * summary('classical-ascent')['t_end_s'],
    source='10 % after three-phase', relation='max', diff_fmt=days(2))
add('shaped.shorter', 'shorter than three-phase by', lambda: 1.0 - control(SHAPED)['arrival_s']
    / summary('classical-ascent')['t_end_s'], percent(1))
add('shaped.three_phase_end', 'three-phase ascent: end', lambda: summary('classical-ascent')
    ['t_end_s'], seconds)
add('shaped.t_min', 'smallest T1, T2', lambda: min(run(SHAPED).log.tension_min), fixed(2), 'N',
    reference=0.0, source='taut', relation='min', diff_fmt=fixed(2))
add('shaped.t_max', 'largest T1, T2', lambda: max(run(SHAPED).log.tension_max), fixed(2), 'N')

LEANS = tuple(float(v) for v in np.linspace(0.03, 0.13, 6))
GAINS = tuple(float(v) for v in np.linspace(0.5, 4.5, 5))


def _sweep_count(test, leans=LEANS, gains=GAINS) -> int:
    return sum(bool(test(lean, gain)) for lean in leans for gain in gains)


def _gain_run(lean, gain, **overrides):
    return summary(RETRIEVAL, lean_angle_rad=lean, damping_gain=gain, **overrides)


add('gain.weak', 'kappa = 0.5: runs meeting the bounds (of 6)',
    lambda: _sweep_count(lambda a, k: meets_bounds(lean_angle_rad=a, damping_gain=k),
                         gains=(0.5,)), fixed(0), reference=0, source='fails everywhere',
    relation='equal')
add('gain.slow', 'th_L = 0.03: runs at l0 within 3 days (of 5)',
    lambda: _sweep_count(lambda a, k: _gain_run(a, k)['termination']['reason'] == 'completed',
                         leans=(0.03,)), fixed(0), reference=0, source='none arrives',
    relation='equal')
add('gain.lean', 'th_L = 0.13: runs with |th2| <= 0.15 rad (of 5)',
    lambda: _sweep_count(lambda a, k: _gain_run(a, k)['reel_control']['max_abs_theta_rad']
                         <= BOUNDS['swing'], leans=(0.13,)), fixed(0), reference=0,
    source='all lean past', relation='equal')
add('gain.edge', 'th_L = 0.11: runs meeting the bounds (of 5)',
    lambda: _sweep_count(lambda a, k: meets_bounds(lean_angle_rad=a, damping_gain=k),
                         leans=(0.11,)), fixed(0))
add('gain.middle', 'th_L = 0.05-0.09, kappa >= 1.5: runs meeting the bounds (of 12)',
    lambda: _sweep_count(lambda a, k: meets_bounds(lean_angle_rad=a, damping_gain=k),
                         leans=LEANS[1:4], gains=GAINS[1:]), fixed(0), reference=12,
    source='all', relation='equal')
FAST = {'reel_speed_mps': 10.0, 'lean_angle_rad': 0.1, 'damping_gain': 3.0,
        'reel_rate_per_s': 4e-4}
add('gain.fast_arrival', 'fastest gains: arrival', lambda: control(RETRIEVAL, **FAST)
    ['arrival_s'], days(2))
add('gain.fast_swing', 'fastest gains: largest |th2|', lambda: control(RETRIEVAL, **FAST)
    ['max_abs_theta_rad'], fixed(3), 'rad')
add('gain.fast_final', 'fastest gains: final swing', lambda: control(RETRIEVAL, **FAST)
    ['final_amplitude_rad'], fixed(3), 'rad')
add('gain.fast_t2', 'fastest gains: smallest T2', lambda: t2_min(RETRIEVAL, **FAST), fixed(4),
    'N')
add('gain.fast_meets', 'fastest gains meet the bounds', lambda: meets_bounds(**FAST), text,
    reference=True, source='target', relation='equal')
add('gain.fast_5km', 'fastest gains, l1 = 5 km: largest |th2|',
    lambda: control(RETRIEVAL, **FAST, l1_m=5000.0)['max_abs_theta_rad'], fixed(3), 'rad',
    reference=BOUNDS['swing'], source='target', relation='min', diff_fmt=fixed(3))
MIDDLE = {'lean_angle_rad': 0.07, 'damping_gain': 2.5}
add('gain.mid_arrival', 'th_L = 0.07, kappa = 2.5: arrival', lambda: control(RETRIEVAL, **MIDDLE)
    ['arrival_s'], days(2))
add('gain.mid_cases', 'th_L = 0.07, kappa = 2.5: cases of the table meeting the bounds (of 10)',
    lambda: sum(meets_bounds(**MIDDLE, **o) for _, o in CASES), fixed(0), reference=9,
    source='all but m1 = 1000 kg', relation='equal')
add('gain.mid_heavy_final', 'the same, m1 = 1000 kg: final swing',
    lambda: control(RETRIEVAL, **MIDDLE, m1_kg=1000.0)['final_amplitude_rad'], fixed(3), 'rad',
    reference=BOUNDS['final'], source='target', relation='min', diff_fmt=fixed(3))
add('gain.mid_heavy_swing', 'the same, m1 = 1000 kg: largest |th2|',
    lambda: control(RETRIEVAL, **MIDDLE, m1_kg=1000.0)['max_abs_theta_rad'], fixed(3), 'rad')


def shortest_retrieval(lean: float) -> float:
    """Return the retrieval time from 250 km to 10 m at the whole lean cap, at most 10 m/s, s.

    The nominal speed taken as the lean cap th_L P(l) / (2 n): the integral of
    dl / min(10, th_L P(l) / (2 n)).
    """
    s = scenario.load(RETRIEVAL)
    b, n = station_position(s), s.orbit.mean_motion
    cap = s.max_reel_speed_mps

    def pace(l):  # noqa: E741 (l: a length, the paper's symbol)
        return 1.0 / min(cap, lean * adiabatic.restoring_pull(s.orbit, b, l) / (2.0 * n))
    return quad(pace, s.reel_target_m, s.reel_start_m, limit=200)[0]


add('gain.bound_015', 'lean bound: shortest retrieval, th_L = 0.15 rad',
    lambda: shortest_retrieval(0.15), days(2))
add('gain.bound_010', 'lean bound: shortest retrieval, th_L = 0.1 rad',
    lambda: shortest_retrieval(0.1), days(2))

SPEEDS = tuple(float(v) for v in np.linspace(0.5, 3.5, 7))
for _v in SPEEDS:
    add(f'trade.{_v:g}.arrival', f'V = {_v:g} m/s: arrival', lambda v=_v:
        control(SHAPED, reel_speed_mps=v)['arrival_s'], days(2))
    add(f'trade.{_v:g}.final', f'V = {_v:g} m/s: final swing', lambda v=_v:
        control(SHAPED, reel_speed_mps=v)['final_amplitude_rad'], sig(2), 'rad')
    add(f'trade.{_v:g}.three_phase', f'V = {_v:g} m/s: three-phase ascent', lambda v=_v:
        _three_phase_outcome(v), text)


add('trade.slack_segment', 'three-phase ascent at V = 2.5 m/s: the segment that goes slack',
    lambda: run('classical-ascent', reel_speed_mps=2.5).log.events[0].segment, fixed(0),
    reference=1, source="the climber's own", relation='equal')


def _three_phase_outcome(speed: float) -> str:
    su = summary('classical-ascent', reel_speed_mps=speed)
    end = su['termination']
    if end['reason'] == 'completed':
        return f'{days(2)(end["t_s"])} / completed'
    return f'{end["reason"].replace("_", " ")} at t = {fixed(0)(end["t_s"])} s'


KAPPAS = tuple(float(v) for v in np.linspace(0.0, 4.0, 9))


def _kappa_finals(kappas=KAPPAS) -> list:
    return [control(SHAPED, damping_gain=k)['final_amplitude_rad'] for k in kappas]


add('trade.kappa0', 'V = 0.5 m/s, kappa = 0: final swing', lambda: _kappa_finals((0.0,))[0],
    fixed(3), 'rad')
add('trade.kappa1', 'kappa = 1: final swing', lambda: _kappa_finals((1.0,))[0], fixed(3), 'rad')
add('trade.kappa_low', 'kappa = 1.5-4: smallest final swing', lambda: min(_kappa_finals(
    KAPPAS[3:])), fixed(3), 'rad')
add('trade.kappa_high', 'kappa = 1.5-4: largest final swing', lambda: max(_kappa_finals(
    KAPPAS[3:])), fixed(3), 'rad')
add('trade.kappa0_arrival', 'kappa = 0: arrival', lambda: control(SHAPED, damping_gain=0.0)
    ['arrival_s'], days(2))
add('trade.kappa4_arrival', 'kappa = 4: arrival', lambda: control(SHAPED, damping_gain=4.0)
    ['arrival_s'], days(2))
add('trade.floor', 'three-phase ascent without initial swing: final swing',
    lambda: three_phase_residual(theta1_rad=0.0, theta2_rad=0.0), fixed(3), 'rad')

# == the lumped-mass tether (issue 12) ============================================================
LUMPED_ROWS = ('classical-ascent', 'classical-descent', 'hovering-ascent', 'hovering-descent')
OUT_OF_PLANE = 0.05


def lumped_run(name, **overrides):
    return run(name, tether_model='lumped', **overrides)


def lumped_block(name, **overrides) -> dict:
    return lumped_run(name, **overrides).summary['lumped']


def _largest(name) -> dict:
    return lumped_block(name)['largest_element_tension']


def _length_at(name, i, t) -> float:
    el = simulation.build_elevator(scenario.load(name))[0]
    return (el.law1 if i == 1 else el.law2)(t)[0]


def _slack(name, **overrides) -> list:
    return lumped_block(name, **overrides)['slack_intervals']


for _i in (1, 2):
    add(f'lumped.hovering-descent.rigid_t{_i}', f'hovering-descent, rigid: largest T{_i}',
        lambda i=_i: summary('hovering-descent')[f'tension{i}_N']['max'], fixed(3), 'N')
for _name in LUMPED_ROWS:
    for _i in (1, 2):
        add(f'lumped.{_name}.out_of_plane{_i}', f'{_name}: largest out-of-plane angle of '
            f'segment {_i} (start {OUT_OF_PLANE} rad)', lambda n=_name, i=_i: lumped_block(
                n, theta1_out_of_plane_rad=OUT_OF_PLANE, theta2_out_of_plane_rad=OUT_OF_PLANE)
            ['largest_out_of_plane_rad'][f'segment{i}'], fixed(3), 'rad')
    add(f'lumped.{_name}.largest', f'{_name}, lumped: largest element tension',
        lambda n=_name: _largest(n)['tension_N'], fixed(3 if _name.startswith('c') else 2), 'N')
    add(f'lumped.{_name}.largest_t', f'{_name}, lumped: its instant',
        lambda n=_name: _largest(n)['t_s'], fixed(0), 's')
    add(f'lumped.{_name}.largest_segment', f'{_name}, lumped: its segment',
        lambda n=_name: _largest(n)['segment'], fixed(0))
    add(f'lumped.{_name}.intervals', f'{_name}, lumped: slack intervals',
        lambda n=_name: len(_slack(n)), fixed(0))
    add(f'lumped.{_name}.end', f'{_name}, lumped: end', lambda n=_name: lumped_run(n).summary
        ['termination']['reason'], text)
    add(f'lumped.{_name}.end_t', f'{_name}, lumped: end at', lambda n=_name: lumped_run(n)
        .summary['termination']['t_s'], fixed(0), 's')
for _name, _i in (('classical-ascent', 1), ('classical-descent', 2)):
    add(f'lumped.{_name}.top_t{_i}', f'{_name}, lumped: largest top tension of segment {_i}',
        lambda n=_name, i=_i: lumped_run(n).summary[f'tension{i}_N']['max'], fixed(3), 'N')
    add(f'lumped.{_name}.rigid_slack', f'{_name}, rigid: slack events',
        lambda n=_name: summary(n)['slack_events'], fixed(0))
    add(f'lumped.{_name}.element', f'{_name}: the element of the largest tension, its length',
        lambda n=_name: _length_at(n, _largest(n)['segment'], _largest(n)['t_s']) / 1e3,
        fixed(2), 'km')
    add(f'lumped.{_name}.rigid_end', f'{_name}, rigid: end at', lambda n=_name: summary(n)
        ['termination']['t_s'], fixed(0), 's')


def _axial_period(s) -> float:
    return 2.0 * math.pi * math.sqrt(s.total_length_m * (s.m1_kg + s.m2_kg)
                                     / s.tether_axial_stiffness_N)


add('lumped.axial_period', 'classical: axial period of the 100 km segment with climber and '
    'station, 2 pi sqrt(l (m1 + m2) / EA)',
    lambda: _axial_period(scenario.load('classical-ascent')) / 60.0, fixed(0), 'min')
add('lumped.braking', 'classical: duration of the final braking', lambda: scenario.load(
    'classical-ascent').ramp_time_s, fixed(0), 's')

HA = 'hovering-ascent'
add('lumped.ha.rigid_max_l2', 'hovering-ascent, rigid: l2 at the largest sample of T1',
    lambda: _length_at(HA, 2, _argmax_time(run(HA).series, 'tension1_N')) / 1e3, fixed(0), 'km')
add('lumped.ha.largest_l2', 'hovering-ascent: l2 at the largest element tension',
    lambda: _length_at(HA, 2, _largest(HA)['t_s']) / 1e3, fixed(0), 'km')
add('lumped.ha.largest_arc', "hovering-ascent: that element's middle, from the anchor",
    lambda: _largest(HA)['arc_from_anchor_m'] / 1e3, fixed(1), 'km')
add('lumped.ha.slack_total', 'hovering-ascent: slack in all',
    lambda: sum(i['end_s'] - i['start_s'] for i in _slack(HA)), fixed(0), 's')
add('lumped.ha.slack_over', 'hovering-ascent: the last snap',
    lambda: _slack(HA)[-1]['snap_t_s'], fixed(0), 's')
add('lumped.ha.first_start', 'hovering-ascent: first slack interval, start',
    lambda: _slack(HA)[0]['start_s'], fixed(1), 's')
add('lumped.ha.first_end', 'hovering-ascent: first slack interval, end',
    lambda: _slack(HA)[0]['end_s'], fixed(1), 's')
add('lumped.ha.first_snap', 'hovering-ascent: first snap tension',
    lambda: _slack(HA)[0]['snap_tension_N'], fixed(2), 'N')
add('lumped.ha.first_snap_t', 'hovering-ascent: first snap, instant',
    lambda: _slack(HA)[0]['snap_t_s'], fixed(1), 's')
add('lumped.ha.snaps', 'hovering-ascent: the snaps, in order',
    lambda: [i['snap_tension_N'] for i in _slack(HA)], listing(sig(3)), 'N')


def _rigid_t2_at(t: float) -> float:
    series = runs.fine_series('hovering-ascent', 0.1, 600.0)
    return float(np.interp(t, series['t_s'], series['tension2_N']))


add('lumped.ha.rigid_at_snap', 'hovering-ascent, rigid: T2 at the first snap',
    lambda: _rigid_t2_at(_slack(HA)[0]['snap_t_s']), fixed(3), 'N')
add('lumped.ha.snap_ratio', 'hovering-ascent: first snap over the rigid T2 then',
    lambda: _slack(HA)[0]['snap_tension_N'] / FIGURES['lumped.ha.rigid_at_snap'].measure(),
    fixed(0))
add('lumped.ha.tether_mass', 'hovering-ascent: tether mass at 1500 km',
    lambda: lumped_block(HA)['tether_mass_kg'], fixed(1), 'kg')
add('lumped.ha.added', 'hovering-ascent: largest element tension - rigid largest T1',
    lambda: _largest(HA)['tension_N'] - summary(HA)['tension1_N']['max'], fixed(1), 'N')


def _breaking() -> float:
    return scenario.load(HA).tether_breaking_load_N


add('lumped.breaking', 'breaking load of the default tether', _breaking, fixed(1), 'N')
add('lumped.ha.factor_rigid', 'safety factor on the rigid largest T1',
    lambda: _breaking() / summary(HA)['tension1_N']['max'], fixed(1))
add('lumped.ha.factor', 'safety factor on the largest element tension',
    lambda: _breaking() / _largest(HA)['tension_N'], fixed(1))

HD = 'hovering-descent'
_HD_OOP = {'theta1_out_of_plane_rad': OUT_OF_PLANE, 'theta2_out_of_plane_rad': OUT_OF_PLANE}
add('lumped.hd.slack_total', 'hovering-descent: slack in all',
    lambda: sum(i['end_s'] - i['start_s'] for i in _slack(HD)), fixed(0), 's')
add('lumped.hd.first_start', 'hovering-descent: first slack, start',
    lambda: _slack(HD)[0]['start_s'], fixed(0), 's')
add('lumped.hd.first_l2', 'hovering-descent: first slack, l2',
    lambda: _length_at(HD, 2, _slack(HD)[0]['start_s']) / 1e3, fixed(1), 'km')
add('lumped.hd.first_end', 'hovering-descent: first slack, end',
    lambda: _slack(HD)[0]['end_s'], fixed(0), 's')
add('lumped.hd.first_snap', 'hovering-descent: first snap',
    lambda: _slack(HD)[0]['snap_tension_N'], fixed(2), 'N')
add('lumped.hd.largest_snap', 'hovering-descent: largest snap',
    lambda: max(i['snap_tension_N'] or 0.0 for i in _slack(HD)), fixed(1), 'N')
add('lumped.hd.end_l2', 'hovering-descent, lumped: l2 at the end',
    lambda: lumped_run(HD).summary['termination']['l2_m'] / 1e3, fixed(2), 'km')
add('lumped.hd.seg1_first', 'hovering-descent: segment 1 first slack',
    lambda: next(i['start_s'] for i in _slack(HD) if i['segment'] == 1), fixed(0), 's')
add('lumped.hd.seg1_last', 'hovering-descent: segment 1 slack for good from',
    lambda: [i for i in _slack(HD) if i['segment'] == 1][-1]['start_s'], fixed(0), 's')
add('lumped.hd.oop_end', 'hovering-descent, out-of-plane start: end',
    lambda: lumped_run(HD, **_HD_OOP).summary['termination']['reason'], text)
add('lumped.hd.oop_end_t', 'hovering-descent, out-of-plane start: end at',
    lambda: lumped_run(HD, **_HD_OOP).summary['termination']['t_s'], fixed(0), 's')
add('lumped.hd.oop_end_l2', 'hovering-descent, out-of-plane start: l2 at the end',
    lambda: lumped_run(HD, **_HD_OOP).summary['termination']['l2_m'], fixed(0), 'm')
add('lumped.hd.later', 'hovering-descent: the lumped run ends later by',
    lambda: (lumped_run(HD).summary['termination']['t_s']
             - summary(HD)['termination']['t_s']) / 3600.0, fixed(0), 'h')
add('lumped.hd.reeled', 'hovering-descent: reeled on after the rigid stop',
    lambda: (summary(HD)['termination']['l2_m'] - lumped_run(HD).summary['termination']['l2_m'])
    / 1e3, fixed(1), 'km')
add('lumped.hd.reeled_oop', 'the same with the out-of-plane start',
    lambda: (summary(HD)['termination']['l2_m']
             - lumped_run(HD, **_HD_OOP).summary['termination']['l2_m']) / 1e3, fixed(1), 'km')

PR = 'probe-release'
RELEASES = {'rigid': {'probe_release_velocity': 'tether'},
            'lumped': {'probe_release_velocity': 'tether', 'tether_model': 'lumped'}}


def _release(model: str):
    return run(PR, **RELEASES[model]).probe


def lumped_rest_release() -> dict:
    """Return the rest release (eq. 36) from the lumped run's last instant.

    The probe at l1 + l2 below the anchor at rest, whatever the tether's state (the lumped run with
    the tether's state gives that instant; the rest release needs nothing else).
    """
    result = run(PR, **RELEASES['lumped'])
    s = result.scenario
    flight_orbit = simulation.probe_orbit(s)
    z = rest_release_state(flight_orbit, float(result.series['f_rad'][-1]), s.anchor_radius_m,
                           s.l1_m + s.release_length_m)
    return propagate(flight_orbit, z, simulation.probe_options(s)).summary()


add('lumped.pr.rest_time', 'rest release from the lumped run: impact after',
    lambda: lumped_rest_release()['time_of_flight_s'], fixed(0), 's',
    reference=lambda: _probe(1500)['time_of_flight_s'], source='rigid', relation='abs',
    tolerance=1.0, diff_fmt=sci(1))
add('lumped.pr.rest_periapsis', 'rest release from the lumped run: periapsis',
    lambda: lumped_rest_release()['periapsis_altitude_km'], fixed(1), 'km',
    reference=lambda: _probe(1500)['periapsis_altitude_km'], source='rigid', relation='abs',
    tolerance=0.05, diff_fmt=sci(1))
for _model in RELEASES:
    add(f'lumped.pr.{_model}.x', f'{_model}, tether release: x', lambda m=_model:
        _release(m).rotating[0, 0] / 1e3, fixed(1), 'km')
    add(f'lumped.pr.{_model}.y', f'{_model}, tether release: y', lambda m=_model:
        _release(m).rotating[0, 1] / 1e3, fixed(1), 'km')
    add(f'lumped.pr.{_model}.v', f'{_model}, tether release: velocity', lambda m=_model:
        _release(m).rotating[0, 2:4], lambda v: f'({fixed(3)(v[0])}, {fixed(3)(v[1])})', 'm/s')
    add(f'lumped.pr.{_model}.outcome', f'{_model}, tether release: outcome', lambda m=_model:
        _release(m).outcome, text)
    add(f'lumped.pr.{_model}.time', f'{_model}, tether release: time of flight',
        lambda m=_model: _release(m).time_of_flight, fixed(0), 's')
    add(f'lumped.pr.{_model}.periapsis', f'{_model}, tether release: periapsis',
        lambda m=_model: _release(m).periapsis_altitude / 1e3, fixed(1), 'km')
add('lumped.pr.lower', 'lumped release lower than the rigid one by',
    lambda: (_release('rigid').rotating[0, 0] - _release('lumped').rotating[0, 0]) / 1e3,
    fixed(1), 'km')
add('lumped.pr.stretch', 'that, relative to the 1500 km tether',
    lambda: FIGURES['lumped.pr.lower'].measure() * 1e3 / scenario.load(PR).release_length_m,
    percent(1))
add('lumped.pr.faster', 'lumped release faster by',
    lambda: (np.hypot(*_release('lumped').rotating[0, 2:4])
             - np.hypot(*_release('rigid').rotating[0, 2:4])), fixed(1), 'm/s')
add('lumped.pr.deeper', 'lumped periapsis lower by',
    lambda: (_release('rigid').periapsis_altitude - _release('lumped').periapsis_altitude)
    / 1e3, fixed(0), 'km')

# the stiff, light limit
CLIMB = (('reel_target_m', 20e3), ('tether_axial_stiffness_N', 1e7))


def _climb_span(items=CLIMB) -> float:
    s = lumped.stiff_light('classical-ascent', **dict(items))
    return simulation.build_elevator(s)[1].t_end


def climb_difference(items=CLIMB) -> dict:
    return lumped.rigid_difference('classical-ascent', _climb_span(items), 200, items)


for _key, _label, _tol in (('theta1', 'd th1', 1e-3), ('theta2', 'd th2', 1e-5),
                           ('tension1', 'dT1 / T1', 1e-3), ('tension2', 'dT2 / T2', 1e-3)):
    add(f'stiff.climb.{_key}', f'20 km climb, EA = 1e7 N: largest {_label}',
        lambda k=_key: climb_difference()[k], sci(2), 'rad' if _key.startswith('th') else '',
        reference=0.0, source='rigid', relation='abs', tolerance=_tol, diff_fmt=sci(2))
add('stiff.climb.samples', '20 km climb: instants compared', lambda: climb_difference()
    ['samples'], fixed(0))
add('stiff.stretch', "segment 1's stretch T l / EA at the top (2.5 N, 100 km, 1e7 N)",
    lambda: 2.5 * 100e3 / 1e7 * 100.0, fixed(1), 'cm')
for _ea in (1e4, 1e5):
    add(f'stiff.soft.{_ea:g}', f'20 km climb, EA = {_ea:g} N: largest |dT / T|',
        lambda ea=_ea: max(climb_difference((('reel_target_m', 20e3),
                                             ('tether_axial_stiffness_N', ea)))[k]
                           for k in ('tension1', 'tension2')), percent(1))
    add(f'stiff.soft.{_ea:g}.omega', f'EA = {_ea:g} N: sqrt(EA / (l m2)), l = 100 km',
        lambda ea=_ea: math.sqrt(ea / (100e3 * 100.0)), sig(2), 'rad/s')
HOVER_DAYS = 5.0


def hover_difference(ramp: float) -> dict:
    """Return the first 5 days of the hovering ascent.

    EA = 1e5 N (and no breaking: the stiff snap of a slack start would break the default tether),
    reeled to 259 km so that the law over those days is the full ascent's.
    """
    items = (('ramp_time_s', ramp), ('reel_target_m', 10.0 + 0.5 * 6 * DAY),
             ('tether_axial_stiffness_N', 1e5), ('tether_breaking_load_N', 1e9))
    return lumped.rigid_difference(HA, HOVER_DAYS * DAY, 200, items)


for _ramp, _tols in ((400.0, (2e-5, 2e-5, 1e-4, 1e-4)), (200.0, (None,) * 4)):
    for (_key, _label), _tol in zip((('theta1', 'd th1'), ('theta2', 'd th2'),
                                     ('tension1', 'dT1 / T1'), ('tension2', 'dT2 / T2')),
                                    _tols):
        extra = {} if _tol is None else {'reference': 0.0, 'source': 'rigid',
                                         'relation': 'abs', 'tolerance': _tol,
                                         'diff_fmt': sci(2)}
        add(f'stiff.hover{_ramp:g}.{_key}', f'hovering ascent, 5 days, EA = 1e5 N, t_v = '
            f'{_ramp:g} s: largest {_label}', lambda r=_ramp, k=_key: hover_difference(r)[k],
            sci(2), 'rad' if _key.startswith('th') else '', **extra)

# long runs: measured by `make validation`, not asserted (minutes)
FULL = (('tether_axial_stiffness_N', 1e7),)


def full_climb() -> dict:
    return lumped.rigid_difference('classical-ascent', _climb_span(FULL), 2000, FULL)


for _key, _label in (('theta', 'd th'), ('tension', 'dT / T')):
    for _suffix, _where in (('_long', 'while l2 >= 100 m'), ('', 'whole run')):
        add(f'long.climb.{_key}{_suffix}', f'full climb, EA = 1e7 N: largest {_label}, {_where}',
            lambda k=_key, sfx=_suffix: max(full_climb()[f'{k}1{sfx}'],
                                            full_climb()[f'{k}2{sfx}']),
            sci(2) if _key == 'theta' else percent(2), 'rad' if _key == 'theta' else '',
            kind=LONG)
add('long.climb.samples', 'full climb: instants compared', lambda: full_climb()['samples'],
    fixed(0), kind=LONG)
ELEMENTS_M = (500e3, 250e3, 100e3, 50e3, 25e3)
for _m in ELEMENTS_M:
    def _element_run(length=_m):
        default = scenario.SPECS['tether_max_element_m'].default
        return lumped_run(HA) if length == default else lumped_run(HA, tether_max_element_m=length)
    for _key, _label, _f, _fmt, _unit in (
            ('nodes', 'nodes at the end', lambda r: r.summary['lumped']['nodes_final'],
             fixed(0), ''),
            ('steps', 'steps', lambda r: r.log.steps, fixed(0), ''),
            ('nfev', 'right-hand-side evaluations', lambda r: r.summary['solver']['rhs_evals'],
             fixed(0), ''),
            ('largest', 'largest tension', lambda r: r.summary['lumped']
             ['largest_element_tension']['tension_N'], fixed(2), 'N'),
            ('final', 'final th2', lambda r: r.series['theta2_rad'][-1], sig(3), 'rad')):
        add(f'long.elements.{_m / 1e3:g}.{_key}', f'elements <= {_m / 1e3:g} km: {_label}',
            lambda f=_f, er=_element_run: f(er()), _fmt, _unit,
            kind=CHECKED if _m == 100e3 else LONG)

# the lumped model's own checks
add('lc.energy', 'drift of H / |H| (10 orbits, no damping)', lambda: lumped.chain_energy(0.0)
    ['drift'], sci(1), reference=1e-13, source='round-off', relation='max', noise=True)
add('lc.energy_swing', "the same / the swing's own energy", lambda: lumped.chain_energy(0.0)
    ['drift_of_swing'], sci(1), reference=1e-8, source='round-off', relation='max',
    noise=True)
add('lc.energy_nodes', 'nodes', lambda: lumped.chain_energy(0.0)['nodes'], fixed(0))
add('lc.damped_rise', 'damping ratio 0.2: largest rise of H between samples / |H|',
    lambda: lumped.chain_energy(0.2)['largest_rise'], sci(1), reference=1e-13,
    source='never rises', relation='max', noise=True)
add('lc.damped_fall', "damping ratio 0.2: fall of H over 2 orbits / the swing's energy",
    lambda: lumped.chain_energy(0.2)['fall_of_swing'], percent(0))
for _d in ('axial', 'transverse'):
    add(f'lc.{_d}_chain', f'{_d} mode: measured / chain frequency - 1',
        lambda d=_d: lumped.wave_mode(d)['chain'], sci(1), reference=0.0,
        source='analytic chain', relation='abs', tolerance=1e-9 if _d == 'axial' else 2e-5,
        diff_fmt=sci(1), noise=_d == 'axial')
    add(f'lc.{_d}_string', f'{_d} mode: measured / string frequency - 1',
        lambda d=_d: lumped.wave_mode(d)['string'], percent(2), reference=lambda: (
            math.sin(math.pi / (2 * lumped.WAVE_ELEMENTS)) * 2 * lumped.WAVE_ELEMENTS / math.pi
            - 1.0), source='2N sin(pi / 2N) / pi - 1',
        relation='abs', tolerance=2e-5, diff_fmt=sci(1))
for _mode in (0, 1):
    add(f'lc.oop{_mode}', f'out-of-plane mode {_mode + 1}: measured period',
        lambda m=_mode: lumped.out_of_plane_period(m)['measured'], fixed(0), 's',
        reference=lambda m=_mode: lumped.out_of_plane_period(m)['expected'],
        source='linearised', relation='rel', tolerance=1e-6 if _mode == 0 else 2e-5)
add('lc.in_plane', 'started in the plane, 150 km: largest |z|',
    lambda: lumped.in_plane_deployment()['largest_z'], fixed(0), 'm', reference=0.0,
    source='exactly', relation='equal')
add('lc.in_plane_splits', 'splits on the way', lambda: lumped.in_plane_deployment()['splits'],
    fixed(0))
add('lc.slack_never_pushes', 'hovering ascent: smallest element tension',
    lambda: lumped_block(HA)['smallest_element_tension_N'], fixed(0), 'N', reference=0.0,
    source='slack, never pushing', relation='equal')
add('lc.mass', 'tether mass to each node / (rho x arc) - 1, largest',
    lambda: lumped.tether_mass_error()['error'], sci(1), reference=1e-12, source='round-off',
    relation='max', noise=True)
add('lc.mass_changes', 'splits and merges seen', lambda: '{splits} and {merges}'.format(
    **lumped.tether_mass_error()), text)
add('lc.split_mass', 'split and merge: relative change of the mass',
    lambda: lumped.split_merge_conservation()['mass'], sci(1), reference=1e-14,
    source='round-off', relation='max', noise=True)
add('lc.split_momentum', 'split and merge: relative change of the momentum',
    lambda: lumped.split_merge_conservation()['momentum'], sci(1), reference=1e-12,
    source='round-off', relation='max', noise=True)

# == machine figures: wall times, measured by `make validation`, neither asserted nor compared ====
for _name in TIMED:
    add(f'wall.{_name}.core', f'{_name}: core wall of a fresh simulate',
        lambda n=_name: walls.fresh_simulate(n)['core'], fixed(2), 's', kind=MACHINE)
    add(f'wall.{_name}.inprocess', f'{_name}: core wall in-process, median of 3',
        lambda n=_name: walls.in_process(n), fixed(3), 's', kind=MACHINE)
    add(f'wall.{_name}.process', f'{_name}: simulate process wall',
        lambda n=_name: walls.fresh_simulate(n)['process'], fixed(1), 's', kind=MACHINE)
add('cost.lumped_wall', 'lumped hovering ascent, default tether: core wall',
    lambda: lumped_run(HA).summary['solver']['wall_s'], fixed(1), 's', kind=MACHINE)
for _m in ELEMENTS_M:
    add(f'long.elements.{_m / 1e3:g}.wall', f'elements <= {_m / 1e3:g} km: core wall',
        lambda length=_m: (lumped_run(HA) if length == 100e3 else lumped_run(
            HA, tether_max_element_m=length)).summary['solver']['wall_s'], fixed(1), 's',
        kind=LONG if _m != 100e3 else MACHINE)

# == issue 23: the implicit chain integrator (long runs: measured by `make validation`) ==========
for _name, _short in (('hovering-ascent', 'ha'), ('classical-ascent', 'ca')):
    for _q, _label, _fmt, _unit in (('angle', 'largest chord-angle difference', sci(1), 'rad'),
                                    ('tension', 'largest element tension, relative', sci(1), ''),
                                    ('slack', 'slack starts and ends', sci(1), 's'),
                                    ('snap', 'snap tensions, relative', sci(1), '')):
        add(f'agree.{_short}.{_q}', f'{_name}, implicit vs explicit: {_label}',
            lambda n=_name, q=_q: lumped.agreement(n)[q], _fmt, _unit,
            reference=lumped.AGREEMENT[_q], source='issue 23', relation='max', kind=LONG,
            diff_fmt=sci(1))
    for _i, _kind in enumerate(('explicit', 'implicit')):
        add(f'agree.{_short}.wall_{_kind}', f'{_name}: core wall, {_kind}',
            lambda n=_name, i=_i: lumped.agreement(n)['walls'][i], fixed(1), 's', kind=LONG)
_CONVERGENCE_FMT = {'nodes': fixed(0), 'anchor': fixed(4), 'largest': fixed(4), 'where': fixed(1),
                    'swing1': sig(4), 'swing2': sig(4), 'slack': fixed(0), 'slack_first': fixed(1),
                    'slack_last': fixed(1)}
for _m in lumped.CONVERGENCE_M:
    for _key, _label, _unit in lumped.CONVERGENCE_COLUMNS:
        add(f'conv.{_m / 1e3:g}.{_key}', f'elements <= {_m / 1e3:g} km, radau: {_label}',
            lambda m=_m, k=_key: lumped.convergence_row(m)[k], _CONVERGENCE_FMT[_key],
            '' if _unit == '0' else _unit, kind=LONG)
        if _m != lumped.CONVERGENCE_M[0]:
            add(f'conv.{_m / 1e3:g}.{_key}.diff', f'elements <= {_m / 1e3:g} km: {_label}, '
                'minus the row above', lambda m=_m, k=_key: lumped.convergence_difference(m, k),
                sci(2), '' if _unit == '0' else _unit, kind=LONG)
    add(f'conv.{_m / 1e3:g}.wall', f'elements <= {_m / 1e3:g} km, radau: core wall',
        lambda m=_m: lumped.convergence_row(m)['wall'], fixed(0), 's', kind=LONG)

# The lumped model's runs of the whole hovering ascent (in and out of the plane, and implicit at
# 100 km elements), of the classical ascent out of the plane and of the probe release: 10-25 s
# each. `make validation` measures and asserts their figures; `make test` leaves them out (its
# own runs of the lumped model are shortened).
LONG_LUMPED = ('lumped.hovering-ascent.', 'lumped.ha.', 'lumped.classical-ascent.out_of_plane',
               'lumped.pr.', 'long.elements.')
for _key, _figure in FIGURES.items():
    if _key.startswith(LONG_LUMPED) and _figure.kind == CHECKED:
        FIGURES[_key] = replace(_figure, kind=LONG)
