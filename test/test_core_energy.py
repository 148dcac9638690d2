"""Validation 1: the Jacobi-type energy integral in the circular problem, and its balance with
the reel's work when the lengths move."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from phobos_elevator_ros.core.elevator_dynamics import Elevator, rhs, tensions
from phobos_elevator_ros.core.energy import jacobi_energy
from phobos_elevator_ros.core.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.reel_law import ComplementLength, ConstantLength, ThreePhaseReel

CIRCULAR = MarsPhobosOrbit(eccentricity=0.0)


def test_jacobi_integral_is_conserved_over_ten_orbits():
    el = Elevator(CIRCULAR, 13e3, 10.0, 100.0, ConstantLength(30e3), ConstantLength(70e3))
    y0 = np.array((0.0, 0.1, -0.1, 0.0, 0.0))
    span = 10.0 * CIRCULAR.period
    sol = solve_ivp(rhs, (0.0, span), y0, args=(el,), method='DOP853', rtol=1e-12,
                    atol=1e-14, dense_output=True)
    assert sol.success
    h0 = jacobi_energy(el, 0.0, y0)
    # the swing's own energy: H above that of the same lengths at rest on the primary line
    swing = h0 - jacobi_energy(el, 0.0, (0.0, 0.0, 0.0, 0.0, 0.0))
    assert swing > 0.0
    drift = max(abs(jacobi_energy(el, t, sol.sol(t)) - h0)
                for t in np.linspace(0.0, span, 400))
    assert drift / abs(h0) < 1e-8          # the requirement, relative to |H|
    assert drift / swing < 1e-6            # and far below the swing's own energy
    # the angles really moved: this is not a trivial rest state
    assert np.ptp(sol.y[1]) > 0.1


@pytest.mark.parametrize('configuration', ['classical', 'hovering'])
def test_energy_changes_by_the_work_of_the_reel(configuration):
    """dH/dt = -T1 l1' - T2 l2': the segments' tensions work against the reeling."""
    if configuration == 'classical':
        law = ThreePhaseReel(2e3, 40e3, 1.0, 300.0)
        el = Elevator(CIRCULAR, 13e3, 10.0, 100.0, law, ComplementLength(100e3, law))
    else:
        law = ThreePhaseReel(5e3, 60e3, 1.0, 2000.0)
        el = Elevator(CIRCULAR, 13e3, 100.0, 10.0, ConstantLength(10e3), law)

    def augmented(t, z):
        t1, t2 = tensions(t, z[:5], el)
        power = t1 * el.law1(t)[1] + t2 * el.law2(t)[1]
        return np.append(rhs(t, z[:5], el), -power)

    y0 = np.array((0.0, 0.1, -0.1, 0.0, 0.0))
    h0 = jacobi_energy(el, 0.0, y0)
    t_end = law.t_end + 5000.0
    sol = solve_ivp(augmented, (0.0, t_end), np.append(y0, 0.0), method='DOP853',
                    rtol=1e-12, atol=1e-14, dense_output=True)
    assert sol.success
    worst = 0.0
    for t in np.linspace(0.0, t_end, 200):
        z = sol.sol(t)
        worst = max(worst, abs(jacobi_energy(el, t, z[:5]) - h0 - z[5]))
    work = abs(sol.y[5, -1])
    assert work > 1e3                      # the reel did real work (joules)
    assert worst < 1e-6 * work
