"""The compiled probe flight against solve_ivp with a right-hand side and events written here.

The reference is what the propagator did before it was compiled: SciPy's DOP853 at the same
tolerances, with the same four events located by solve_ivp itself, on a Python right-hand side
built from the core's Python-level orbit, gravity and frame terms.
"""

import math

import numpy as np
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.environment.rotating_frame import frame_terms, gravity_kernel
from phobos_elevator_ros.core.probe.propagator import (
    osculating_periapsis,
    ProbeOptions,
    propagate,
    rest_release_state,
)
import pytest
from scipy.integrate import solve_ivp

OPTIONS = ProbeOptions()


def reference(orbit, z0, o=OPTIONS):
    """(outcome, time of flight, periapsis radius or None, entry-interface time or None)."""
    def rhs(t, z):
        r, _, _, fdot, fddot = orbit.kinematics(z[0])
        gx, gy = gravity_kernel(orbit.gm_mars, orbit.gm_phobos, orbit.mu, orbit.nu, r,
                                float(z[1]), float(z[2]))
        cx, cy = frame_terms(fdot, fddot, *map(float, z[1:]))
        return np.array((fdot, z[3], z[4], gx - cx, gy - cy))

    def mars(z):
        r, rdot = orbit.kinematics(z[0])[:2]
        px, py = z[1] + orbit.mu * r, z[2]
        return math.hypot(px, py), px * (z[3] + orbit.mu * rdot) + py * z[4]

    surface = lambda t, z: mars(z)[0] - o.mars_radius                       # noqa: E731
    phobos = lambda t, z: math.hypot(z[1] - orbit.nu * orbit.kinematics(z[0])[0],  # noqa: E731
                                     z[2]) - o.phobos_radius
    ei = lambda t, z: mars(z)[0] - o.mars_radius - o.entry_interface_altitude  # noqa: E731
    peri = lambda t, z: mars(z)[1]                                          # noqa: E731
    surface.terminal = phobos.terminal = ei.terminal = True
    ei.direction, peri.direction = -1.0, 1.0
    events = [surface, phobos, ei, peri]
    sol = solve_ivp(rhs, (0.0, o.max_time), z0, method='DOP853', rtol=o.rtol, atol=o.atol,
                    events=events)
    t_ei = sol.t_events[2][0] if len(sol.t_events[2]) else None
    periapses = list(sol.y_events[3])
    if t_ei is not None and osculating_periapsis(orbit, sol.y_events[2][0]) < o.mars_radius:
        events[2] = lambda t, z: 1.0
        sol = solve_ivp(rhs, (t_ei, o.max_time), sol.y_events[2][0], method='DOP853',
                        rtol=o.rtol, atol=o.atol, events=events)
        periapses += list(sol.y_events[3])
    if len(sol.t_events[0]):
        outcome, tof = 'mars_impact', sol.t_events[0][0]
    elif t_ei is not None:
        outcome, tof = 'entry_interface', t_ei
    else:
        outcome, tof = 'orbit', sol.t[-1]
    peri_radius = min(mars(z)[0] for z in periapses) if periapses else None
    return outcome, tof, peri_radius, t_ei


@pytest.mark.parametrize('orbit', [MarsPhobosOrbit(eccentricity=0.0), MarsPhobosOrbit()],
                         ids=['circular', 'elliptic'])
@pytest.mark.parametrize('l2', [800e3, 1395e3, 1420e3, 1600e3])
def test_flight_equals_solve_ivp(orbit, l2):
    z0 = rest_release_state(orbit, 0.3, 13e3, 10e3 + l2)
    flight = propagate(orbit, z0)
    outcome, tof, peri_radius, t_ei = reference(orbit, z0)
    assert flight.outcome == outcome
    assert flight.time_of_flight == pytest.approx(tof, rel=1e-10, abs=1e-6)
    if t_ei is None:
        assert flight.entry_interface_time is None
    else:
        assert flight.entry_interface_time == pytest.approx(t_ei, abs=1e-6)
    if peri_radius is not None:
        assert flight.periapsis_source == 'trajectory'
        assert flight.periapsis_altitude + OPTIONS.mars_radius == pytest.approx(peri_radius,
                                                                                abs=1e-3)
    # the sampled trajectory starts at the release and ends where the flight ends
    np.testing.assert_allclose(flight.rotating[0], z0[1:], atol=1e-9)
    assert flight.t[-1] == pytest.approx(flight.time_of_flight if outcome != 'orbit'
                                         else OPTIONS.max_time)
