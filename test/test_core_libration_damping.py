"""The feedback reel law libration_damping (issue 13) in the core: its targets, its limits."""

import math

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.control.controlled_run import final_amplitude, swing_window
from phobos_elevator_ros.core.control.libration_damping import (
    LibrationDamping,
    Measurement,
    net_pull,
    station_position,
)
from phobos_elevator_ros.core.control.reel_law import SampledLengthLaw
from phobos_elevator_ros.core.errors import ConfigurationError
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.rigid.dynamics import tensions
from phobos_elevator_ros.core.run import build_plant, simulate
import pytest

DAY = 86400.0
SWING_BOUND, END_AMPLITUDE = 0.15, 0.05      # retrieval targets, rad


def run(name, **overrides):
    return simulate(scenario.load(name, overrides))


def reel_rates(result):
    """(l', l'') of the reeled segment at the samples.

    l'' is constant over each control period (one sample per period in these scenarios), so the
    difference quotient is exact.
    """
    s = result.scenario
    key = 'l1_rate_mps' if s.configuration == 'classical' else 'l2_rate_mps'
    t, v = result.series['t_s'], result.series[key]
    return v, np.diff(v) / np.diff(t)


def assert_within_reel_limits(result):
    s = result.scenario
    v, a = reel_rates(result)
    assert np.abs(v).max() <= s.max_reel_speed_mps
    accel = min(s.max_reel_accel_mps2, math.pi * s.reel_speed_mps / (2 * s.ramp_time_s))
    assert np.abs(a).max() <= accel * (1 + 1e-6)


def assert_retrieval_targets(result):
    su = result.summary
    control = su['reel_control']
    assert su['termination']['reason'] == 'completed'
    assert su['l2_m']['final'] == result.scenario.reel_target_m
    assert control['arrival_s'] <= 3 * DAY
    assert control['max_abs_theta_rad'] <= SWING_BOUND
    assert control['final_amplitude_rad'] < END_AMPLITUDE
    assert su['slack_events'] == 0 and result.log.tension_min[1] > 0.0


def test_controlled_retrieval_meets_the_targets_where_constant_speed_goes_slack():
    controlled = run('hovering-retrieval-controlled')
    assert_retrieval_targets(controlled)
    assert_within_reel_limits(controlled)
    # the paper's constant-speed retrieval from the same start: slack long before l0
    paper = run('hovering-descent')
    assert paper.summary['termination']['reason'] == 'slack_segment'
    assert paper.summary['l2_m']['final'] > 1e4


def test_without_damping_the_same_nominal_retrieval_winds_up():
    """Kappa = 0 keeps the nominal speed profile: the swing grows until the run stops."""
    undamped = run('hovering-retrieval-controlled', damping_gain=0.0)
    assert undamped.summary['termination']['reason'] in ('swing_limit', 'slack_segment')


@pytest.mark.parametrize('overrides', [
    {'m2_kg': 50.0}, {'m1_kg': 30.0}, {'m1_kg': 1000.0}, {'l1_m': 5000.0},
    {'l1_m': 30000.0}, {'reel_start_m': 100e3}, {'reel_start_m': 400e3},
    {'initial_true_anomaly_rad': 2.0}],
    ids=lambda o: ','.join(f'{k}={v:g}' for k, v in o.items()))
def test_the_same_gains_work_for_other_masses_stations_and_start_lengths(overrides):
    assert_retrieval_targets(run('hovering-retrieval-controlled', **overrides))


def test_taut_deployment_reaches_1500_km_without_slack_and_little_swing():
    taut = run('hovering-ascent-taut')
    su = taut.summary
    assert su['termination']['reason'] == 'completed' and su['l2_m']['final'] == 1.5e6
    assert su['slack_events'] == 0 and taut.log.tension_min[1] > 0.0
    assert su['reel_control']['final_amplitude_rad'] < 0.02
    assert_within_reel_limits(taut)
    # the paper's ramp, from the same start, pushes on segment 2
    assert run('hovering-ascent').summary['slack_events'] >= 1


def test_the_final_swing_of_the_taut_deployment_is_forced_by_the_eccentricity():
    elliptic = run('hovering-ascent-taut').summary['reel_control']['final_amplitude_rad']
    circular = run('hovering-ascent-taut', eccentricity=0.0)
    assert circular.summary['reel_control']['final_amplitude_rad'] < 0.05 * elliptic


def test_shaped_climber_arrives_with_a_third_of_the_swing_at_most_10_percent_later():
    three_phase = run('classical-ascent')
    shaped = run('classical-ascent-shaped')
    assert shaped.summary['termination']['reason'] == 'completed'
    residual = final_amplitude(three_phase.series['t_s'], three_phase.series['theta1_rad'],
                               three_phase.log.extrema[0], swing_window(three_phase.scenario))
    assert residual > 0.05          # the initial 0.1 rad swing survives the three-phase law
    assert shaped.summary['reel_control']['final_amplitude_rad'] <= residual / 3
    assert shaped.summary['reel_control']['arrival_s'] <= 1.1 * three_phase.summary['t_end_s']
    assert shaped.log.tension_min[0] > 0.0 and shaped.log.tension_min[1] > 0.0
    assert_within_reel_limits(shaped)


def _state(**values):
    base = {'theta1': 0.0, 'theta2': 0.0, 'theta1_rate': 0.0, 'theta2_rate': 0.0,
            'l1': 1e4, 'l1_rate': 0.0, 'l2': 1e4, 'l2_rate': 0.0, 'tension1': 1.0, 'tension2': 1.0}
    return Measurement(**{**base, **values})


def test_commands_stay_within_the_reel_limits_whatever_the_swing():
    s = scenario.load('hovering-retrieval-controlled')
    for rate in (-1.0, -1e-3, 0.0, 1e-3, 1.0):
        law = LibrationDamping(s)
        points = law.command(0, _state(l2=2e5, theta2_rate=rate, l2_rate=-4.0))
        assert all(abs(v) <= s.max_reel_speed_mps and abs(a) <= s.max_reel_accel_mps2
                   for _, _, v, a in points)
        assert SampledLengthLaw(*zip(*points))(points[-1][0])[:2] == points[-1][1:3]


def test_outward_acceleration_is_sized_from_the_net_pull():
    """From rest at l0 = 10 m the deployment accelerates at pull_fraction of the net pull.

    That is 2.25 mm/s^2 there, where the paper's ramp asks 3.93 mm/s^2.
    """
    s = scenario.load('hovering-ascent-taut', {'telemetry_rate_hz': 1 / 60,
                                               'control_rate_hz': 1 / 60})
    pull = net_pull(s.orbit, station_position(s), s.reel_start_m)
    assert 2.2e-3 < pull < 2.3e-3 < math.pi * s.reel_speed_mps / (2 * s.ramp_time_s)
    points = LibrationDamping(s).command(0, _state(l2=s.reel_start_m))
    assert points[0][3] == pytest.approx(s.pull_fraction * pull, rel=1e-12)


def test_net_pull_is_the_static_tension_per_unit_mass():
    """At rest on the primary line in the circular problem, T2 = m2 net_pull(l2)."""
    s = scenario.load('hovering-ascent', {'eccentricity': 0.0, 'theta1_rad': 0.0,
                                          'theta2_rad': 0.0})
    el = simulation.build_elevator(s)[0]
    for l2 in (10.0, 1e4, 1e6):
        el2 = simulation.with_reel(el, s, SampledLengthLaw((0.0,), (l2,), (0.0,), (0.0,)))
        t2 = tensions(0.0, simulation.initial_state(s), el2)[1]
        assert t2 == pytest.approx(s.m2_kg * net_pull(s.orbit, station_position(s), l2),
                                   rel=1e-9)


def test_measurement_is_what_the_joint_state_carries():
    s = scenario.load('hovering-retrieval-controlled')
    m = build_plant(s).measurement()       # the reeled length held at its start
    again = Measurement.from_joints((m.theta1, m.theta2, m.l1, m.l2),
                                    (m.theta1_rate, m.theta2_rate, m.l1_rate, m.l2_rate),
                                    (0.0, 0.0, m.tension1, m.tension2))
    assert again == m and m.l2 == s.reel_start_m and m.tension2 > 0.0


def test_three_phase_stays_the_default():
    assert scenario.load('hovering-descent').reel_law == 'three_phase'
    assert 'reel_control' not in run('classical-ascent', reel_target_m=3000.0).summary


@pytest.mark.parametrize('name, value, words', [
    ('reel_law', 'bang_bang', 'must be one of three_phase, libration_damping'),
    ('damping_gain', -1.0, 'allowed range [0, 1000]'),
    ('pull_fraction', 1.5, 'allowed range (0, 1]'),
    ('lean_angle_rad', 0.0, 'allowed range (0, 1.5]'),
])
def test_bad_gains_are_refused_naming_the_parameter(name, value, words):
    with pytest.raises(ConfigurationError) as err:
        scenario.load('hovering-retrieval-controlled', {name: value})
    assert str(err.value).startswith(f'{name} = ') and words in str(err.value)


def test_a_release_needs_the_three_phase_law():
    with pytest.raises(ConfigurationError, match='^release_length_m = .*three_phase'):
        scenario.load('hovering-ascent-taut', {'release_length_m': 1e6})
