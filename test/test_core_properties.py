"""Properties of the core over the whole parameter space (hypothesis).

Valid scenarios drawn across their ranges always end in a documented way: completed or
released with finite states and tensions, stopped by a documented event (slack, swing limit)
inside the run, or an IntegrationError with a message; never another exception, never a NaN.
Invalid ones are always refused by `from_parameters` with a one-line ConfigurationError naming
the parameter, and by the CLI with exit status 2, one stderr line and nothing written.
"""

import math
import os
from pathlib import Path
import subprocess
import sys
import tempfile

from hypothesis import assume, given, HealthCheck, settings, strategies as st
import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.errors import ConfigurationError, IntegrationError
from phobos_elevator_ros.core.rigid.libration import l1_height_above_anchor
from phobos_elevator_ros.core.rigid.simulation import build_elevator, COLUMNS
from phobos_elevator_ros.core.run import simulate
from phobos_elevator_ros.core.status import EventKind
import pytest

RATE_HZ = 1.0 / 600.0          # one sample (and one control period) every 10 min of sim time
# The cost of a run is its number of swing periods: duration / period, and the period of the
# lighter mass shrinks as sqrt(m_light / m_heavy) (and as sqrt(l) for very short segments).
# travel / speed <= MAX_MANOEUVRE_S / sqrt(m2 / m1), lengths >= MIN_LENGTH_M and short holds keep
# each example well under a second (m1 = 1 kg, m2 = 1000 kg for 2e5 s costs ~11 s).
MAX_MANOEUVRE_S = 1e5
MIN_LENGTH_M = 1.0
MAX_REEL_ACCEL = scenario.SPECS['max_reel_accel_mps2'].default   # ramps: pi V / (2 t_v) <= it
# the ramps fit the travel (t_v <= pi travel / 4V) and respect the acceleration limit
# (t_v >= pi V / 2a) only if travel >= 2 V^2 / a: draw travels a little above that
SHORTEST_TRAVEL_FACTOR = 2.0 / MAX_REEL_ACCEL * 1.01
ENDINGS = ('completed', 'released')
STOPS = ('slack_segment', 'swing_limit')
EVENT_KIND = {'slack_segment': EventKind.SLACK, 'swing_limit': EventKind.SWING_LIMIT}
TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']

DEFAULTS = scenario.from_parameters({})
L1_HEIGHT = l1_height_above_anchor(DEFAULTS.orbit, DEFAULTS.anchor_radius_m)


def reach(eccentricity: float) -> float:
    """l1 + l2 must stay below this (default orbit and radii), as `_check_geometry` has it."""
    periapsis = DEFAULTS.semi_major_axis_m * (1.0 - eccentricity)
    return periapsis - DEFAULTS.anchor_radius_m - DEFAULTS.mars_radius_m


def unit(low=0.0, high=1.0, **kw):
    return st.floats(low, high, allow_nan=False, allow_infinity=False, **kw)


@st.composite
def valid_parameters(draw) -> dict:
    """Return a dict for `from_parameters` that satisfies every single and cross-parameter rule."""
    configuration = draw(st.sampled_from(('classical', 'hovering')))
    speed = draw(unit(0.05, 5.0))
    m1, m2 = draw(unit(1.0, 1000.0)), draw(unit(1.0, 1000.0))
    tolerance = draw(st.sampled_from((1e-10, 1e-9, 1e-8)))
    values = {
        'scenario': 'drawn',
        'configuration': configuration,
        'm1_kg': m1,
        'm2_kg': m2,
        'rtol': tolerance,
        'atol': tolerance,
        'reel_speed_mps': speed,
        'theta1_rad': draw(unit(-0.3, 0.3)),
        'theta1_rate_radps': draw(unit(-1e-5, 1e-5)),
        'theta2_rate_radps': draw(unit(-1e-5, 1e-5)),
        'eccentricity': draw(unit(0.0, 0.05)),
        'initial_true_anomaly_rad': draw(unit(-math.pi, math.pi)),
        'start_time_s': draw(st.sampled_from((0.0, 0.0, 300.0, 1234.5))),
        'hold_time_s': draw(st.sampled_from((0.0, 0.0, 600.0, 1800.0))),
        'on_slack': draw(st.sampled_from(('stop', 'continue'))),
        'telemetry_rate_hz': RATE_HZ,
        'control_rate_hz': RATE_HZ,
    }
    longest_travel = speed * MAX_MANOEUVRE_S / math.sqrt(max(1.0, m2 / m1))
    up = draw(st.booleans())
    if configuration == 'classical':
        # theta2 = 0 is fine here (no adiabatic comparison in the classical configuration)
        values['theta2_rad'] = draw(unit(-0.3, 0.3))
        total = draw(unit(5e3, 5e5))
        start = draw(unit(MIN_LENGTH_M, total - MIN_LENGTH_M))
        room = min((total - MIN_LENGTH_M - start) if up else start - MIN_LENGTH_M,
                   longest_travel)
        assume(room > SHORTEST_TRAVEL_FACTOR * speed ** 2)
        travel = draw(unit(SHORTEST_TRAVEL_FACTOR * speed ** 2, room, exclude_max=True))
        target = start + travel if up else start - travel
        assume(MIN_LENGTH_M <= target <= total - MIN_LENGTH_M and target != start)
        values.update(total_length_m=total, reel_start_m=start, reel_target_m=target)
    else:
        # |theta2| >= 1e-3: theta2 = 0 makes the adiabatic constant C = 0 and the summary
        # divides by A(l) = 0 (see test_hovering_without_initial_swing_has_a_finite_summary)
        values['theta2_rad'] = draw(st.sampled_from((-1.0, 1.0))) * draw(unit(1e-3, 0.3))
        values['l1_m'] = draw(unit(5e3, 5e4))
        start = draw(unit(MIN_LENGTH_M, 1.5e6))
        room = longest_travel if up else min(start - MIN_LENGTH_M, longest_travel)
        assume(room > SHORTEST_TRAVEL_FACTOR * speed ** 2)
        travel = draw(unit(SHORTEST_TRAVEL_FACTOR * speed ** 2, room, exclude_max=True))
        target = start + travel if up else start - travel
        assume(target >= MIN_LENGTH_M and target != start)
        values.update(reel_start_m=start, reel_target_m=target)
        if up and draw(st.integers(0, 3)) == 0:       # a quarter of the ascents release a probe
            release = start + travel * draw(unit(0.01, 1.0))
            assume(start < release <= target)
            values.update(release_length_m=release,
                          probe_max_time_s=draw(unit(600.0, 2e4)),
                          probe_model=draw(st.sampled_from(('circular', 'elliptic'))),
                          probe_release_velocity=draw(st.sampled_from(('rotating_rest',
                                                                       'tether'))))
    travel = abs(values['reel_target_m'] - values['reel_start_m'])
    # strictly inside the bound: the bound itself trips a rounding mismatch, see
    # test_ramp_time_at_the_documented_bound_runs
    longest_ramp = math.pi * travel / (4.0 * speed) * 0.999
    shortest_ramp = math.pi * speed / (2.0 * MAX_REEL_ACCEL) * 1.001
    values['ramp_time_s'] = draw(unit(shortest_ramp, longest_ramp))
    return values


def numbers(tree, path='summary'):
    """(path, value) of every number in a nested summary (bools and None left out)."""
    if isinstance(tree, dict):
        for key, value in tree.items():
            yield from numbers(value, f'{path}.{key}')
    elif isinstance(tree, (list, tuple)):
        for i, value in enumerate(tree):
            yield from numbers(value, f'{path}[{i}]')
    elif isinstance(tree, (int, float)) and not isinstance(tree, bool):
        yield path, tree


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(valid_parameters())
def test_valid_scenarios_end_in_a_documented_way(values):
    sc = scenario.from_parameters(values)
    _, law = build_elevator(sc)
    t_end = law.t_end + sc.hold_time_s
    if sc.release_length_m > 0.0:
        t_end = law.time_at_length(sc.release_length_m)
    try:
        result = simulate(sc)
    except IntegrationError as exc:            # documented failure of the solver: a message
        assert str(exc).strip()
        return
    summary = result.summary
    term = summary['termination']
    assert term['reason'] in ENDINGS + STOPS
    assert set(result.series) == set(COLUMNS)
    for name, column in result.series.items():
        assert np.all(np.isfinite(column)), f'{name} has non-finite samples'
    t = result.series['t_s']
    assert t[0] == 0.0 and np.all(np.diff(t) > 0.0)
    for where, number in numbers(summary):
        assert math.isfinite(number), f'{where} = {number}'
    assert term['t_s'] == t[-1]
    if term['reason'] in ENDINGS:
        assert term['t_s'] == pytest.approx(t_end, rel=1e-12, abs=1e-9)
        if term['reason'] == 'completed':
            assert sc.release_length_m == 0.0
            reeled = term['l1_m'] if sc.configuration == 'classical' else term['l2_m']
            assert reeled == pytest.approx(sc.reel_target_m, rel=1e-12, abs=1e-9)
            assert summary['probe'] is None
        else:
            assert sc.release_length_m > 0.0
            assert summary['probe']['outcome']
    else:
        assert 0.0 <= term['t_s'] <= t_end      # 0: slack at once when the ramp's jerk starts
        kinds = [(e.kind, e.t) for e in result.log.events]
        assert (EVENT_KIND[term['reason']], term['t_s']) in kinds
        if term['reason'] == 'slack_segment':
            assert sc.on_slack == 'stop'
            assert summary['slack_events'] >= 1
        else:
            swing = max(abs(result.series['theta1_rad'][-1]),
                        abs(result.series['theta2_rad'][-1]))
            assert swing == pytest.approx(sc.max_swing_rad, rel=1e-6)
    for i in (1, 2):
        tension = summary[f'tension{i}_N']
        assert tension['min'] <= result.series[f'tension{i}_N'].min() + 1e-12
        assert tension['max'] >= result.series[f'tension{i}_N'].max() - 1e-12


# ---- defects these tests found (fixed): kept as regression tests ---------------------------

HOVERING = {'configuration': 'hovering', 'l1_m': 10e3, 'reel_start_m': 10.0,
            'reel_target_m': 20e3, 'ramp_time_s': 200.0, 'on_slack': 'continue',
            'telemetry_rate_hz': RATE_HZ, 'control_rate_hz': RATE_HZ}


@pytest.mark.parametrize('theta2', [0.0, 5e-324])
def test_hovering_without_initial_swing_has_a_finite_summary(theta2):
    result = simulate(scenario.from_parameters({**HOVERING, 'theta2_rad': theta2}))
    assert result.summary['termination']['reason'] == 'completed'
    bad = [(where, n) for where, n in numbers(result.summary) if not math.isfinite(n)]
    assert bad == []


def test_ramp_time_at_the_documented_bound_runs():
    travel, speed = 497097.8302675184, 4.297825843949016
    sc = scenario.from_parameters({'total_length_m': 6e5, 'reel_start_m': 10.0,
                                   'reel_target_m': 10.0 + travel, 'reel_speed_mps': speed,
                                   'ramp_time_s': math.pi * travel / (4.0 * speed),
                                   'telemetry_rate_hz': RATE_HZ, 'control_rate_hz': RATE_HZ})
    assert simulate(sc).summary['termination']['reason'] in ENDINGS + STOPS


# ---- invalid parameters --------------------------------------------------------------------

FLOAT_SPECS = [p for p in scenario.PARAMETERS if p.kind is float]
STRING_SPECS = [p for p in scenario.PARAMETERS if p.kind is str]
WRONG_TYPES = ['heavy', '', None, True, False, [1.0], {'a': 1.0}]


@st.composite
def out_of_range(draw, base):
    spec = draw(st.sampled_from([p for p in FLOAT_SPECS
                                 if math.isfinite(p.low) or math.isfinite(p.high)]))
    options = []
    if math.isfinite(spec.low):
        below = [spec.low - abs(spec.low) * 1e-3 - 1e-12, spec.low - 1.0, -1e12]
        options += below + ([spec.low] if spec.open_low else [])
    if math.isfinite(spec.high):
        options += [spec.high * (1.0 + 1e-9) + 1e-12, spec.high + 1.0, 1e300]
    value = draw(st.sampled_from(options))
    return {**base, spec.name: value}, spec.name


@st.composite
def single_field(draw, base):
    """One field made bad on its own: out of range, wrong type, NaN/inf, unknown, bad choice."""
    kind = draw(st.sampled_from(('range', 'type', 'nonfinite', 'unknown', 'choice')))
    if kind == 'range':
        return draw(out_of_range(base))
    if kind == 'type':
        spec = draw(st.sampled_from(FLOAT_SPECS))
        return {**base, spec.name: draw(st.sampled_from(WRONG_TYPES))}, spec.name
    if kind == 'nonfinite':
        spec = draw(st.sampled_from(FLOAT_SPECS))
        return {**base, spec.name: draw(st.sampled_from((math.nan, math.inf, -math.inf)))}, \
            spec.name
    if kind == 'unknown':
        name = draw(st.sampled_from(('colour', 'm3_kg', 'M1_kg', 'reel_speed', 'l2_m')))
        return {**base, name: 1.0}, name
    spec = draw(st.sampled_from(STRING_SPECS))
    if spec.choices:
        value = draw(st.sampled_from(('', 'orbital', spec.choices[0].upper(), 1.0, None)))
    else:
        value = draw(st.sampled_from((1.0, None, ['x'])))      # free text: only a bad type
    return {**base, spec.name: value}, spec.name


@st.composite
def cross_rule(draw, base):
    """Return a combination breaking a rule of `_check_geometry` and the parameter it must name."""
    sc = scenario.from_parameters(base)
    start, target = sc.reel_start_m, sc.reel_target_m
    if sc.configuration == 'classical':
        rule = draw(st.sampled_from(('start_past_L', 'target_past_L', 'below_L1', 'release',
                                     'equal', 'ramp', 'rates', 'too_fast', 'too_abrupt')))
        total = sc.total_length_m
        if rule == 'start_past_L':
            return {**base, 'reel_start_m': total * draw(unit(1.0, 2.0))}, 'reel_start_m'
        if rule == 'target_past_L':
            return {**base, 'reel_target_m': total * draw(unit(1.0, 2.0))}, 'reel_target_m'
        if rule == 'below_L1':
            short = L1_HEIGHT * draw(unit(0.01, 1.0))
            return {**base, 'total_length_m': short, 'reel_start_m': 0.1 * short,
                    'reel_target_m': 0.9 * short}, 'total_length_m'
        if rule == 'release':
            return {**base, 'release_length_m': 0.5 * (start + target)}, 'release_length_m'
    else:
        rule = draw(st.sampled_from(('station_below_L1', 'past_mars', 'release_outside',
                                     'equal', 'ramp', 'rates', 'too_fast', 'too_abrupt')))
        if rule == 'station_below_L1':
            return {**base, 'l1_m': L1_HEIGHT * draw(unit(1e-3, 1.0))}, 'l1_m'
        if rule == 'past_mars':
            far = (reach(sc.eccentricity) - sc.l1_m) * (1.0 + 1e-9)
            bad = {**base, 'reel_target_m': draw(unit(far, 6e6)),
                   'reel_start_m': min(start, target), 'release_length_m': 0.0}
            return bad, 'reel_target_m'
        if rule == 'release_outside':
            low, high = sorted((start, target))
            value = draw(st.one_of(unit(0.0, low, exclude_min=True),
                                   unit(high, 6e6, exclude_min=True)))
            return {**base, 'release_length_m': value}, 'release_length_m'
    if rule == 'too_fast':
        return {**base, 'max_reel_speed_mps': sc.reel_speed_mps * draw(unit(0.01, 0.999))}, \
            'reel_speed_mps'
    if rule == 'too_abrupt':
        accel = math.pi * sc.reel_speed_mps / (2.0 * sc.ramp_time_s)
        return {**base, 'max_reel_accel_mps2': accel * draw(unit(0.01, 0.999))}, 'ramp_time_s'
    if rule == 'equal':
        return {**base, 'reel_target_m': start, 'release_length_m': 0.0}, 'reel_target_m'
    if rule == 'ramp':
        longest = math.pi * abs(target - start) / (4.0 * sc.reel_speed_mps)
        ramp = longest * draw(unit(1.0 + 1e-6, 10.0))
        assume(ramp <= 1e8)
        return {**base, 'ramp_time_s': ramp}, 'ramp_time_s'
    factor = draw(st.sampled_from((1.5, 0.4, 2.0 / 3.0, 0.5 + 1e-3)))   # not 1/k
    return {**base, 'control_rate_hz': RATE_HZ * factor}, 'control_rate_hz'


@st.composite
def invalid_parameters(draw):
    base = draw(valid_parameters())
    if draw(st.booleans()):
        return draw(single_field(base))
    return draw(cross_rule(base))


def assert_refused(values, parameter):
    with pytest.raises(ConfigurationError) as info:
        scenario.from_parameters(values)
    error = info.value
    assert error.parameter == parameter
    assert parameter in scenario.SPECS or parameter in values     # unknown names: the name
    message = str(error)
    assert message.startswith(f'{parameter} = ')
    assert '\n' not in message and message.strip() == message
    assert error.allowed


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(invalid_parameters())
def test_invalid_parameters_are_refused_naming_the_parameter(case):
    values, parameter = case
    assert_refused(values, parameter)


def test_every_parameter_has_a_refused_value():
    """Each parameter: at least one bad value (type for text, range or NaN for numbers)."""
    for spec in scenario.PARAMETERS:
        bad = math.nan if spec.kind is float else 3.0
        assert_refused({spec.name: bad}, spec.name)


def test_huge_integer_is_refused_as_configuration_error():
    assert_refused({'m1_kg': 10 ** 400}, 'm1_kg')


def test_extreme_gm_ratio_is_refused_as_configuration_error():
    with pytest.raises(ConfigurationError):
        scenario.from_parameters({'gm_phobos_m3ps2': 1.0, 'gm_mars_m3ps2': 1e30})


def test_absurdly_slow_reel_is_refused_before_running():
    with pytest.raises(ConfigurationError) as info:
        sc = scenario.from_parameters({'reel_speed_mps': 1e-300, 'reel_target_m': 20.0,
                                       'ramp_time_s': 1.0})
        simulate(sc)
    assert info.value.parameter in scenario.SPECS      # reel_speed_mps, most likely


def test_hovering_start_past_mars_names_reel_start():
    assert_refused({'configuration': 'hovering', 'reel_start_m': 5.9e6, 'reel_target_m': 10.0},
                   'reel_start_m')


# ---- the same through the CLI (real processes: a handful only) -----------------------------

def as_yaml(value) -> str:
    """How a user would write the value after --set name= (read back as YAML by the CLI)."""
    if isinstance(value, float):
        if math.isnan(value):
            return '.nan'
        if math.isinf(value):
            return '.inf' if value > 0 else '-.inf'
        text = repr(value)
        return text if ('.' in text or 'e' in text) else text + '.0'
    return str(value)


@st.composite
def cli_case(draw):
    """One bad --set on top of classical-ascent: range, NaN/inf, wrong type or unknown name."""
    kind = draw(st.sampled_from(('range', 'nonfinite', 'type', 'unknown')))
    spec = draw(st.sampled_from([p for p in FLOAT_SPECS if math.isfinite(p.low)]))
    if kind == 'range':
        value = as_yaml(spec.low - 1.0 if not spec.open_low else spec.low)
    elif kind == 'nonfinite':
        value = draw(st.sampled_from(('.nan', '.inf', '-.inf')))
    elif kind == 'type':
        value = draw(st.sampled_from(('heavy', '[1, 2]', '{a: 1}', 'true', '')))
    else:
        return 'colour=red', 'colour'
    return f'{spec.name}={value}', spec.name


@settings(max_examples=5, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(cli_case())
def test_cli_refuses_a_drawn_bad_override(case):
    override, parameter = case
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / 'never'
        done = subprocess.run([*TOOL, 'simulate', 'classical-ascent', '--set', override,
                               '--out', str(out)], capture_output=True, text=True, timeout=120,
                              env={**os.environ, 'MPLBACKEND': 'Agg'}, cwd=tmp)
        assert done.returncode == 2, (override, done.stderr)
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1, done.stderr
        assert lines[0].startswith('phobos-elevator: error: ') and parameter in lines[0]
        assert 'Traceback' not in done.stderr and done.stdout == ''
        assert not out.exists() and not Path(str(out) + '.partial').exists()
        assert not (Path(tmp) / 'runs').exists()
