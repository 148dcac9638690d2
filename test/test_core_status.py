"""One set of status codes and event kinds (core/status.py).

The kernels' plain ints are the enums' values, and what leaves the core carries an EventKind,
not a float.
"""

import numpy as np
from phobos_elevator_ros.core import status
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.probe.propagator import (
    _leg,
    N_EVENTS,
    ProbeOptions,
    rest_release_state,
)
from phobos_elevator_ros.core.run import simulate
from phobos_elevator_ros.core.scenario import load
from phobos_elevator_ros.core.status import EventKind, Status


def test_the_kernels_ints_are_the_enums_values_by_name():
    for enum in (Status, EventKind):
        for member in enum:
            plain = getattr(status, member.name)
            assert type(plain) is int and plain == member.value


def test_the_probe_s_events_are_the_first_kinds_and_index_their_event_functions():
    assert [k.value for k in EventKind][:N_EVENTS] == list(range(N_EVENTS))
    assert EventKind(N_EVENTS - 1) is EventKind.PERIAPSIS


def test_a_rigid_run_stopped_by_slack_reports_a_typed_event():
    result = simulate(load('classical-ascent', {'reel_speed_mps': 2.5}))
    event = result.log.events[0]
    assert type(event.kind) is EventKind and event.kind is EventKind.SLACK
    assert event.kind.label == 'slack' and event.segment in (1, 2)
    assert result.summary['termination']['reason'] == 'slack_segment'
    assert result.summary['termination']['t_s'] == event.t


def test_a_probe_flight_s_events_carry_their_kind_and_state():
    orbit = MarsPhobosOrbit(eccentricity=0.0)
    z0 = rest_release_state(orbit, 0.0, 13e3, 10e3 + 1600e3)      # reaches Mars's surface
    leg = _leg(orbit, 0.0, z0, ProbeOptions(), [True] * N_EVENTS, [True, True, True, False])
    assert [len(found) for found in leg.events[:3]] == [0, 0, 1]   # it stops at the interface
    for kind, found in enumerate(leg.events):
        for event in found:
            assert type(event.kind) is EventKind and event.kind == kind
            assert 0.0 < event.t <= leg.t_end and event.z.shape == (5,)
    assert leg.events[EventKind.ENTRY_INTERFACE][0].t == leg.t_end
    np.testing.assert_array_equal(leg.events[EventKind.ENTRY_INTERFACE][0].z, leg.z_end)
