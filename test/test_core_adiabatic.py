"""Validation 4: the adiabatic invariant A^2 l^2 omega (eq. 70) under section 5.2's assumptions:
circular orbit, m2 / m1 small, station at rest on the primary line, small swing, slow reel."""

import numpy as np
import pytest

from phobos_elevator_ros.core import adiabatic
from phobos_elevator_ros.core.elevator_dynamics import Elevator
from phobos_elevator_ros.core.integrator import ElevatorIntegrator, SolverOptions
from phobos_elevator_ros.core.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.reel_law import ConstantLength, ThreePhaseReel

CIRCULAR = MarsPhobosOrbit(eccentricity=0.0)


@pytest.mark.parametrize('start, target, tolerance', [
    (20e3, 300e3, 0.03),    # deployment: the swing shrinks as l grows
    (300e3, 20e3, 0.05),    # retrieval: it grows; less adiabatic as l shortens
])
def test_adiabatic_product_stays_constant_while_reeling(start, target, tolerance):
    law = ThreePhaseReel(start, target, 0.5, 200.0)
    el = Elevator(CIRCULAR, 13e3, 1e4, 1.0, ConstantLength(10e3), law)
    integrator = ElevatorIntegrator(el, 0.0, (0.0, 0.0, 0.05, 0.0, 0.0), SolverOptions())
    assert integrator.advance(law.t_end)
    t, length, amp = adiabatic.envelope(integrator.log.extrema[1])
    b = CIRCULAR.nu * CIRCULAR.semi_major_axis - 13e3 - 10e3
    product = amp ** 2 * length ** 2 * np.array([adiabatic.omega(CIRCULAR, b, x) for x in length])
    _, t1, t2, _ = law.phase_boundaries
    steady = (t > t1 + 2e4) & (t < t2 - 2e4)       # the constant-speed phase
    assert steady.sum() > 50
    j = product[steady]
    assert (j.max() - j.min()) / j.mean() < tolerance
    # while the amplitude itself changes several-fold
    a = amp[steady]
    assert max(a[0] / a[-1], a[-1] / a[0]) > 3.0
