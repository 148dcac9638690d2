"""Feedback reel control with the lumped tether (issue 12: every scenario runs with either model).

The law libration_damping reads the chords and the top elements of the chain and moves its
unstretched length, period by period, as it does the rigid model's.

A stiff, light chain (EA = 1e5 N, strains of 1e-5 and less) retrieves as the rigid model does,
from 250 km to the 10 m of the end and its hour of hold. The default
Zylon tether retrieves too, without wind-up, but the law's first minutes (it hauls in at up to
0.039 m/s^2, then pays out as the swing asks, against a net pull on the end-mass of
0.045 m/s^2 at 250 km) ring the elastic tether's axial modes (a few minutes long), which the
rigid model, taut by construction, does not have: both segments go slack and snap in the
first hours.
"""

from lumped_helpers import stiff_light
import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.run import simulate

DAY = 86400.0


def test_stiff_light_controlled_retrieval_is_the_rigid_one():
    s = stiff_light('hovering-retrieval-controlled', tether_axial_stiffness_N=1e5)
    lumped = simulate(s)
    rigid = simulate(s.with_values(tether_model='rigid'))
    a, b = lumped.series, rigid.series
    assert np.array_equal(a['t_s'], b['t_s'])
    assert np.abs(a['theta1_rad'] - b['theta1_rad']).max() < 1e-3
    assert np.abs(a['theta2_rad'] - b['theta2_rad']).max() < 1e-3
    for key in ('tension1_N', 'tension2_N'):
        assert np.abs(a[key] / b[key] - 1.0).max() < 0.01
    # the law saw the same states, so it commanded the same reel (to decimetres of 250 km)
    assert np.abs(a['l2_m'] - b['l2_m']).max() < 0.5
    lc, rc = lumped.summary['reel_control'], rigid.summary['reel_control']
    assert lc['control_periods'] == rc['control_periods']
    assert abs(lc['arrival_s'] - rc['arrival_s']) < 1.0
    assert lumped.summary['termination']['reason'] == 'completed'
    assert np.ptp(b['theta2_rad']) > 0.15 and np.ptp(b['l2_m']) > 2e5


def test_default_tether_controlled_retrieval_arrives_without_wind_up_after_slack_minutes():
    s = scenario.load('hovering-retrieval-controlled', {'tether_model': 'lumped'})
    result = simulate(s)
    su, lumped = result.summary, result.summary['lumped']
    control = su['reel_control']
    assert su['termination']['reason'] == 'completed'
    assert su['l2_m']['final'] == s.reel_target_m
    assert control['arrival_s'] <= 3 * DAY
    assert control['max_abs_theta_rad'] <= 0.15       # the rigid retrieval's targets
    assert control['final_amplitude_rad'] < 0.05
    assert lumped['smallest_element_tension_N'] == 0.0    # slack, never pushing
    assert lumped['largest_element_tension']['tension_N'] < s.tether_breaking_load_N
    slack = lumped['slack_intervals']
    assert {i['segment'] for i in slack} == {1, 2}
    assert max(i['end_s'] for i in slack) < 4 * 3600.0     # then taut to the end
    t = result.series['t_s']
    assert result.series['tension2_N'][t > 4 * 3600.0].min() > 0.0
