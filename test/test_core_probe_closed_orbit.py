"""With Mars's air on, a flight on a closed orbit above it ends at its first periapsis.

`probe.propagator.closed_above_the_air`: the passage `CLOSED_ORBIT_MARGIN` above the entry
interface, the apoapsis ten Hill radii inside Phobos's periapsis. Flown on to the time limit
with the rule off, such a flight must indeed never come down to the air.
"""

from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.environment import constants
from phobos_elevator_ros.core.probe import propagator as probe_propagator
from phobos_elevator_ros.core.probe.propagator import propagate, rest_release_state
from phobos_elevator_ros.core.rigid import simulation
import pytest

LANDING = scenario.load('probe-landing')          # air, J2, rotating Mars
ORBIT = simulation.probe_orbit(LANDING)
OPTIONS = simulation.probe_options(LANDING)
TOP = OPTIONS.entry_interface_altitude


def release(l2):
    z0 = rest_release_state(ORBIT, 0.0, constants.PHOBOS_LONG_SEMI_AXIS, LANDING.l1_m + l2)
    return propagate(ORBIT, z0, OPTIONS)


def altitudes(flight):
    return [probe_propagator._mars_distance(ORBIT, event.z) - OPTIONS.mars_radius
            for event in flight.periapses]


@pytest.mark.parametrize('l2', [1000e3, 1300e3])
def test_a_closed_orbit_above_the_air_ends_at_its_first_periapsis(l2, monkeypatch):
    flight = release(l2)
    assert flight.outcome == 'orbit'
    assert flight.time_of_flight == flight.periapses[0].t < 0.1 * OPTIONS.max_time
    assert flight.periapsis_altitude > TOP + probe_propagator.CLOSED_ORBIT_MARGIN
    monkeypatch.setattr(probe_propagator, 'CLOSED_ORBIT_HILL_RADII', 1e9)   # the rule off
    flown_on = release(l2)
    assert flown_on.outcome == 'orbit' and flown_on.time_of_flight == OPTIONS.max_time
    lows = altitudes(flown_on)
    assert len(lows) >= 5 and lows[0] == pytest.approx(flight.periapsis_altitude, abs=1e-3)
    # Phobos moves the periapsis by metres in 2 days (4 m and 21 m here): far inside the margin
    assert min(lows) > TOP and lows[0] - min(lows) < 1e3


def test_a_periapsis_within_the_margin_flies_to_the_time_limit():
    flight = release(1380e3)                  # periapsis 11 km above the entry interface
    assert TOP < altitudes(flight)[0] < TOP + probe_propagator.CLOSED_ORBIT_MARGIN
    assert flight.outcome == 'orbit' and flight.time_of_flight == OPTIONS.max_time
