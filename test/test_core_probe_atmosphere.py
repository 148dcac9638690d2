"""The probe's flight through Mars's atmosphere and with J2, against closed forms.

Allen & Eggers (1958), NACA TR 1381: straight-line ballistic entry in an exponential
atmosphere, V(h) = V_E exp(-(rho(h) - rho_E) H / (2 beta sin gamma)), the largest deceleration
V_E^2 sin gamma / (2 e H) where rho = beta sin gamma / H. Terminal speed sqrt(2 beta g / rho).
Apsidal precession of an equatorial orbit under J2: (3/2) n J2 (R / p)^2 (e.g. Vallado,
Fundamentals of Astrodynamics, 4th ed., eq. 9-41 with i = 0).
"""

from dataclasses import replace
import math

import numpy as np
from phobos_elevator_ros.core.environment import constants
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.probe import atmosphere as atm
from phobos_elevator_ros.core.probe.propagator import (
    ProbeOptions,
    propagate,
    rest_release_state,
    TABLE_COLUMNS,
)
import pytest
from scipy.special import expi

R = constants.MARS_EQUATORIAL_RADIUS
GM = constants.GM_MARS
H = atm.SCALE_HEIGHT
RHO0 = atm.SURFACE_DENSITY
ALT, SPEED = TABLE_COLUMNS.index('altitude_m'), TABLE_COLUMNS.index('airspeed_mps')
# the circular problem with a Phobos too light to matter: Mars alone, in the rotating frame
LONE_MARS = MarsPhobosOrbit(GM, GM * 1e-15, constants.PHOBOS_SEMI_MAJOR_AXIS, 0.0)
AIR = ProbeOptions(atmosphere=True, rotation_rate=0.0, samples=4000)


def mars_state(orbit, x, y, vx, vy):
    """Return the rotating-frame state at f = 0 of a Mars-centred inertial one."""
    r, rdot, _, fdot, _ = orbit.kinematics(0.0)
    return np.array((0.0, x - orbit.mu * r, y, vx - orbit.mu * rdot + fdot * y, vy - fdot * x))


def entry(speed, angle_deg, options=AIR):
    """Fly from the entry interface at `speed` (m/s), `angle_deg` below the horizontal."""
    g = math.radians(angle_deg)
    z0 = mars_state(LONE_MARS, R + options.entry_interface_altitude - 1.0, 0.0,
                    -speed * math.sin(g), speed * math.cos(g))
    return propagate(LONE_MARS, z0, options)


def allen_eggers_error(speed, angle_deg):
    """Largest relative difference of V(h) down to the peak's altitude, and of the peak."""
    flight = entry(speed, angle_deg)
    sin_g = math.sin(math.radians(angle_deg))
    top = AIR.entry_interface_altitude
    h_peak = H * math.log(RHO0 * H / (AIR.ballistic_coefficient * sin_g))
    h, v = flight.table[:, ALT], flight.table[:, SPEED]
    above = (h >= h_peak) & (h < top)
    closed = speed * np.exp(-RHO0 * H * (np.exp(-h[above] / H) - np.exp(-top / H))
                            / (2.0 * AIR.ballistic_coefficient * sin_g))
    speed_error = float(np.max(np.abs(v[above] / closed - 1.0)))
    peak = speed ** 2 * sin_g / (2.0 * math.e * H)
    d = flight.descent
    return (speed_error, abs(d['peak_deceleration_mps2'] / peak - 1.0),
            abs(d['peak_deceleration_altitude_km'] * 1e3 - h_peak) / H, flight)


def test_vacuum_results_unchanged_and_independent_of_the_aero_parameters():
    # the paper's Fig. 7 release, l2 = 1500 km (committed figures of the vacuum propagator)
    orbit = MarsPhobosOrbit(GM, constants.GM_PHOBOS, constants.PHOBOS_SEMI_MAJOR_AXIS, 0.0)
    z0 = rest_release_state(orbit, 0.0, constants.PHOBOS_LONG_SEMI_AXIS, 10e3 + 1500e3)
    plain = propagate(orbit, z0)
    odd = propagate(orbit, z0, ProbeOptions(ballistic_coefficient=1.0, surface_density=5.0,
                                            lift_to_drag=1.0, rotation_rate=0.0))
    assert plain.outcome == odd.outcome == 'mars_impact'
    assert plain.time_of_flight == pytest.approx(5890.781092403078, rel=1e-9)
    assert plain.periapsis_altitude == pytest.approx(-129416.748675548, rel=1e-7)
    assert odd.time_of_flight == plain.time_of_flight
    np.testing.assert_array_equal(odd.inertial, plain.inertial)
    assert plain.descent['peak_deceleration_mps2'] is None
    assert plain.descent['entry']['t_s'] == plain.entry_interface_time
    # and the validated shortest releases (docs/validation.md, to 0.1 km; here to 1 m)
    from phobos_elevator_ros.core import scenario
    from phobos_elevator_ros.core.rigid import simulation
    s = scenario.load('probe-release')
    found = simulation.shortest_releases(s, simulation.probe_orbit(s))
    assert found['shortest_release_to_surface_km'] == pytest.approx(1441.8679263, abs=1e-3)
    assert found['shortest_release_to_entry_interface_km'] == pytest.approx(1387.8025006,
                                                                            abs=1e-3)


def test_steep_fast_entries_follow_allen_eggers_and_closer_the_steeper_and_faster():
    errors = {(v, g): allen_eggers_error(v, g)[:3]
              for v in (5e3, 6e3, 7e3) for g in (30.0, 50.0, 80.0)}
    for case, (speed_error, _, _) in errors.items():
        assert speed_error < 0.03, (case, speed_error)      # V(h) down to the peak
    for case in ((6e3, 50.0), (7e3, 50.0), (6e3, 80.0), (7e3, 80.0)):
        _, peak_error, altitude_error = errors[case]
        assert peak_error < 0.03, (case, peak_error)
        assert altitude_error < 0.05, (case, altitude_error)     # within H / 20
    # gravity (along a steep path) and curvature (of a shallow one) make the difference: it
    # shrinks as a steep entry speeds up and as a shallow one steepens
    assert errors[7e3, 80.0][1] < errors[6e3, 80.0][1] < errors[5e3, 80.0][1]
    assert errors[7e3, 50.0][1] < errors[7e3, 30.0][1]
    assert errors[6e3, 50.0][1] < errors[6e3, 30.0][1]


def test_terminal_speed_in_a_uniform_atmosphere():
    uniform = replace(AIR, scale_height=1e7)
    z0 = mars_state(LONE_MARS, R + 30e3, 0.0, 0.0, 0.0)
    flight = propagate(LONE_MARS, z0, uniform)
    assert flight.outcome == 'mars_impact'
    g = GM / R ** 2
    terminal = math.sqrt(2.0 * uniform.ballistic_coefficient * g / RHO0)
    assert flight.descent['impact']['speed_mps'] == pytest.approx(terminal, rel=0.01)
    assert flight.descent['impact']['terminal_speed_mps'] == pytest.approx(terminal, rel=1e-12)


def test_exponential_atmosphere_fall_lags_above_the_local_terminal_speed():
    # from rest at h0: with g constant, u = v^2 = 2 g H e^-x (Ei(x) - Ei(x0)), x = rho H / beta
    h0, beta = 20e3, AIR.ballistic_coefficient
    flight = propagate(LONE_MARS, mars_state(LONE_MARS, R + h0, 0.0, 0.0, 0.0), AIR)
    h, v = flight.table[:, ALT], flight.table[:, SPEED]
    low = (h < 10e3) & (h > 0.0)
    g = GM / (R + 0.5 * h0) ** 2
    x, x0 = RHO0 * np.exp(-h / H) * H / beta, RHO0 * math.exp(-h0 / H) * H / beta
    closed = np.sqrt(2.0 * g * H * np.exp(-x[low]) * (expi(x[low]) - expi(x0)))
    np.testing.assert_allclose(v[low], closed, rtol=0.01)
    ground = (h < 2e3) & (h > 0.0)      # it has overtaken the local terminal speed, and lags
    assert np.all(v[ground] > np.sqrt(2.0 * beta * g / (RHO0 * np.exp(-h[ground] / H))))
    impact = flight.descent['impact']
    ratio = impact['speed_mps'] / impact['terminal_speed_mps']
    x = RHO0 * H / beta
    assert ratio == pytest.approx(math.sqrt(x * math.exp(-x) * (expi(x) - expi(x0))), rel=0.01)
    assert 1.1 < ratio < 1.3


def test_j2_apsidal_precession_of_an_equatorial_orbit():
    rp, ra = 4000e3, 6000e3
    a, e = 0.5 * (rp + ra), (ra - rp) / (ra + rp)
    speed = math.sqrt(GM * (2.0 / rp - 1.0 / a))
    n = math.sqrt(GM / a ** 3)
    periods = 12
    options = ProbeOptions(j2=atm.J2, max_time=periods * 2.0 * math.pi / n, samples=10)
    flight = propagate(LONE_MARS, mars_state(LONE_MARS, rp, 0.0, 0.0, speed), options)
    assert flight.outcome == 'orbit'
    passes = [p for p in flight.periapses
              if math.hypot(p.z[1] + LONE_MARS.mu * LONE_MARS.semi_major_axis, p.z[2]) < a]
    t = np.array([p.t for p in passes])
    angle = np.unwrap([p.z[0] + math.atan2(p.z[2], p.z[1] + LONE_MARS.mu * 9376e3)
                       for p in passes])
    assert len(t) >= periods - 1
    rate = np.polyfit(t, angle, 1)[0]
    p = a * (1.0 - e * e)
    assert rate == pytest.approx(1.5 * n * atm.J2 * (R / p) ** 2, rel=0.01)


def jacobi(orbit, flight, j2r2):
    """C = |v|^2/2 - n^2 |P|^2/2 - GM1/d1 - GM2/d2 + J2 potential, along the flight (J/kg)."""
    r, _, _, n, _ = orbit.kinematics(0.0)
    x, y, vx, vy = flight.rotating.T
    d1 = np.hypot(x + orbit.mu * r, y)
    d2 = np.hypot(x - orbit.nu * r, y)
    return (0.5 * (vx ** 2 + vy ** 2) - 0.5 * n * n * (x ** 2 + y ** 2) - orbit.gm_mars / d1
            - orbit.gm_phobos / d2 - 0.5 * j2r2 * orbit.gm_mars / d1 ** 3)


def test_jacobi_integral_kept_without_drag_and_only_lost_with_it():
    orbit = MarsPhobosOrbit(GM, constants.GM_PHOBOS, constants.PHOBOS_SEMI_MAJOR_AXIS, 0.0)
    z0 = rest_release_state(orbit, 0.0, constants.PHOBOS_LONG_SEMI_AXIS, 10e3 + 1500e3)
    j2 = ProbeOptions(j2=atm.J2)
    free = propagate(orbit, z0, j2)
    c = jacobi(orbit, free, atm.J2 * R * R)
    assert np.ptp(c) < 1e-8 * abs(c[0])
    # the air turning with the frame (omega = n): drag is then against the rotating velocity
    n = orbit.kinematics(0.0)[3]
    air = replace(j2, atmosphere=True, rotation_rate=n, lift_to_drag=0.3)
    flight = propagate(orbit, z0, air)
    c = jacobi(orbit, flight, atm.J2 * R * R)
    assert flight.outcome == 'mars_impact'
    assert np.all(np.diff(c) < 1e-8 * abs(c[0]))
    assert c[0] - c[-1] > 0.5 * (3e3 ** 2)         # most of the entry's kinetic energy


def test_a_periapsis_in_the_air_lands_and_the_root_finders_know_it():
    from phobos_elevator_ros.core import scenario
    from phobos_elevator_ros.core.rigid import simulation
    s = scenario.load('probe-landing')
    orbit = simulation.probe_orbit(s)
    air = simulation.shortest_releases(s, orbit)
    vacuum = simulation.shortest_releases(s.with_values(mars_atmosphere='none'), orbit)
    assert air['shortest_release_to_entry_interface_km'] == \
        vacuum['shortest_release_to_entry_interface_km']
    assert vacuum['shortest_release_to_entry_interface_km'] < \
        air['shortest_release_to_surface_km'] < vacuum['shortest_release_to_surface_km']
    assert s.release_length_m / 1e3 == pytest.approx(air['shortest_release_to_surface_km'],
                                                     abs=2e-3)
    options = simulation.probe_options(s)
    for length, landed in ((s.release_length_m + 1.0, 'mars_impact'),
                           (s.release_length_m - 2.0, 'reentry')):
        z0 = rest_release_state(orbit, 0.0, s.anchor_radius_m, s.l1_m + length)
        assert propagate(orbit, z0, options, stop_at_reentry=True).outcome == landed
        flight = propagate(orbit, z0, replace(options, atmosphere=False))
        assert flight.outcome == 'entry_interface'       # in vacuum: through the air, on
        assert 0.0 < flight.periapsis_altitude < options.entry_interface_altitude


def test_the_descent_survives_the_outcome_message_as_text():
    # the graph's /probe/outcome carries text values (DiagnosticStatus); bag.summary reads them
    from phobos_elevator_ros.core.probe.propagator import descent_from_flat, flat_descent
    top = R + AIR.entry_interface_altitude
    flight = propagate(LONE_MARS, mars_state(LONE_MARS, top + 1e3, 0.0, -1e3, 3.5e3), AIR)
    summary = flight.summary()
    text = {k: str(v) for k, v in flat_descent(summary).items()}
    nested = descent_from_flat(text)
    assert nested == {k: summary[k] for k in nested}
    assert nested['impact']['speed_mps'] > 0.0 and nested['entry'] is not None
