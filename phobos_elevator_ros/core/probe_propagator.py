"""Free flight of a probe released from the tether, in the restricted three-body problem.

State z = (f, x, y, vx, vy) in the rotating barycentric frame of `rotating_frame`; the probe
obeys (x'', y'') = g(x, y) - C(x, y, vx, vy) with the primaries' kinematics from `orbit`
(circular problem: an orbit of eccentricity 0, df/dt = n). The flight stops at Mars's surface,
at Phobos's bounding sphere or at the time limit; the entry-interface crossing and the
periapsis passages (the distance to Mars passing a minimum) are recorded on the way.
"""

from dataclasses import dataclass, field
from functools import lru_cache
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from . import constants
from .errors import IntegrationError
from .orbit import MarsPhobosOrbit
from .rotating_frame import frame_terms, gravity, to_mars_inertial


@dataclass(frozen=True)
class ProbeOptions:
    mars_radius: float = constants.MARS_EQUATORIAL_RADIUS
    entry_interface_altitude: float = constants.ENTRY_INTERFACE_ALTITUDE
    phobos_radius: float = constants.PHOBOS_LONG_SEMI_AXIS
    max_time: float = 2.0 * 86400.0
    rtol: float = 1e-11
    atol: float = 1e-6   # m and m/s
    samples: int = 2000


@dataclass
class ProbeFlight:
    """Outcome and trajectory of one free flight; times from the release, SI units."""

    outcome: str                       # mars_impact | entry_interface | phobos_impact | orbit
    time_of_flight: float
    periapsis_altitude: float          # m above the Mars radius (negative: below the surface)
    periapsis_source: str              # 'trajectory' (a periapsis passage) or 'osculating'
    entry_interface_time: float | None
    t: np.ndarray = field(repr=False)
    rotating: np.ndarray = field(repr=False)   # (N, 4): x, y, vx, vy
    inertial: np.ndarray = field(repr=False)   # (N, 4): Mars-centred, non-rotating

    def summary(self) -> dict:
        return {'outcome': self.outcome,
                'periapsis_altitude_km': float(self.periapsis_altitude) / 1e3,
                'periapsis_source': self.periapsis_source,
                'time_of_flight_s': self.time_of_flight,
                'entry_interface_time_s': self.entry_interface_time}


def probe_rhs(t, z, orbit: MarsPhobosOrbit):
    """dz/dt for the free probe, z = (f, x, y, vx, vy)."""
    f, x, y, vx, vy = z
    r, _, _, fdot, fddot = orbit.kinematics(f)
    gx, gy = gravity(orbit, r, x, y)
    cx, cy = frame_terms(fdot, fddot, x, y, vx, vy)
    return np.array((fdot, vx, vy, gx - cx, gy - cy))


def _mars_distance(orbit, z):
    r = orbit.kinematics(z[0])[0]
    return math.hypot(z[1] + orbit.mu * r, z[2])


def _mars_radial_rate(orbit, z):
    r, rdot = orbit.kinematics(z[0])[:2]
    px, py = z[1] + orbit.mu * r, z[2]
    return px * (z[3] + orbit.mu * rdot) + py * z[4]


def osculating_periapsis(orbit: MarsPhobosOrbit, z) -> float:
    """Periapsis radius (m) of the Mars-centred two-body orbit through state z."""
    r, rdot, _, fdot, _ = orbit.kinematics(z[0])
    x, y, vx, vy = to_mars_inertial(orbit, z[0], r, rdot, fdot, *z[1:])
    gm = orbit.gm_mars
    rad = math.hypot(x, y)
    h = x * vy - y * vx
    energy = 0.5 * (vx * vx + vy * vy) - gm / rad
    ecc = math.sqrt(max(0.0, 1.0 + 2.0 * energy * h * h / (gm * gm)))
    return h * h / (gm * (1.0 + ecc))


def propagate(orbit: MarsPhobosOrbit, z0, options: ProbeOptions = ProbeOptions(),
              stop_at_periapsis: bool = False) -> ProbeFlight:
    """Fly the probe from z0 = (f, x, y, vx, vy) at t = 0 until an end event."""
    o = options
    ei_radius = o.mars_radius + o.entry_interface_altitude

    def mars_surface(t, z):
        return _mars_distance(orbit, z) - o.mars_radius

    def entry_interface(t, z):
        return _mars_distance(orbit, z) - ei_radius

    def phobos_surface(t, z):
        r = orbit.kinematics(z[0])[0]
        return math.hypot(z[1] - orbit.nu * r, z[2]) - o.phobos_radius

    def periapsis(t, z):
        return _mars_radial_rate(orbit, z)

    mars_surface.terminal = True
    phobos_surface.terminal = True
    entry_interface.direction = -1.0
    entry_interface.terminal = True
    periapsis.direction = 1.0
    periapsis.terminal = stop_at_periapsis
    events = [mars_surface, phobos_surface, entry_interface, periapsis]

    def fly(t0, z, events):
        sol = solve_ivp(lambda t, z: probe_rhs(t, z, orbit), (t0, o.max_time), z,
                        method='DOP853', rtol=o.rtol, atol=o.atol, dense_output=True,
                        events=events)
        if not sol.success:
            raise IntegrationError(f'probe flight failed: {sol.message}')
        return sol

    sols = [fly(0.0, np.asarray(z0, dtype=float), events)]
    t_ei = sols[0].t_events[2]
    # at the entry interface the flight ends unless its two-body periapsis lies below the
    # surface: then it goes on (no atmosphere is modelled) to the impact point
    if len(t_ei) and osculating_periapsis(orbit, sols[0].y_events[2][0]) < o.mars_radius:
        events[2] = lambda t, z: 1.0
        sols.append(fly(float(t_ei[0]), sols[0].y_events[2][0], events))
    last = sols[-1]
    t_impact, t_phobos = last.t_events[0], last.t_events[1]
    if len(t_impact):
        outcome, tof = 'mars_impact', float(t_impact[0])
    elif len(t_phobos):
        outcome, tof = 'phobos_impact', float(t_phobos[0])
    elif len(t_ei):
        outcome, tof = 'entry_interface', float(t_ei[0])
    else:
        outcome, tof = 'orbit', float(last.t[-1])
    passes = [z for sol in sols for z in sol.y_events[3]]
    if passes:
        peri_radius = min(_mars_distance(orbit, z) for z in passes)
        source = 'trajectory'
    else:
        peri_radius = osculating_periapsis(orbit, last.y[:, -1])
        source = 'osculating'
    times = np.linspace(0.0, last.t[-1], o.samples)
    states = np.array([(sols[0] if len(sols) == 1 or t <= sols[1].t[0] else sols[1]).sol(t)
                       for t in times])
    inertial = np.array([to_mars_inertial(orbit, s[0], *_r_rdot_fdot(orbit, s[0]), *s[1:])
                         for s in states])
    return ProbeFlight(outcome, tof, float(peri_radius) - o.mars_radius, source,
                       float(t_ei[0]) if len(t_ei) else None, times, states[:, 1:], inertial)


def _r_rdot_fdot(orbit, f):
    r, rdot, _, fdot, _ = orbit.kinematics(f)
    return r, rdot, fdot


def rest_release_state(orbit: MarsPhobosOrbit, f: float, anchor_radius: float,
                       length: float) -> np.ndarray:
    """Paper eq. (36): on the primary line, `length` below the anchor, at rest in the frame."""
    r = orbit.kinematics(f)[0]
    return np.array((f, orbit.nu * r - anchor_radius - length, 0.0, 0.0, 0.0))


def rebase(source: MarsPhobosOrbit, target: MarsPhobosOrbit, z) -> np.ndarray:
    """Carry a state into another orbit model, keeping its position and velocity relative to
    Phobos in the rotating frame (so a release from the elliptic elevator can fly in the
    circular problem, where Phobos sits at nu a)."""
    f, x, y, vx, vy = z
    r, rdot = source.kinematics(f)[:2]
    r_new, rdot_new = target.kinematics(f)[:2]
    return np.array((f, x - source.nu * r + target.nu * r_new, y,
                     vx - source.nu * rdot + target.nu * rdot_new, vy))


@lru_cache(maxsize=64)
def shortest_release_length(orbit: MarsPhobosOrbit, anchor_radius: float, station_height: float,
                            target_radius: float, low: float, high: float,
                            options: ProbeOptions = ProbeOptions(), f: float = 0.0) -> float:
    """Shortest l2 (m) whose rest release (eq. 36) from l1 + l2 below the anchor has its first
    periapsis at `target_radius` from Mars's centre; Brent's method on [low, high]. Kept per
    process for the same arguments: a sweep of release lengths asks the same question each run."""
    point_mars = ProbeOptions(mars_radius=1.0, entry_interface_altitude=0.0,
                              phobos_radius=options.phobos_radius, max_time=options.max_time,
                              rtol=options.rtol, atol=options.atol, samples=2)

    def miss(length):
        z0 = rest_release_state(orbit, f, anchor_radius, station_height + length)
        flight = propagate(orbit, z0, point_mars, stop_at_periapsis=True)
        return flight.periapsis_altitude + 1.0 - target_radius

    return brentq(miss, low, high, xtol=1.0, rtol=1e-12)
