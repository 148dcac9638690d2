"""Reel commands are checked over the whole law their points define.

Continuity with the reel's state, rate, acceleration and geometry between the points, not only at
them.
"""

import numpy as np
from phobos_elevator_ros.core.control.reel_command import (
    _BASIS,
    check_points,
    CommandError,
    hermite_ranges,
)
from phobos_elevator_ros.core.control.reel_law import SampledLengthLaw, ThreePhaseReel
from phobos_elevator_ros.core.scenario import from_parameters, load
import pytest

CLASSICAL = from_parameters({})


def test_the_three_phase_law_passes_period_after_period():
    law = ThreePhaseReel(10.0, 99990.0, 0.5, 25.0)
    for t_a in (0.0, 60.0, 199_920.0, 199_980.0):
        points = law.command_points(t_a, t_a + 60.0)
        check_points(points, law(t_a)[:2], CLASSICAL)


@pytest.mark.parametrize('points, current, reason', [
    # the cases: a jump of 1000 km with a declared rate 0
    ([(0.0, 10.0 + 1e6, 0.0, 0.0), (60.0, 10.0 + 1e6, 0.0, 0.0)], (10.0, 0.0), 'continue'),
    # a rate that does not continue (the acceleration may jump, the rate may not)
    ([(0.0, 10.0, 0.4, 0.0), (60.0, 34.0, 0.4, 0.0)], (10.0, 0.0), 'rate 0.4'),
    # 0 to 200 km in 600 s with rate 0 at both points: 625 m/s implied in between
    ([(0.0, 10.0, 0.0, 0.0), (600.0, 200e3, 0.0, 0.0)], (10.0, 0.0), 'max_reel_speed_mps'),
    # two points at one instant that double the length
    ([(0.0, 10.0, 0.0, 0.0), (0.0, 20.0, 0.0, 0.0), (60.0, 20.0, 0.0, 0.0)], (10.0, 0.0),
     'same instant'),
    # every point within limits, the acceleration between them beyond 1 m/s^2
    ([(0.0, 10.0, 0.0, 0.0), (10.0, 40.0, 0.0, 0.0)], (10.0, 0.0), 'max_reel_accel_mps2'),
    # a length that dips through zero between valid points
    ([(0.0, 10.0, -5.0, 0.0), (60.0, 10.0, 5.0, 0.0)], (10.0, -5.0), 'must stay in'),
])
def test_commands_that_break_the_law_between_points_are_refused(points, current, reason):
    with pytest.raises(CommandError, match=reason):
        check_points(points, current, CLASSICAL)


def test_a_hovering_tether_may_not_be_reeled_past_mars():
    s = load('hovering-ascent', {'max_reel_speed_mps': 1e4, 'max_reel_accel_mps2': 1e4})
    start = 1500e3
    points = [(0.0, start, 0.0, 0.0), (6000.0, 6500e3, 0.0, 0.0)]
    with pytest.raises(CommandError, match='Mars'):
        check_points(points, (start, 0.0), s)


def test_the_ranges_bound_the_law_the_integrator_sees():
    rng = np.random.default_rng(7)
    for _ in range(20):
        ts = np.sort(rng.uniform(0.0, 100.0, 5))
        vals = rng.normal(size=(5, 3)) * (10.0, 1.0, 0.1) + (50.0, 0.0, 0.0)
        law = SampledLengthLaw(tuple(ts), *(tuple(vals[:, j]) for j in range(3)))
        grid = np.concatenate([np.linspace(a, b, 2001) for a, b in zip(ts[:-1], ts[1:])])
        dense = np.array([law(t) for t in grid])
        lo_l, hi_l, lo_v, hi_v, lo_a, hi_a = hermite_ranges(ts, vals, _BASIS)
        for j, (lo, hi) in enumerate(((lo_l, hi_l), (lo_v, hi_v), (lo_a, hi_a))):
            scale = np.ptp(dense[:, j]) + 1e-12
            # dense sampling finds nothing beyond the ranges, and reaches them closely
            assert dense[:, j].min() >= lo - 1e-9 * scale
            assert dense[:, j].max() <= hi + 1e-9 * scale
            assert dense[:, j].min() == pytest.approx(lo, abs=1e-4 * scale)
            assert dense[:, j].max() == pytest.approx(hi, abs=1e-4 * scale)
