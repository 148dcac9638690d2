"""Static equilibrium on the primary line in the circular problem.

The tensions against the net pull beyond each segment are figures of docs/validation.md,
asserted by test_validation.
"""

import math

from phobos_elevator_ros.core.control.reel_law import ConstantLength
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.rigid.dynamics import Elevator, evaluate


def test_station_below_l1_is_pushed_not_pulled():
    """A single mass 1 km above the anchor, below L1 (3.56 km), needs a push: T < 0."""
    orbit = MarsPhobosOrbit(eccentricity=0.0)
    el = Elevator(orbit, 13e3, 10.0, 1e-9, ConstantLength(1e3), ConstantLength(1.0))
    _, _, t1, _, _ = evaluate(0.0, (0.0, 0.0, 0.0, 0.0, 0.0), el)
    assert t1 < 0.0
    assert math.isfinite(t1)
