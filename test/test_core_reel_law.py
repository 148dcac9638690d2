"""Validation 5: the three-phase reel law (paper eqs. 37-39, 44-46)."""

import math

import numpy as np
from phobos_elevator_ros.core.control.reel_law import ComplementLength, ThreePhaseReel
from phobos_elevator_ros.core.errors import ConfigurationError
import pytest


@pytest.mark.parametrize('start, target, speed, ramp', [
    (10.0, 99990.0, 0.5, 25.0),       # classical ascent
    (99990.0, 10.0, 0.5, 25.0),       # classical descent
    (10.0, 1.5e6, 0.5, 200.0),        # hovering ascent
    (250e3, 10.0, 0.5, 200.0),        # hovering descent
])
def test_law_is_continuous_and_reaches_its_target_exactly(start, target, speed, ramp):
    law = ThreePhaseReel(start, target, speed, ramp, t0=100.0)
    v = math.copysign(speed, target - start)
    # end time from the travel: |D| / V + 2 t_v (1 - 2 / pi)
    assert law.t_end == pytest.approx(100.0 + abs(target - start) / speed
                                      + 2.0 * ramp * (1.0 - 2.0 / math.pi), rel=1e-14)
    assert law(law.t_end) == (target, 0.0, 0.0)
    assert law(law.t_end + 1e3) == (target, 0.0, 0.0)
    assert law(100.0) == (start, 0.0, 0.0)
    eps = 1e-7
    t0, t1, t2, tf = law.phase_boundaries
    for tb in (t0, t1, t2, tf):
        before, after = law(tb - eps), law(tb + eps)
        assert after[0] == pytest.approx(before[0], abs=1e-6)          # l continuous
        assert after[1] == pytest.approx(before[1], abs=1e-6)          # dl/dt continuous
    for tb in (t1, t2):                                                # d2l/dt2 at inner ones
        assert law(tb + eps)[2] == pytest.approx(law(tb - eps)[2], abs=1e-8)
    # the outer boundaries: acceleration steps to and from pi V / (2 t_v), as the paper writes
    assert law(t0 + eps)[2] == pytest.approx(math.pi * v / (2 * ramp), rel=1e-6)
    assert law(tf - eps)[2] == pytest.approx(-math.pi * v / (2 * ramp), rel=1e-6)
    # constant-speed phase, and the braking speed keeps the sign of V (eq. 39's minus is a slip)
    assert law(0.5 * (t1 + t2))[1] == v
    assert law(tf - 0.5 * ramp)[1] == pytest.approx(v * math.sin(math.pi / 4), rel=1e-12)


def test_derivatives_match_finite_differences_in_every_phase():
    law = ThreePhaseReel(10.0, 5000.0, 0.5, 200.0)
    h = 1e-3
    for t in np.linspace(1.0, law.t_end - 1.0, 57):
        l_m, l_0, l_p = law(t - h)[0], law(t), law(t + h)[0]
        assert (l_p - l_m) / (2 * h) == pytest.approx(l_0[1], abs=1e-8)
        rate_m, rate_p = law(t - h)[1], law(t + h)[1]
        assert (rate_p - rate_m) / (2 * h) == pytest.approx(l_0[2], abs=1e-8)


def test_law_refuses_a_travel_too_short_for_its_ramps():
    # 4 V t_v / pi = 4 * 0.5 * 200 / pi = 127.3 m > 100 m of travel
    with pytest.raises(ConfigurationError, match='ramp_time_s'):
        ThreePhaseReel(10.0, 110.0, 0.5, 200.0)
    ThreePhaseReel(10.0, 10.0 + 4 * 0.5 * 200.0 / math.pi, 0.5, 200.0)   # exactly fits


@pytest.mark.parametrize('field, args', [
    ('reel_speed_mps', (10.0, 100.0, 0.0, 1.0)),
    ('reel_speed_mps', (10.0, 100.0, math.nan, 1.0)),
    ('reel_start_m', (-1.0, 100.0, 0.5, 1.0)),
    ('ramp_time_s', (10.0, 100.0, 0.5, math.inf)),
])
def test_law_refuses_bad_values_naming_the_parameter(field, args):
    with pytest.raises(ConfigurationError, match=field):
        ThreePhaseReel(*args)


def test_time_at_length_inverts_the_law():
    law = ThreePhaseReel(250e3, 10.0, 0.5, 200.0)
    for length in (249_990.0, 125e3, 20.0):
        assert law(law.time_at_length(length))[0] == pytest.approx(length, abs=1e-6)


def test_complement_keeps_the_total_length():
    law = ThreePhaseReel(10.0, 99990.0, 0.5, 25.0)
    other = ComplementLength(100e3, law)
    for t in (0.0, 10.0, 5e4, law.t_end - 3.0):
        l1, v1, a1 = law(t)
        l2, v2, a2 = other(t)
        assert (l1 + l2, v1 + v2, a1 + a2) == pytest.approx((100e3, 0.0, 0.0))
