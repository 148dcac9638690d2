"""Slack and back (issue 12, item 5).

The paper's hovering ascent runs through the first minutes, where the rigid segment 2 would have to
push, with segment 2 slack and snapping taut; the paper's retrieval runs past the 13.85 km where
the rigid model stops, until the physics ends it.

The ascent is shortened to l2 = 20 km here (its start is what matters; the full 35 days run
in `make bench`); the retrieval runs in full.
"""

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.rigid.dynamics import tensions
from phobos_elevator_ros.core.rigid.integrator import ElevatorIntegrator
from phobos_elevator_ros.core.rigid.simulation import build_elevator, initial_state, solver_options
from phobos_elevator_ros.core.run import simulate


def _rigid_pushing_interval(s):
    """[first, last] instant of the first 600 s where the rigid T2 < 0 (0.1 s samples)."""
    el = build_elevator(s)[0]
    rigid = ElevatorIntegrator(el, 0.0, initial_state(s), solver_options(s))
    ts = np.arange(1, 6001) * 0.1
    rigid.advance(600.0, ts)
    t2 = np.array([tensions(t, y, el)[1] for t, y in zip(rigid.log.t, rigid.log.y)])
    pushing = np.array(rigid.log.t)[t2 < 0.0]
    return pushing[0], pushing[-1]


def test_hovering_ascent_goes_slack_at_the_start_and_snaps_taut():
    s = scenario.load('hovering-ascent', {'tether_model': 'lumped', 'reel_target_m': 20e3})
    result = simulate(s)
    lumped = result.summary['lumped']
    assert result.summary['termination']['reason'] == 'completed'
    assert lumped['smallest_element_tension_N'] == 0.0      # slack, never pushing
    first = lumped['slack_intervals'][0]
    assert first['segment'] == 2
    start, end = _rigid_pushing_interval(s)
    # slack where the rigid tether pushes, and longer: the end-mass lags and must catch up
    assert first['start_s'] <= start + 1.0
    assert first['end_s'] > end
    assert first['end_s'] < first['snap_t_s'] < first['end_s'] + 60.0
    rigid_t2 = np.interp(first['snap_t_s'], result.series['t_s'], result.series['tension2_N'])
    assert first['snap_tension_N'] > 0.0
    # the snap: far above the quasi-static tension of the moment (about 0.03 N)
    assert first['snap_tension_N'] > 10.0 * max(rigid_t2, 0.01)
    assert all(i['segment'] == 2 and i['end_s'] > i['start_s']
               for i in lumped['slack_intervals'])
    assert np.all(result.series['tension2_N'] >= 0.0)


def test_retrieval_runs_past_the_rigid_models_end_until_the_physics_ends_it():
    s = scenario.load('hovering-descent')
    rigid = simulate(s)
    assert rigid.summary['termination']['reason'] == 'slack_segment'
    rigid_end = rigid.summary['termination']
    lumped = simulate(s.with_values(tether_model='lumped'))
    end = lumped.summary['termination']
    ended = lumped.summary['lumped']['ended_by']
    assert end['reason'] in ('tether_break', 'phobos_impact')
    assert ended['reason'] == end['reason']
    assert end['t_s'] > rigid_end['t_s'] and end['l2_m'] < rigid_end['l2_m']
    first = lumped.summary['lumped']['slack_intervals'][0]
    assert first['segment'] == 2
    # segment 2 goes slack near where the rigid one does
    assert abs(first['start_s'] - rigid_end['t_s']) < 0.01 * rigid_end['t_s']
