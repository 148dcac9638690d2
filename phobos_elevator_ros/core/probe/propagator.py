"""Free flight of a probe released from the tether, in the restricted three-body problem.

State z = (f, x, y, vx, vy) in the rotating barycentric frame of `rotating_frame`; the probe
obeys (x'', y'') = g(x, y) - C(x, y, vx, vy) with the primaries' kinematics from `orbit`
(circular problem: an orbit of eccentricity 0, df/dt = n). The flight stops at Mars's surface,
at Phobos's bounding sphere or at the time limit; the entry-interface crossing and the
periapsis passages (the distance to Mars passing a minimum) are recorded on the way.

With an atmosphere (`ProbeOptions.atmosphere`) the flight goes on past the entry interface
through Mars's exponential atmosphere, rotating with Mars, under drag (and lift) until it lands,
hits Phobos or reaches the time limit; with `j2` Mars's equatorial oblateness pulls throughout
(`atmosphere`, docs/model.md "Entry, descent and landing").

The flight is integrated by the compiled DOP853 of `dop853` (rtol 1e-11, atol 1e-6 m and m/s),
with its events found as solve_ivp finds them: a sign change of the event function between two
accepted steps, in the event's direction, located on the dense output (here by bisection to
the last bits of t), the flight ending at the first terminal one.
"""

from dataclasses import dataclass, field, replace
from functools import lru_cache
import math
from typing import NamedTuple

from numba import types
from numba.extending import overload
from numba.typed import List
import numpy as np
from scipy.optimize import brentq

from . import atmosphere as atm
from .atmosphere import (
    A_BETA,
    A_DENSITY,
    A_DRAG,
    A_HEAT,
    A_J2,
    A_LIFT,
    A_NOSE,
    A_OMEGA,
    A_RADIUS,
    A_SCALE_HEIGHT,
    A_TOP,
    N_AERO,
)
from ..environment import constants
from ..environment.orbit import (
    MarsPhobosOrbit,
    P_GM_MARS,
    P_GM_PHOBOS,
    P_MU,
    P_NU,
    packed_kinematics,
)
from ..environment.rotating_frame import frame_terms, gravity_kernel, to_mars_inertial
from ..errors import IntegrationError
from ..integration import dop853
from ..integration.kernel_cache import njit
from ..status import (
    ACCEPTED,
    ENTRY_INTERFACE,
    EventKind,
    MARS_SURFACE,
    PERIAPSIS,
    PHOBOS_SURFACE,
    STEP_TOO_SMALL,
)

# the events of a flight are the first four EventKinds, each the index of its event function
# (`_event_values`); the first two always end it
N_EVENTS = 4
_DIRECTION = (0.0, 0.0, -1.0, 1.0)               # per event: the crossing that counts (0: any)
_EVENT_ROW = types.UniTuple(types.float64, 7)     # (kind, t, f, x, y, vx, vy)
_ROW_KIND, _ROW_T, _ROW_Z = 0, 1, 2               # kind, t (s), the state z from here on
# a closed orbit above the air: its periapsis at least this much above the entry interface, its
# apoapsis at least this many of Phobos's Hill radii inside Phobos's periapsis
CLOSED_ORBIT_MARGIN = 100e3          # m
CLOSED_ORBIT_HILL_RADII = 10.0


@dataclass(frozen=True)
class ProbeOptions:
    mars_radius: float = constants.MARS_EQUATORIAL_RADIUS
    entry_interface_altitude: float = constants.ENTRY_INTERFACE_ALTITUDE
    phobos_radius: float = constants.PHOBOS_LONG_SEMI_AXIS
    max_time: float = 2.0 * 86400.0
    rtol: float = 1e-11
    atol: float = 1e-6   # m and m/s
    samples: int = 2000
    atmosphere: bool = False             # the exponential atmosphere below the entry interface
    surface_density: float = atm.SURFACE_DENSITY        # kg/m^3, the density scale included
    scale_height: float = atm.SCALE_HEIGHT              # m
    rotation_rate: float = atm.ROTATION_RATE            # rad/s, Mars and its air
    ballistic_coefficient: float = 100.0                # kg/m^2
    lift_to_drag: float = 0.0
    nose_radius: float = 0.5                            # m
    j2: float = 0.0
    j2_radius: float = constants.MARS_EQUATORIAL_RADIUS  # m, the radius J2 is given with


# a flight's loads and geometry at sampled states, the columns of `flight_table`
TABLE_COLUMNS = ('altitude_m', 'airspeed_mps', 'flight_path_angle_rad', 'density_kg_per_m3',
                 'dynamic_pressure_Pa', 'heat_flux_W_per_m2', 'deceleration_mps2',
                 'inertial_angle_rad')
_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)   # per step, on [-1, 1]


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
    table: np.ndarray = field(default=None, repr=False)   # (N, TABLE_COLUMNS) at t
    descent: dict = field(default_factory=dict)           # entry, loads, impact (`_descent`)
    periapses: list = field(default_factory=list, repr=False)   # [FlightEvent] passages

    def summary(self) -> dict:
        return {'outcome': self.outcome,
                'periapsis_altitude_km': float(self.periapsis_altitude) / 1e3,
                'periapsis_source': self.periapsis_source,
                'time_of_flight_s': self.time_of_flight,
                'entry_interface_time_s': self.entry_interface_time,
                **self.descent}


@njit(cache=True)
def _probe_derivative(z, params, out):
    """dz/dt = (df/dt, vx, vy, g + a_J2 + a_aero - C) for params = `flight_parameters`.

    g is the two point masses' pull, a_J2 Mars's equatorial oblateness (when J2 != 0), a_aero
    the drag and lift in the air (when this leg has it); without either the sum is g - C.
    """
    r, rdot, _, fdot, fddot = packed_kinematics(params, z[0])
    gx, gy = gravity_kernel(params[P_GM_MARS], params[P_GM_PHOBOS], params[P_MU], params[P_NU],
                            r, z[1], z[2])
    cx, cy = frame_terms(fdot, fddot, z[1], z[2], z[3], z[4])
    if params[A_J2] != 0.0 or params[A_DRAG] != 0.0:
        px, py = z[1] + params[P_MU] * r, z[2]
        if params[A_J2] != 0.0:
            jx, jy = atm.j2_acceleration(params[P_GM_MARS], params[A_J2], px, py)
            gx, gy = gx + jx, gy + jy
        if params[A_DRAG] != 0.0:
            rho = atm.density(params, math.hypot(px, py))
            if rho > 0.0:
                ux, uy = atm.relative_velocity(fdot, params[P_MU] * rdot, params[A_OMEGA], px,
                                               py, z[3], z[4])
                ax, ay = atm.aero_acceleration(params, rho, px, py, ux, uy)
                gx, gy = gx + ax, gy + ay
    out[0] = fdot
    out[1] = z[3]
    out[2] = z[4]
    out[3] = gx - cx
    out[4] = gy - cy


@njit(cache=True)
def _state_row(z, params, out):
    """TABLE_COLUMNS of the state z (f, x, y, vx, vy), the air's as in `_probe_derivative`."""
    r, rdot, _, fdot, _ = packed_kinematics(params, z[0])
    px, py = z[1] + params[P_MU] * r, z[2]
    d = math.hypot(px, py)
    ux, uy = atm.relative_velocity(fdot, params[P_MU] * rdot, params[A_OMEGA], px, py, z[3],
                                   z[4])
    speed = math.hypot(ux, uy)
    rho = atm.density(params, d) if params[A_DRAG] != 0.0 else 0.0
    out[0] = d - params[A_RADIUS]
    out[1] = speed
    out[2] = math.asin(max(-1.0, min(1.0, (ux * px + uy * py) / max(speed * d, 1e-300))))
    out[3] = rho
    out[4] = 0.5 * rho * speed * speed
    out[5] = atm.heat_flux(params, rho, speed)
    out[6] = out[4] / params[A_BETA] * math.sqrt(1.0 + params[A_LIFT] * params[A_LIFT])
    out[7] = z[0] + math.atan2(py, px)


@njit(cache=True)
def _table(states, params):
    """`_state_row` of each row of states (N, 5)."""
    out = np.empty((states.shape[0], 8))
    for k in range(states.shape[0]):
        _state_row(states[k], params, out[k])
    return out


@njit(cache=True)
def _loads(steps_t, steps_h, steps_y, steps_f, count, params, nodes, weights):
    """Peak deceleration, peak heat flux and the heat load over a leg's steps.

    Gauss-Legendre quadrature (the nodes and weights on [-1, 1]) of the heat flux on each step's
    interpolant; the peaks are the largest values at those nodes. Returns (peak deceleration,
    its t, its altitude, peak heat flux, its t, heat load, peak dynamic pressure).
    """
    row, z = np.empty(8), np.empty(steps_y.shape[1])
    best_a, t_a, h_a, best_q, t_q, load, best_p = 0.0, math.nan, math.nan, 0.0, math.nan, \
        0.0, 0.0
    for i in range(count):
        t0, h = steps_t[i], steps_h[i]
        for k in range(nodes.shape[0]):
            t = t0 + 0.5 * h * (1.0 + nodes[k])
            dop853.dense(t0, h, steps_y[i], steps_f[i], t, z)
            _state_row(z, params, row)
            load += 0.5 * h * weights[k] * row[5]
            if row[6] > best_a:
                best_a, t_a, h_a = row[6], t, row[0]
            if row[5] > best_q:
                best_q, t_q = row[5], t
            best_p = max(best_p, row[4])
    return best_a, t_a, h_a, best_q, t_q, load, best_p


@overload(dop853.derivative)
def _derivative(t, y, model, out):
    """dop853's right-hand side for the probe's model = orbit.packed (no guard)."""
    if not isinstance(model, types.Array):
        return None

    def implementation(t, y, model, out):
        _probe_derivative(y, model, out)
        return math.inf
    return implementation


@njit(cache=True)
def _event_values(z, params, radii, out):
    """Return the event functions at z, indexed by their kind.

    Distance to Mars's surface, to Phobos's bounding sphere, to the entry interface (radii =
    Mars, Phobos, entry interface), and the rate of the distance to Mars (times that distance;
    zero at a periapsis).
    """
    r, rdot, _, _, _ = packed_kinematics(params, z[0])
    mu, nu = params[P_MU], params[P_NU]
    px, py = z[1] + mu * r, z[2]
    d_mars = math.hypot(px, py)
    out[MARS_SURFACE] = d_mars - radii[MARS_SURFACE]
    out[PHOBOS_SURFACE] = math.hypot(z[1] - nu * r, z[2]) - radii[PHOBOS_SURFACE]
    out[ENTRY_INTERFACE] = d_mars - radii[ENTRY_INTERFACE]
    out[PERIAPSIS] = px * (z[3] + mu * rdot) + py * z[4]


@njit(cache=True)
def _event_root(i, a, b, ga, step, params, radii, values, tmp):
    """Bisection on the step's interpolant for where event i changes sign in [a, b]."""
    while b - a > 4.0 * 2.220446049250313e-16 * max(abs(a), abs(b), 1.0):
        m = 0.5 * (a + b)
        _event_values(dop853.dense_step(step, m, tmp), params, radii, values)
        if (values[i] > 0.0) == (ga > 0.0) and values[i] != 0.0:
            a, ga = m, values[i]
        else:
            b = m
    return b


@njit(cache=True)
def _grow(array, size):
    bigger = np.empty((2 * array.shape[0],) + array.shape[1:])
    bigger[:size] = array[:size]
    return bigger


@njit(cache=True)
def _fly(t0, z0, t_max, params, rtol, atol, radii, active, terminal):
    """One flight from (t0, z0) until a terminal event or t_max.

    `active` and `terminal` flag the four events. Returns (status, t_end, z_end, events (n, 7) of
    _EVENT_ROW rows, the steps' interpolants (t_old, h, y_old, F) and their count, evaluations).
    """
    status, t, z, found, steps_t, steps_h, steps_y, steps_f, count, nfev = _fly_loop(
        t0, z0, t_max, params, rtol, atol, radii, active, terminal)
    return (status, t, z, dop853.records_array(found, 7), steps_t, steps_h, steps_y, steps_f,
            count, nfev)


@njit(cache=True)
def _fly_loop(t0, z0, t_max, params, rtol, atol, radii, active, terminal):
    """Run the step loop of `_fly`, with the events as a typed list."""
    n = z0.shape[0]
    z = z0.copy()
    K = np.zeros((16, n))
    F = np.zeros((7, n))
    z_new, tmp = np.empty(n), np.empty(n)
    g_old, g_new, values = np.empty(N_EVENTS), np.empty(N_EVENTS), np.empty(N_EVENTS)
    steps_t, steps_h = np.empty(64), np.empty(64)
    steps_y, steps_f = np.empty((64, n)), np.empty((64, 7, n))
    count = 0
    found = List.empty_list(_EVENT_ROW)
    t = t0
    dop853.derivative(t, z, params, K[0])
    h_abs = dop853.initial_step(t, z, K[0], t_max, math.inf, rtol, atol, params)
    nfev = 2
    _event_values(z, params, radii, g_old)
    while True:
        status, t_new, h_abs, evaluations, _ = dop853.accepted_step(
            t, z, h_abs, t_max, params, rtol, atol, math.inf, K, z_new, tmp)
        nfev += evaluations
        if status != ACCEPTED:
            return status, t, z, found, steps_t, steps_h, steps_y, steps_f, count, nfev
        h = t_new - t
        dop853.dense_coefficients(t, z, h, K, z_new, params, F, tmp)
        nfev += 3
        if count == steps_t.shape[0]:
            steps_t, steps_h = _grow(steps_t, count), _grow(steps_h, count)
            steps_y, steps_f = _grow(steps_y, count), _grow(steps_f, count)
        steps_t[count], steps_h[count] = t, h
        steps_y[count], steps_f[count] = z, F
        count += 1
        step = (t, h, z, F)
        _event_values(z_new, params, radii, g_new)
        t_stop, stop = t_new, False
        roots = np.full(N_EVENTS, math.inf)
        for i in range(N_EVENTS):
            if not active[i]:
                continue
            up = g_old[i] <= 0.0 <= g_new[i]
            down = g_old[i] >= 0.0 >= g_new[i]
            if (_DIRECTION[i] > 0.0 and up) or (_DIRECTION[i] < 0.0 and down) or \
                    (_DIRECTION[i] == 0.0 and (up or down)):
                roots[i] = _event_root(i, t, t_new, g_old[i], step, params, radii, values,
                                       tmp)
                if terminal[i] and roots[i] <= t_stop:
                    t_stop, stop = roots[i], True
        for i in np.argsort(roots):
            if roots[i] <= t_stop:
                ze = dop853.dense(t, h, z, F, roots[i], np.empty(n))
                found.append((float(i), roots[i], ze[0], ze[1], ze[2], ze[3], ze[4]))
        if stop:
            z_end = dop853.dense(t, h, z, F, t_stop, np.empty(n))
            return ACCEPTED, t_stop, z_end, found, steps_t, steps_h, steps_y, steps_f, \
                count, nfev
        t = t_new
        z[:] = z_new
        K[0, :] = K[dop853.N_STAGES, :]
        g_old[:] = g_new
        if t >= t_max:
            return ACCEPTED, t, z, found, steps_t, steps_h, steps_y, steps_f, count, nfev


@njit(cache=True)
def _sample(times, steps_t, steps_h, steps_y, steps_f, count):
    """Return the flight's states at `times` (within its steps), from the steps' interpolants."""
    out = np.empty((times.shape[0], steps_y.shape[1]))
    for k in range(times.shape[0]):
        i = max(min(np.searchsorted(steps_t[:count], times[k], side='right') - 1, count - 1), 0)
        dop853.dense(steps_t[i], steps_h[i], steps_y[i], steps_f[i], times[k], out[k])
    return out


class FlightEvent(NamedTuple):
    """An event of a flight: its kind (MARS_SURFACE..PERIAPSIS), t (s), state z there."""

    kind: EventKind
    t: float
    z: np.ndarray


@dataclass
class _Leg:
    """One solver run of a flight: its end, its events by kind, and its interpolants."""

    t0: float
    t_end: float
    z_end: np.ndarray
    events: list        # per event kind: [FlightEvent, ...]
    steps: tuple

    params: np.ndarray = None

    def sample(self, times):
        return _sample(np.asarray(times, dtype=float), *self.steps)


def flight_parameters(orbit: MarsPhobosOrbit, options: ProbeOptions, drag: bool) -> np.ndarray:
    """Return the array the compiled flight reads: orbit.packed, then the A_* block.

    `drag`: whether the air acts in this leg (the atmosphere's top is the entry interface).
    """
    o = options
    params = np.zeros(N_AERO)
    params[:A_RADIUS] = orbit.packed
    params[A_RADIUS], params[A_J2] = o.mars_radius, o.j2 * o.j2_radius * o.j2_radius
    params[A_DRAG] = 1.0 if drag else 0.0
    params[A_DENSITY], params[A_SCALE_HEIGHT] = o.surface_density, o.scale_height
    params[A_OMEGA], params[A_BETA] = o.rotation_rate, o.ballistic_coefficient
    params[A_LIFT], params[A_TOP] = o.lift_to_drag, o.mars_radius + o.entry_interface_altitude
    params[A_NOSE], params[A_HEAT] = o.nose_radius, atm.SUTTON_GRAVES_MARS
    return params


def _leg(orbit, t0, z0, options, active, terminal, drag=False) -> _Leg:
    """One solver run; in the air (`drag`) the entry interface, a re-entry, lies 1 m higher.

    So that the crossing the leg starts on does not count.
    """
    o = options
    atol = np.full(5, o.atol)
    radii = np.empty(N_EVENTS - 1)          # of the three surfaces, indexed by their kind
    radii[MARS_SURFACE], radii[PHOBOS_SURFACE] = o.mars_radius, o.phobos_radius
    radii[ENTRY_INTERFACE] = o.mars_radius + o.entry_interface_altitude + (1.0 if drag else 0.0)
    params = flight_parameters(orbit, o, drag)
    status, t_end, z_end, found, *steps = _fly(
        float(t0), np.array(z0, dtype=float), float(o.max_time), params, o.rtol, atol,
        radii, np.array(active), np.array(terminal))
    if status != ACCEPTED:
        raise IntegrationError(f'probe flight failed at t = {t_end:.6g} s: '
                               + ('step size collapsed' if status == STEP_TOO_SMALL
                                  else 'non-finite state'))
    events = [[] for _ in range(N_EVENTS)]
    for row in found:
        event = FlightEvent(EventKind(int(row[_ROW_KIND])), float(row[_ROW_T]),
                            row[_ROW_Z:].copy())
        events[event.kind].append(event)
    return _Leg(float(t0), float(t_end), z_end, events, tuple(steps[:-1]), params)


def _mars_distance(orbit, z):
    r = orbit.kinematics(z[0])[0]
    return math.hypot(z[1] + orbit.mu * r, z[2])


def osculating_apsides(orbit: MarsPhobosOrbit, z) -> tuple[float, float]:
    """Periapsis and apoapsis radii (m) of the Mars-centred two-body orbit through state z.

    The apoapsis of an open orbit (eccentricity at least 1) is infinite.
    """
    r, rdot, _, fdot, _ = orbit.kinematics(z[0])
    x, y, vx, vy = to_mars_inertial(orbit.mu, z[0], r, rdot, fdot, *map(float, z[1:]))
    gm = orbit.gm_mars
    rad = math.hypot(x, y)
    h = x * vy - y * vx
    energy = 0.5 * (vx * vx + vy * vy) - gm / rad
    ecc = math.sqrt(max(0.0, 1.0 + 2.0 * energy * h * h / (gm * gm)))
    apoapsis = h * h / (gm * (1.0 - ecc)) if ecc < 1.0 else math.inf
    return h * h / (gm * (1.0 + ecc)), apoapsis


def osculating_periapsis(orbit: MarsPhobosOrbit, z) -> float:
    """Periapsis radius (m) of the Mars-centred two-body orbit through state z."""
    return osculating_apsides(orbit, z)[0]


def closed_above_the_air(orbit: MarsPhobosOrbit, options: ProbeOptions, periapsis) -> bool:
    """Tell whether a flight at its periapsis passage is on an orbit that stays above the air.

    The passage lies `CLOSED_ORBIT_MARGIN` above the entry interface, and the osculating Mars
    orbit there is closed with its apoapsis more than `CLOSED_ORBIT_HILL_RADII` of Phobos's Hill
    radius a (m2 / 3 m1)^(1/3) inside Phobos's periapsis a (1 - e). What keeps it there: above
    the interface no air, J2 in the equatorial plane a central force (the rosette keeps its
    periapsis radius), so only Phobos's pull, a 1e-4 part of Mars's at ten Hill radii, moves the
    periapsis: by 4 to 21 m in 2 days on the releases of docs/model.md "Entry, descent and
    landing".
    """
    top = options.mars_radius + options.entry_interface_altitude
    _, apoapsis = osculating_apsides(orbit, periapsis.z)
    hill = orbit.semi_major_axis * (orbit.gm_phobos / (3.0 * orbit.gm_mars)) ** (1.0 / 3.0)
    inner = orbit.semi_major_axis * (1.0 - orbit.eccentricity) - CLOSED_ORBIT_HILL_RADII * hill
    return _mars_distance(orbit, periapsis.z) > top + CLOSED_ORBIT_MARGIN and apoapsis < inner


def propagate(orbit: MarsPhobosOrbit, z0, options: ProbeOptions = ProbeOptions(),
              stop_at_periapsis: bool = False, stop_at_reentry: bool = False,
              describe: bool = True) -> ProbeFlight:
    """Fly the probe from z0 = (f, x, y, vx, vy) at t = 0 until an end event.

    Outcomes: mars_impact, phobos_impact; without an atmosphere entry_interface (crossed, with a
    two-body periapsis above the surface) or orbit (at the time limit); with one, orbit (at the
    first periapsis when `closed_above_the_air`, else never below the atmosphere's top, the
    entry interface, within the time limit) or time_limit (in
    or through the air, still aloft at the limit), or with `stop_at_reentry` reentry (out of the
    air and in again). Without `describe` only the outcome and its time are worked out.
    """
    o = options
    terminal = [True, True, True, stop_at_periapsis]
    top = o.mars_radius + o.entry_interface_altitude
    in_air = o.atmosphere and _mars_distance(orbit, z0) < top
    if in_air:          # released inside the air (tests): no entry, drag from the start
        legs = [_leg(orbit, 0.0, z0, o, [True, True, stop_at_reentry, True], terminal,
                     drag=True)]
    elif o.atmosphere:
        # to the first event: a first periapsis above the air on a closed orbit ends the flight
        legs = [_leg(orbit, 0.0, z0, o, [True] * 4, [True] * 4)]
        ended = legs[0].events[PERIAPSIS]
        if ended and not (stop_at_periapsis or closed_above_the_air(orbit, o, ended[0])):
            legs = [_leg(orbit, 0.0, z0, o, [True] * 4, terminal)]
    else:
        legs = [_leg(orbit, 0.0, z0, o, [True] * 4, terminal)]
    ei = [] if in_air else legs[0].events[ENTRY_INTERFACE]
    in_air = in_air or bool(ei and o.atmosphere)
    if ei and o.atmosphere:
        # through the air until the ground, Phobos or the time limit (a skip-out flies on)
        legs.append(_leg(orbit, ei[0].t, ei[0].z, o, [True, True, stop_at_reentry, True],
                         terminal, drag=True))
    elif ei and osculating_periapsis(orbit, ei[0].z) < o.mars_radius:
        # at the entry interface the flight ends unless its two-body periapsis lies below the
        # surface: then it goes on (no atmosphere is modelled) to the impact point
        legs.append(_leg(orbit, ei[0].t, ei[0].z, o, [True, True, False, True], terminal))
    last = legs[-1]
    impact, phobos = last.events[MARS_SURFACE], last.events[PHOBOS_SURFACE]
    if impact:
        outcome, tof = 'mars_impact', impact[0].t
    elif phobos:
        outcome, tof = 'phobos_impact', phobos[0].t
    elif in_air and last.events[ENTRY_INTERFACE]:
        outcome, tof = 'reentry', last.t_end
    elif in_air:
        outcome, tof = 'time_limit', last.t_end
    elif ei:
        outcome, tof = 'entry_interface', ei[0].t
    else:
        outcome, tof = 'orbit', last.t_end
    if not describe:
        return ProbeFlight(outcome, float(tof), math.nan, '', ei[0].t if ei else None,
                           np.empty(0), np.empty((0, 4)), np.empty((0, 4)))
    periapses = [event for leg in legs for event in leg.events[PERIAPSIS]]
    if periapses:
        peri_radius = min(_mars_distance(orbit, event.z) for event in periapses)
        source = 'trajectory'
    elif in_air:
        peri_radius = osculating_periapsis(orbit, ei[0].z if ei else z0)   # the entry's aim
        source = 'osculating'
    else:
        peri_radius = osculating_periapsis(orbit, last.z_end)
        source = 'osculating'
    if len(legs) == 1:
        times = np.linspace(0.0, last.t_end, o.samples)
        states = legs[0].sample(times)
        table = _table(states, legs[0].params)
    else:
        # in the air, half the samples: the descent lasts minutes of a flight of hours
        half = o.samples // 2 if o.atmosphere else 0
        times = np.linspace(0.0, last.t_end, o.samples - half)
        if half:
            times = np.concatenate((np.linspace(0.0, legs[1].t0, o.samples - half,
                                                endpoint=False),
                                    np.linspace(legs[1].t0, last.t_end, half)))
        split = times <= legs[1].t0
        states = np.vstack((legs[0].sample(times[split]), legs[1].sample(times[~split])))
        table = np.vstack((_table(states[split], legs[0].params),
                           _table(states[~split], legs[1].params)))
    inertial = _inertial(states, orbit.packed)
    flight = ProbeFlight(outcome, float(tof), float(peri_radius) - o.mars_radius, source,
                         ei[0].t if ei else None, times, states[:, 1:], inertial, table,
                         periapses=periapses)
    flight.descent = _descent(o, legs, flight, impact[0] if impact else None)
    return flight


def _descent(o: ProbeOptions, legs: list, flight: ProbeFlight, impact) -> dict:
    """Return the summary's entry, loads and impact of a flight (None where they did not happen).

    Longitudes are Mars-fixed, east positive, from the meridian below the release point;
    downrange is R times the longitude travelled (not wrapped), km. Speeds are relative to the
    air (the ground), angles below the local horizontal negative.
    """
    lam = np.unwrap(flight.table[:, 7])

    def place(event, params):
        row = np.empty(8)
        _state_row(event.z, params, row)
        near = np.interp(event.t, flight.t, lam)
        angle = row[7] + 2.0 * math.pi * round((near - row[7]) / (2.0 * math.pi))
        lon = angle - lam[0] - o.rotation_rate * event.t
        return {'t_s': float(event.t), 'speed_mps': float(row[1]),
                'flight_path_angle_deg': math.degrees(row[2]),
                'longitude_deg': math.degrees((lon + math.pi) % (2.0 * math.pi) - math.pi),
                'downrange_km': lon * o.mars_radius / 1e3}

    ei = legs[0].events[ENTRY_INTERFACE]
    block = {'entry': place(ei[0], legs[0].params) if ei else None,
             'impact': place(impact, legs[-1].params) if impact else None}
    loads = dict.fromkeys(LOAD_KEYS)
    if o.atmosphere and legs[-1].params[A_DRAG] != 0.0:
        leg = legs[-1]
        peak, t_peak, h_peak, heat, t_heat, load, pressure = _loads(
            *leg.steps, leg.params, _GAUSS_NODES, _GAUSS_WEIGHTS)
        loads.update(peak_deceleration_mps2=peak,
                     peak_deceleration_g=peak / atm.STANDARD_GRAVITY,
                     peak_deceleration_t_s=t_peak, peak_deceleration_altitude_km=h_peak / 1e3,
                     peak_heat_flux_W_per_m2=heat, peak_heat_flux_t_s=t_heat,
                     heat_load_J_per_m2=load, peak_dynamic_pressure_Pa=pressure)
        if impact:
            g = leg.params[P_GM_MARS] / o.mars_radius ** 2
            block['impact']['terminal_speed_mps'] = math.sqrt(
                2.0 * o.ballistic_coefficient * g / o.surface_density)
    block.update({k: (None if v is None or not math.isfinite(v) else float(v))
                  for k, v in loads.items()})
    return block


LOAD_KEYS = ('peak_deceleration_mps2', 'peak_deceleration_g', 'peak_deceleration_t_s',
             'peak_deceleration_altitude_km', 'peak_heat_flux_W_per_m2', 'peak_heat_flux_t_s',
             'heat_load_J_per_m2', 'peak_dynamic_pressure_Pa')
PLACE_KEYS = ('t_s', 'speed_mps', 'flight_path_angle_deg', 'longitude_deg', 'downrange_km',
              'terminal_speed_mps')


def flat_descent(summary: dict) -> dict:
    """Return the descent of a probe summary as flat keys (entry_t_s, impact_speed_mps, ...)."""
    flat = {k: summary.get(k) for k in LOAD_KEYS}
    for block in ('entry', 'impact'):
        for key, value in (summary.get(block) or {}).items():
            flat[f'{block}_{key}'] = value
    return flat


def descent_from_flat(values: dict) -> dict:
    """Return `flat_descent`'s block nested again (text values, as a DiagnosticStatus has)."""
    def number(text):
        return None if text in (None, 'None', 'nan') else float(text)

    block = {k: number(values.get(k)) for k in LOAD_KEYS}
    for name in ('entry', 'impact'):
        place = {k: number(values[f'{name}_{k}']) for k in PLACE_KEYS
                 if f'{name}_{k}' in values}
        block[name] = place or None
    return block


@njit(cache=True)
def _inertial(states, params):
    """Rows (f, x, y, vx, vy) to Mars-centred inertial (x, y, vx, vy)."""
    out = np.empty((states.shape[0], 4))
    for k in range(states.shape[0]):
        f = states[k, 0]
        r, rdot, _, fdot, _ = packed_kinematics(params, f)
        out[k] = to_mars_inertial(params[P_MU], f, r, rdot, fdot, states[k, 1], states[k, 2],
                                  states[k, 3], states[k, 4])
    return out


def rest_release_state(orbit: MarsPhobosOrbit, f: float, anchor_radius: float,
                       length: float) -> np.ndarray:
    """Paper eq. (36): on the primary line, `length` below the anchor, at rest in the frame."""
    r = orbit.kinematics(f)[0]
    return np.array((f, orbit.nu * r - anchor_radius - length, 0.0, 0.0, 0.0))


def rebase(source: MarsPhobosOrbit, target: MarsPhobosOrbit, z) -> np.ndarray:
    """Carry a state into another orbit model.

    Keeping its position and velocity relative to Phobos in the rotating frame (so a release from
    the elliptic elevator can fly in the circular problem, where Phobos sits at nu a).
    """
    f, x, y, vx, vy = z
    r, rdot = source.kinematics(f)[:2]
    r_new, rdot_new = target.kinematics(f)[:2]
    return np.array((f, x - source.nu * r + target.nu * r_new, y,
                     vx - source.nu * rdot + target.nu * rdot_new, vy))


@lru_cache(maxsize=64)
def shortest_release_length(orbit: MarsPhobosOrbit, anchor_radius: float, station_height: float,
                            target_radius: float, low: float, high: float,
                            options: ProbeOptions = ProbeOptions(), f: float = 0.0) -> float:
    """Shortest l2 (m) whose rest release has its first periapsis at `target_radius`.

    The rest release (eq. 36) from l1 + l2 below the anchor; `target_radius` from Mars's centre;
    Brent's method on [low, high]. Kept per process for the same arguments: a sweep of release
    lengths asks the same question each run.
    """
    # a point Mars; with J2 (singular at the centre) a floor at half the radius, whose flights
    # miss the target by far
    floor, above = (1.0, 0.0) if options.j2 == 0.0 else (0.5 * options.mars_radius, 1.0)
    point_mars = replace(options, mars_radius=floor, entry_interface_altitude=above, samples=2,
                         atmosphere=False)          # J2, if any, with its own radius

    def miss(length):
        z0 = rest_release_state(orbit, f, anchor_radius, station_height + length)
        flight = propagate(orbit, z0, point_mars, stop_at_periapsis=True)
        return flight.periapsis_altitude + floor - target_radius

    return brentq(miss, low, high, xtol=1.0, rtol=1e-12)


@lru_cache(maxsize=64)
def shortest_landing_release_length(orbit: MarsPhobosOrbit, anchor_radius: float,
                                    station_height: float, low: float, high: float,
                                    options: ProbeOptions, f: float = 0.0) -> float:
    """Shortest l2 (m) whose rest release lands directly (on its first pass through the air).

    Bisection to 1 m on [low, high]: `low` a release that does not land (its periapsis at the
    atmosphere's top), `high` one that does (its periapsis on the surface). Drag only lowers
    the path, so the releases between land from some length on. A release that leaves the air
    again and lands on a later pass (aerobraking) does not count.
    """
    def lands(length):
        z0 = rest_release_state(orbit, f, anchor_radius, station_height + length)
        flight = propagate(orbit, z0, options, stop_at_reentry=True, describe=False)
        return flight.outcome == 'mars_impact'

    while high - low > 1.0:
        middle = 0.5 * (low + high)
        if lands(middle):
            high = middle
        else:
            low = middle
    return high
