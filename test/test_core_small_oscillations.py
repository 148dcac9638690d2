"""Validation 3: small swings of the end segment have the frequency omega(l) of eq. (64)."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from phobos_elevator_ros.core import adiabatic
from phobos_elevator_ros.core.elevator_dynamics import Elevator, rhs
from phobos_elevator_ros.core.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.reel_law import ConstantLength

CIRCULAR = MarsPhobosOrbit(eccentricity=0.0)
STATION_HEIGHT = 10e3


def measured_frequency(l2: float) -> float:
    """Mean angular frequency of theta2's upward zero crossings over ten periods, m2 << m1."""
    el = Elevator(CIRCULAR, 13e3, 1e6, 1.0, ConstantLength(STATION_HEIGHT), ConstantLength(l2))
    b = CIRCULAR.nu * CIRCULAR.semi_major_axis - 13e3 - STATION_HEIGHT
    span = 10.5 * 2.0 * math.pi / adiabatic.omega(CIRCULAR, b, l2)
    sol = solve_ivp(rhs, (0.0, span), (0.0, 0.0, 1e-3, 0.0, 0.0), args=(el,), method='DOP853',
                    rtol=1e-11, atol=1e-14, dense_output=True)
    t = np.linspace(0.0, span, 20001)
    th = sol.sol(t)[2]
    up = np.where((th[:-1] < 0.0) & (th[1:] >= 0.0))[0]
    crossings = t[up] - th[up] * (t[up + 1] - t[up]) / (th[up + 1] - th[up])
    assert len(crossings) >= 9
    return 2.0 * math.pi / np.mean(np.diff(crossings))


@pytest.mark.parametrize('l2', [500.0, 2e3, 20e3, 200e3, 1.5e6])
def test_swing_frequency_matches_eq_64(l2):
    b = CIRCULAR.nu * CIRCULAR.semi_major_axis - 13e3 - STATION_HEIGHT
    assert measured_frequency(l2) == pytest.approx(adiabatic.omega(CIRCULAR, b, l2), rel=0.01)


def test_eq_64_as_printed_misses_the_short_tether_frequency():
    """Eq. (64) prints (b - nu p - l)^3 for Phobos's term; b - nu p - l < 0 flips its sign.
    At l = 2 km the printed form is off by about a quarter (docs/model.md)."""
    l2 = 2e3
    a, mu, nu = CIRCULAR.semi_major_axis, CIRCULAR.mu, CIRCULAR.nu
    b = nu * a - 13e3 - STATION_HEIGHT
    printed = (CIRCULAR.gm_mars * (b + mu * a) / (b + mu * a - l2) ** 3
               + CIRCULAR.gm_phobos * (b - nu * a) / (b - nu * a - l2) ** 3
               - b * CIRCULAR.mean_motion ** 2) / l2
    assert measured_frequency(l2) / math.sqrt(printed) < 0.8
