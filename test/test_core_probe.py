"""The probe's outcomes: free flight after release (paper section 6).

Its periapsis against two-body vis-viva is a figure of docs/validation.md, asserted by
test_validation.
"""

import math

import numpy as np
from phobos_elevator_ros.core.environment import constants
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.probe.propagator import (
    osculating_periapsis,
    ProbeOptions,
    propagate,
    rebase,
    rest_release_state,
    shortest_release_length,
)
import pytest

CIRCULAR = MarsPhobosOrbit(eccentricity=0.0)
R_A, L1 = 13e3, 10e3


def test_outcomes_follow_the_release_length():
    outcomes = {}
    for l2 in (500e3, 1400e3, 1600e3):
        z0 = rest_release_state(CIRCULAR, 0.0, R_A, L1 + l2)
        outcomes[l2] = propagate(CIRCULAR, z0, ProbeOptions()).outcome
    assert outcomes == {500e3: 'orbit', 1400e3: 'entry_interface', 1600e3: 'mars_impact'}


def test_shortest_release_lengths_bracket_the_outcomes():
    surface = shortest_release_length(CIRCULAR, R_A, L1, constants.MARS_EQUATORIAL_RADIUS,
                                      100e3, 3000e3)
    entry = shortest_release_length(CIRCULAR, R_A, L1, constants.MARS_EQUATORIAL_RADIUS
                                    + constants.ENTRY_INTERFACE_ALTITUDE, 100e3, 3000e3)
    assert 1300e3 < entry < surface < 1500e3
    for length, expected in ((surface - 2e3, 'entry_interface'), (surface + 2e3, 'mars_impact'),
                             (entry - 2e3, 'orbit'), (entry + 2e3, 'entry_interface')):
        z0 = rest_release_state(CIRCULAR, 0.0, R_A, L1 + length)
        assert propagate(CIRCULAR, z0, ProbeOptions()).outcome == expected


def test_inertial_trajectory_keeps_the_two_body_energy_far_from_phobos():
    z0 = rest_release_state(CIRCULAR, 0.0, R_A, L1 + 1000e3)
    flight = propagate(CIRCULAR, z0, ProbeOptions(max_time=20000.0))
    x, y, vx, vy = flight.inertial.T
    energy = 0.5 * (vx ** 2 + vy ** 2) - constants.GM_MARS / np.hypot(x, y)
    assert np.ptp(energy) / abs(energy.mean()) < 1e-5
    assert flight.outcome == 'orbit'
    # released at rest in the rotating frame: inertial speed n d, perpendicular to the radius
    assert math.hypot(vx[0], vy[0]) == pytest.approx(
        CIRCULAR.mean_motion * math.hypot(x[0], y[0]), rel=1e-9)


def test_rebase_keeps_the_state_relative_to_phobos():
    elliptic = MarsPhobosOrbit()
    z = np.array((1.0, 9.0e6, 1.0e4, 3.0, -2.0))
    moved = rebase(elliptic, CIRCULAR, z)
    r, rdot = elliptic.kinematics(1.0)[:2]
    assert moved[1] - CIRCULAR.nu * CIRCULAR.semi_major_axis == pytest.approx(
        z[1] - elliptic.nu * r)
    assert moved[3] == pytest.approx(z[3] - elliptic.nu * rdot)
    assert osculating_periapsis(CIRCULAR, moved) > 0.0
