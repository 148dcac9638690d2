"""The project's own checks of the rigid model.

Measurements against analytic values and an independent formulation, each computed once per
process.
"""

from functools import cache
import math

import numpy as np
from phobos_elevator_ros.core.control.reel_law import (
    ComplementLength,
    ConstantLength,
    ThreePhaseReel,
)
from phobos_elevator_ros.core.environment import constants
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.probe.propagator import ProbeOptions, propagate, rest_release_state
from phobos_elevator_ros.core.rigid import adiabatic
from phobos_elevator_ros.core.rigid.dynamics import Elevator, evaluate, rhs, tensions
from phobos_elevator_ros.core.rigid.energy import jacobi_energy
from phobos_elevator_ros.core.rigid.integrator import ElevatorIntegrator, SolverOptions
from phobos_elevator_ros.core.rigid.libration import l1_position
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from . import cartesian_reference as ref

CIRCULAR = MarsPhobosOrbit(eccentricity=0.0)
ANCHOR = constants.PHOBOS_LONG_SEMI_AXIS
STATION = 10e3                       # hovering station height above the anchor, m


def station_x(orbit: MarsPhobosOrbit = CIRCULAR, height: float = STATION) -> float:
    """Barycentric x of a station `height` above the anchor (circular problem), m."""
    return orbit.nu * orbit.semi_major_axis - ANCHOR - height


# -- Jacobi integral and the reel's work (circular problem) ------------------------------------
@cache
def jacobi_drift() -> dict:
    """Constant lengths 30 + 70 km, 10 orbits.

    The drift of H relative to |H| and to the swing's own energy (H above the same lengths at rest
    on the primary line).
    """
    el = Elevator(CIRCULAR, ANCHOR, 10.0, 100.0, ConstantLength(30e3), ConstantLength(70e3))
    y0 = np.array((0.0, 0.1, -0.1, 0.0, 0.0))
    span = 10.0 * CIRCULAR.period
    sol = solve_ivp(rhs, (0.0, span), y0, args=(el,), method='DOP853', rtol=1e-12, atol=1e-14,
                    dense_output=True)
    h0 = jacobi_energy(el, 0.0, y0)
    swing = h0 - jacobi_energy(el, 0.0, (0.0, 0.0, 0.0, 0.0, 0.0))
    drift = max(abs(jacobi_energy(el, t, sol.sol(t)) - h0) for t in np.linspace(0.0, span, 400))
    return {'relative': drift / abs(h0), 'of_swing': drift / swing,
            'theta1_range': float(np.ptp(sol.y[1]))}


@cache
def reel_work_residual(configuration: str) -> dict:
    """dH/dt = -T1 l1' - T2 l2' integrated beside the motion.

    The largest residual of the balance over the manoeuvre and 5000 s after, relative to the reel's
    total work.
    """
    if configuration == 'classical':
        law = ThreePhaseReel(2e3, 40e3, 1.0, 300.0)
        el = Elevator(CIRCULAR, ANCHOR, 10.0, 100.0, law, ComplementLength(100e3, law))
    else:
        law = ThreePhaseReel(5e3, 60e3, 1.0, 2000.0)
        el = Elevator(CIRCULAR, ANCHOR, 100.0, 10.0, ConstantLength(STATION), law)

    def augmented(t, z):
        t1, t2 = tensions(t, z[:5], el)
        return np.append(rhs(t, z[:5], el), -(t1 * el.law1(t)[1] + t2 * el.law2(t)[1]))

    y0 = np.array((0.0, 0.1, -0.1, 0.0, 0.0))
    h0 = jacobi_energy(el, 0.0, y0)
    t_end = law.t_end + 5000.0
    sol = solve_ivp(augmented, (0.0, t_end), np.append(y0, 0.0), method='DOP853', rtol=1e-12,
                    atol=1e-14, dense_output=True)
    worst = max(abs(jacobi_energy(el, t, z[:5]) - h0 - z[5])
                for t in np.linspace(0.0, t_end, 200) for z in (sol.sol(t),))
    work = abs(sol.y[5, -1])
    return {'residual': worst / work, 'work_J': work}


# -- the inertial Cartesian formulation ---------------------------------------------------------
SECOND_WINDOW = 3.0 * MarsPhobosOrbit().period      # three Phobos orbits, ~82,700 s
SECOND_START = (0.1, -0.1)                          # th1, th2 at t = 0


def second_formulation_cases() -> dict:
    """Name -> (elevator, reel law, f0).

    A climber reeled, an end-mass reeled out and in, every phase of the law inside the window, e =
    0.0151.
    """
    orbit = MarsPhobosOrbit()
    climb = ThreePhaseReel(1000.0, 60000.0, 1.0, 200.0, 3000.0)
    out = ThreePhaseReel(2000.0, 60000.0, 1.0, 200.0, 5000.0)
    back = ThreePhaseReel(60000.0, 5000.0, 1.0, 200.0, 5000.0)
    return {
        'classical': (Elevator(orbit, ANCHOR, 10.0, 100.0, climb,
                               ComplementLength(100000.0, climb)), climb, 0.0),
        'hover_reel_in': (Elevator(orbit, ANCHOR, 100.0, 10.0, ConstantLength(STATION), back),
                          back, 2.0),
        'hover_reel_out': (Elevator(orbit, ANCHOR, 100.0, 10.0, ConstantLength(STATION), out),
                           out, 0.3),
    }


def second_formulation_times(law: ThreePhaseReel) -> np.ndarray:
    """~200 instants: uniform over the window plus clusters around each phase boundary."""
    times = list(np.linspace(0.0, SECOND_WINDOW, 172))
    for boundary in law.phase_boundaries:
        times.extend(boundary + dt for dt in (-50.0, -5.0, -0.5, 0.5, 5.0, 50.0, 120.0))
    return np.unique(np.clip(times, 0.0, SECOND_WINDOW))


@cache
def second_formulation(name: str) -> dict:
    """Both formulations of one case side by side.

    The sample times, the main model's solution, its (th1, th2, th1', th2', T1, T2) and the
    reference's, and the reference's Cartesian states.
    """
    el, law, f0 = second_formulation_cases()[name]
    times = second_formulation_times(law)
    main = solve_ivp(rhs, (0.0, SECOND_WINDOW), [f0, *SECOND_START, 0.0, 0.0], args=(el,),
                     method='DOP853', rtol=1e-11, atol=1e-12, t_eval=times)
    y0 = ref.initial_state(el, 0.0, f0, *SECOND_START, 0.0, 0.0)
    other = ref.integrate(el, f0, y0, (0.0, SECOND_WINDOW), times)
    main_out = np.array([(*main.y[1:, k], *tensions(t, main.y[:, k], el))
                         for k, t in enumerate(times)])
    ref_out = np.array([ref.to_angles(el, f0, t, other.y[:, k]) for k, t in enumerate(times)])
    return {'t': times, 'main': main, 'main_out': main_out, 'ref_out': ref_out,
            'reference': other}


def angle_difference(a, b):
    """Return |a - b| wrapped into [0, pi]."""
    return np.abs(np.remainder(np.asarray(a) - b + math.pi, 2.0 * math.pi) - math.pi)


def second_formulation_errors() -> dict:
    """Largest differences over the three cases.

    Angles (rad), rates and tensions (relative to the largest |value| of the run).
    """
    errors = {'angle': 0.0, 'rate': 0.0, 'tension': 0.0}
    for name in second_formulation_cases():
        a, b = second_formulation(name)['main_out'], second_formulation(name)['ref_out']
        for i in (0, 1):
            errors['angle'] = max(errors['angle'], float(angle_difference(a[:, i], b[:, i]).max()))
        for key, cols in (('rate', (2, 3)), ('tension', (4, 5))):
            for i in cols:
                scale = np.abs(a[:, i]).max()
                errors[key] = max(errors[key], float(np.abs(a[:, i] - b[:, i]).max() / scale))
    return errors


# -- small swings and eq. (64) ------------------------------------------------------------------
def printed_omega(l2: float) -> float:
    """omega(l) of eq. (64) as printed: (b - nu a - l)^3 without the absolute value."""
    a, mu, nu = CIRCULAR.semi_major_axis, CIRCULAR.mu, CIRCULAR.nu
    b = station_x()
    pull = (CIRCULAR.gm_mars * (b + mu * a) / (b + mu * a - l2) ** 3
            + CIRCULAR.gm_phobos * (b - nu * a) / (b - nu * a - l2) ** 3
            - b * CIRCULAR.mean_motion ** 2)
    return math.sqrt(pull / l2)


def corrected_omega(l2: float) -> float:
    return adiabatic.omega(CIRCULAR, station_x(), l2)


@cache
def swing_frequency(l2: float) -> float:
    """Mean angular frequency of theta2's upward zero crossings over ten periods, rad/s.

    A 1e-3 rad swing, end-mass 1 kg below a 1e6 kg station (m2/m1 = 1e-6), fixed lengths.
    """
    el = Elevator(CIRCULAR, ANCHOR, 1e6, 1.0, ConstantLength(STATION), ConstantLength(l2))
    span = 10.5 * 2.0 * math.pi / corrected_omega(l2)
    sol = solve_ivp(rhs, (0.0, span), (0.0, 0.0, 1e-3, 0.0, 0.0), args=(el,), method='DOP853',
                    rtol=1e-11, atol=1e-14, dense_output=True)
    t = np.linspace(0.0, span, 20001)
    th = sol.sol(t)[2]
    up = np.where((th[:-1] < 0.0) & (th[1:] >= 0.0))[0]
    crossings = t[up] - th[up] * (t[up + 1] - t[up]) / (th[up + 1] - th[up])
    return 2.0 * math.pi / float(np.mean(np.diff(crossings)))


def station_swing_frequency() -> float:
    """Small-swing frequency of the station on its 10 km segment about the anchor.

    The end-mass negligible: eq. (64)'s bracket with the pivot at the anchor, rad/s.
    """
    return adiabatic.omega(CIRCULAR, station_x(height=0.0), STATION)


def resonant_length() -> float:
    """Return the end segment's length whose eq. (64) frequency equals the station's own, m."""
    target = station_swing_frequency()
    return brentq(lambda l2: corrected_omega(l2) - target, 1e3, 1e6, xtol=1.0)


# -- the adiabatic invariant under section 5.2's assumptions ------------------------------------
@cache
def adiabatic_invariant(start: float, target: float, station_mass: float = 1e4) -> dict:
    """A^2 l^2 omega over the constant-speed phase of a reeling at 0.5 m/s.

    Circular, 1 kg end-mass, station at rest, th2 = 0.05, leaving 2e4 s at either end: its spread
    (max - min) / mean, the ratio of the largest to the smallest amplitude, the shortest
    length l_s in the window and the adiabaticity V / (l_s omega(l_s)) there.
    """
    speed = 0.5
    law = ThreePhaseReel(start, target, speed, 200.0)
    el = Elevator(CIRCULAR, ANCHOR, station_mass, 1.0, ConstantLength(STATION), law)
    integrator = ElevatorIntegrator(el, 0.0, (0.0, 0.0, 0.05, 0.0, 0.0), SolverOptions())
    integrator.advance(law.t_end)
    t, length, amp = adiabatic.envelope(integrator.log.extrema[1])
    product = amp ** 2 * length ** 2 * np.array([corrected_omega(x) for x in length])
    _, t1, t2, _ = law.phase_boundaries
    steady = (t > t1 + 2e4) & (t < t2 - 2e4)
    j, a = product[steady], amp[steady]
    shortest = float(length[steady].min())
    return {'spread': float((j.max() - j.min()) / j.mean()),
            'amplitude_ratio': float(max(a[0] / a[-1], a[-1] / a[0])),
            'shortest_m': shortest,
            'epsilon': speed / (shortest * corrected_omega(shortest))}


# -- statics, L1, the probe ---------------------------------------------------------------------
STATICS_CASES = ((50e3, 50e3, 10.0, 100.0), (10e3, 1.5e6, 100.0, 10.0),
                 (100.0, 99_900.0, 10.0, 100.0))       # (l1, l2, m1, m2)


def net_pull_by_hand(x: float) -> float:
    """Mars's pull minus Phobos's minus the centrifugal, per kg, towards Mars.

    At barycentric x on the primary line; n^2 = (GM1 + GM2) / a^3 written out.
    """
    a, gm = constants.PHOBOS_SEMI_MAJOR_AXIS, constants.GM_MARS + constants.GM_PHOBOS
    mu = constants.GM_PHOBOS / gm
    return (constants.GM_MARS / (x + mu * a) ** 2
            - constants.GM_PHOBOS / ((1.0 - mu) * a - x) ** 2 - gm / a ** 3 * x)


def statics_error() -> float:
    """Largest relative difference of T1, T2 at rest from the net pull beyond each segment.

    On the primary line, over STATICS_CASES.
    """
    worst = 0.0
    for l1, l2, m1, m2 in STATICS_CASES:
        el = Elevator(CIRCULAR, ANCHOR, m1, m2, ConstantLength(l1), ConstantLength(l2))
        t1, t2 = evaluate(0.0, (0.0, 0.0, 0.0, 0.0, 0.0), el)[2:4]
        x1 = station_x(height=l1)
        expected2 = m2 * net_pull_by_hand(x1 - l2)
        expected1 = expected2 + m1 * net_pull_by_hand(x1)
        worst = max(worst, abs(t1 / expected1 - 1.0), abs(t2 / expected2 - 1.0))
    return worst


def l1_balance() -> float:
    """Relative residual of the balance n^2 x + GM2 / (nu a - x)^2 = GM1 / (x + mu a)^2 at L1."""
    orbit = MarsPhobosOrbit()
    a, x = orbit.semi_major_axis, l1_position(orbit)
    mars = orbit.gm_mars / (x + orbit.mu * a) ** 2
    phobos = orbit.gm_phobos / (orbit.nu * a - x) ** 2
    return abs((orbit.mean_motion ** 2 * x + phobos) / mars - 1.0)


def vis_viva_periapsis(radius: float) -> float:
    """Two-body periapsis radius about Mars after a release at `radius` with the frame's speed n r.

    The release point is the apoapsis, r_p = h^2 / (GM (1 + e)), e = 1 - r v^2 / GM.
    """
    gm = constants.GM_MARS
    v = CIRCULAR.mean_motion * radius
    h = radius * v
    return h * h / (gm * (1.0 + abs(1.0 - radius * v * v / gm)))


@cache
def probe_periapsis_error(l2: float) -> float:
    """Return the rest release (eq. 36) from l1 = 10 km + l2 in the circular problem.

    The flown periapsis radius minus the vis-viva one, m.
    """
    z0 = rest_release_state(CIRCULAR, 0.0, ANCHOR, STATION + l2)
    flight = propagate(CIRCULAR, z0, ProbeOptions(max_time=12 * 3600.0))
    if flight.periapsis_source != 'trajectory':
        raise ValueError(f'l2 = {l2:g} m: the flight passed no periapsis')
    radius = z0[1] + CIRCULAR.mu * CIRCULAR.semi_major_axis
    return flight.periapsis_altitude + constants.MARS_EQUATORIAL_RADIUS \
        - vis_viva_periapsis(radius)


# -- the reel law ------------------------------------------------------------------------------
BUILT_IN_LAWS = ((10.0, 99990.0, 0.5, 25.0), (99990.0, 10.0, 0.5, 25.0),
                 (10.0, 1.5e6, 0.5, 200.0), (250e3, 10.0, 0.5, 200.0))


def reel_law_errors() -> dict:
    """Over the four built-in three-phase laws.

    |l(t_f) - target| (m), and the largest jump of l (m) and l' (m/s) across a phase boundary, from
    1e-7 s either side.
    """
    end, jump_l, jump_v = 0.0, 0.0, 0.0
    for start, target, speed, ramp in BUILT_IN_LAWS:
        law = ThreePhaseReel(start, target, speed, ramp, t0=100.0)
        end = max(end, abs(law(law.t_end)[0] - target))
        for tb in law.phase_boundaries:
            before, after = law(tb - 1e-7), law(tb + 1e-7)
            jump_l = max(jump_l, abs(after[0] - before[0]))
            jump_v = max(jump_v, abs(after[1] - before[1]))
    return {'end': end, 'jump_l': jump_l, 'jump_v': jump_v}
