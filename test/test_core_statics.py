"""Validation 8: static equilibrium on the primary line in the circular problem."""

import math

import pytest

from phobos_elevator_ros.core import constants
from phobos_elevator_ros.core.elevator_dynamics import Elevator, evaluate
from phobos_elevator_ros.core.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.reel_law import ConstantLength


@pytest.mark.parametrize('l1, l2, m1, m2', [(50e3, 50e3, 10.0, 100.0),
                                             (10e3, 1.5e6, 100.0, 10.0),
                                             (100.0, 99_900.0, 10.0, 100.0)])
def test_tensions_equal_the_net_pull_beyond_each_segment(l1, l2, m1, m2):
    orbit = MarsPhobosOrbit(eccentricity=0.0)
    el = Elevator(orbit, 13e3, m1, m2, ConstantLength(l1), ConstantLength(l2))
    th1dd, th2dd, t1, t2, _ = evaluate(0.0, (0.0, 0.0, 0.0, 0.0, 0.0), el)
    # by hand: distances along the primary line, n^2 = GM / a^3 with GM = GM_Mars + GM_Phobos
    a = constants.PHOBOS_SEMI_MAJOR_AXIS
    gm = constants.GM_MARS + constants.GM_PHOBOS
    n2 = gm / a ** 3
    mu = constants.GM_PHOBOS / gm
    mars_x, phobos_x = -mu * a, (1.0 - mu) * a

    def pull_towards_mars(x):
        """Gravity of Mars minus gravity of Phobos minus centrifugal, per kg, towards Mars."""
        return (constants.GM_MARS / (x - mars_x) ** 2 - constants.GM_PHOBOS / (phobos_x - x) ** 2
                - n2 * x)

    x1 = phobos_x - 13e3 - l1
    x2 = x1 - l2
    expected_t2 = m2 * pull_towards_mars(x2)
    expected_t1 = expected_t2 + m1 * pull_towards_mars(x1)
    assert t2 == pytest.approx(expected_t2, rel=1e-9)
    assert t1 == pytest.approx(expected_t1, rel=1e-9)
    assert abs(th1dd) < 1e-15 and abs(th2dd) < 1e-15
    assert t2 > 0.0 and t1 > 0.0


def test_station_below_l1_is_pushed_not_pulled():
    """A single mass 1 km above the anchor, below L1 (3.56 km), needs a push: T < 0."""
    orbit = MarsPhobosOrbit(eccentricity=0.0)
    el = Elevator(orbit, 13e3, 10.0, 1e-9, ConstantLength(1e3), ConstantLength(1.0))
    _, _, t1, _, _ = evaluate(0.0, (0.0, 0.0, 0.0, 0.0, 0.0), el)
    assert t1 < 0.0
    assert math.isfinite(t1)
