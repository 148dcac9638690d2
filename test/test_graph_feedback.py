"""The feedback reel law through the ROS graph in lockstep (issue 13).

The climber controller runs the core's law on the joint states it receives, and the bag matches the
core's run; an external feedback controller (examples/feedback_controller.py) drives a
--no-controller graph.

Tolerance between graph and core: both run the same law on the same measured samples and the
same integrator period by period, so angles, lengths and tensions agree to 1e-9 (relative for
the tensions); they are in fact bit-identical today. The bag's summary finds the arrival at the
first sample at the target (within one control period of the core's instant) and the final
swing from the samples only.
"""

from graph_helpers import example_process, launch
import numpy as np
from phobos_elevator_ros.bag.reader import read_messages
from phobos_elevator_ros.bag.summary import bag_summary, read_run
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.run import simulate
import pytest

DAY = 86400.0
GRAPH_TOLERANCE = 1e-9
SWING_WINDOW_S = 18000.0     # a swing period of the 100 km classical tether, 2 pi / (3^0.5 n)


def _recorded(tmp_path, name, *args):
    bag = tmp_path / 'bag'
    done = launch(bag, name, *args)
    assert done.returncode == 0, done.stdout + done.stderr
    return read_run(bag)


def _hold_amplitude(series, hold_s, key='theta2_rad'):
    """Half the peak-to-peak swing over the hold at the end of the run, from the samples."""
    last = series[key][series['t_s'] >= series['t_s'][-1] - hold_s]
    return 0.5 * (last.max() - last.min())


def _assert_matches_core(run):
    g = run['series']
    core = simulate(run['scenario'], sample_times=g['t_s'][1:])
    c = core.series
    assert np.array_equal(c['t_s'], g['t_s'])
    for key in ('theta1_rad', 'theta2_rad', 'l1_m', 'l2_m'):
        assert np.abs(c[key] - g[key]).max() <= GRAPH_TOLERANCE * max(1.0, np.abs(c[key]).max())
    for key in ('tension1_N', 'tension2_N'):
        assert np.abs(c[key] - g[key]).max() <= GRAPH_TOLERANCE * np.abs(c[key]).max()
    term = run['termination']
    assert float(term['tension2_min_N']) == pytest.approx(core.log.tension_min[1],
                                                          rel=GRAPH_TOLERANCE)
    return core


def test_controlled_retrieval_in_lockstep_meets_the_targets_as_the_core_does(tmp_path):
    run = _recorded(tmp_path, 'hovering-retrieval-controlled')
    s, g, term = run['scenario'], run['series'], run['termination']
    assert term['reason'] == 'completed'
    assert g['l2_m'][-1] == s.reel_target_m
    assert g['t_s'][-1] <= 3 * DAY + s.hold_time_s
    assert np.abs(g['theta2_rad']).max() <= 0.15
    assert _hold_amplitude(g, s.hold_time_s) < 0.05
    assert int(term['slack_events']) == 0 and float(term['tension2_min_N']) > 0.0
    commands = [m for _, _, _, _, m in read_messages(tmp_path / 'bag',
                                                     ['/elevator/reel_command'])]
    assert max(abs(p.velocities[0]) for c in commands for p in c.points) <= \
        s.max_reel_speed_mps
    assert max(abs(p.accelerations[0]) for c in commands for p in c.points) <= \
        s.max_reel_accel_mps2
    core = _assert_matches_core(run)
    # the bag's summary: arrival within a control period of the core's, the final swing from
    # the samples alone (the core adds the integrator's extrema: at most 1e-3 rad more)
    graph, core = bag_summary(tmp_path / 'bag')['reel_control'], core.summary['reel_control']
    assert 0.0 <= graph['arrival_s'] - core['arrival_s'] <= s.control_period_ns / 1e9
    assert core['final_amplitude_rad'] - 1e-3 <= graph['final_amplitude_rad'] <= \
        core['final_amplitude_rad']
    assert graph['control_periods'] == core['control_periods'] == len(commands)


def test_taut_deployment_in_lockstep_never_goes_slack(tmp_path):
    run = _recorded(tmp_path, 'hovering-ascent-taut')
    s, g, term = run['scenario'], run['series'], run['termination']
    assert term['reason'] == 'completed' and g['l2_m'][-1] == s.reel_target_m
    assert int(term['slack_events']) == 0 and float(term['tension2_min_N']) > 0.0
    assert _hold_amplitude(g, s.hold_time_s) < 0.02
    _assert_matches_core(run)


def test_shaped_climber_in_lockstep_arrives_with_little_swing(tmp_path):
    run = _recorded(tmp_path, 'classical-ascent-shaped')
    g, term = run['series'], run['termination']
    assert term['reason'] == 'completed' and g['l1_m'][-1] == run['scenario'].reel_target_m
    three_phase = simulate(scenario.load('classical-ascent'))
    arrival_swing = _hold_amplitude(g, SWING_WINDOW_S, 'theta1_rad')
    before = _hold_amplitude(three_phase.series, SWING_WINDOW_S, 'theta1_rad')
    assert arrival_swing <= before / 3
    assert g['t_s'][-1] <= 1.1 * three_phase.summary['t_end_s']
    assert float(term['tension1_min_N']) > 0.0 and float(term['tension2_min_N']) > 0.0
    _assert_matches_core(run)


def test_external_feedback_controller_retrieves_without_wind_up(tmp_path):
    bag = tmp_path / 'bag'
    sets = ['--set', 'reel_speed_mps=1.5', '--set', 'reel_rate_per_s=1e-4',
            '--set', 'damping_gain=1.0']
    with example_process(tmp_path / 'controller.log', 'feedback_controller.py',
                         '--scenario', 'hovering-retrieval-controlled', *sets) as controller:
        done = launch(bag, 'hovering-retrieval-controlled', '--no-controller', *sets)
        controller_rc = controller.wait(timeout=30)    # it exits on /elevator/termination
    assert done.returncode == 0, done.stdout + done.stderr
    assert controller_rc == 0, (tmp_path / 'controller.log').read_text()
    run = read_run(bag)
    s, g, term = run['scenario'], run['series'], run['termination']
    assert term['reason'] == 'completed' and g['l2_m'][-1] == s.reel_target_m
    assert g['t_s'][-1] <= 3 * DAY + s.hold_time_s
    assert np.abs(g['theta2_rad']).max() <= 0.15
    assert _hold_amplitude(g, s.hold_time_s) < 0.05
    assert int(term['slack_events']) == 0 and float(term['tension2_min_N']) > 0.0
    commands = [m for _, _, _, _, m in read_messages(bag, ['/elevator/reel_command'])]
    assert {c.header.frame_id for c in commands} == {'feedback_controller'}
