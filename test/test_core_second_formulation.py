"""Main (rotating-frame, angles) model against an independent inertial Cartesian oracle.

`cartesian_reference` integrates the two masses in inertial barycentric Cartesian coordinates
with Lagrange-multiplier tensions and an analytic Kepler orbit; here it is run side by side with
`elevator_dynamics.rhs` over three Phobos orbits while the reel laws go through all their
phases, and the angles, rates and tensions are compared at ~200 instants.
"""

import functools
import math

import cartesian_reference as ref
import numpy as np
from phobos_elevator_ros.core.elevator_dynamics import Elevator, rhs, tensions
from phobos_elevator_ros.core.orbit import MarsPhobosOrbit
from phobos_elevator_ros.core.reel_law import ComplementLength, ConstantLength, ThreePhaseReel
import pytest
from scipy.integrate import solve_ivp

ORBIT = MarsPhobosOrbit()           # real eccentricity 0.0151
WINDOW = 3.0 * ORBIT.period         # three Phobos orbits, ~82,700 s
ANCHOR_RADIUS = 13000.0             # m

# Tolerances. Both models agree to ~1e-9 rad / ~1e-9 relative when the main model is run at
# rtol=1e-13 (measured); what is left at the prescribed rtol=1e-11 is the main model's own
# global integration error, at most ~2e-7 rad (the reel-in case, where th2 swings up to ~1 rad).
# A wrong or missing physical term (e.g. the Euler term, ~e ~ 1e-2 of the frame terms) would
# show up at >= 1e-4, so these bounds keep a margin of ~5x over the noise and >100x below a bug.
ANGLE_TOL = 1e-6          # rad, absolute on th1, th2
RATE_TOL = 1e-5           # relative to max |th_i'| over the run
TENSION_TOL = 1e-5        # relative to max |T_i| over the run
# The main model integrates f; Kepler's equation gives it directly (measured ~2e-14 rad).
ANOMALY_TOL = 1e-9        # rad
# The reference's constraint drift with Baumgarte stabilisation (measured <= 2e-9).
CONSTRAINT_TOL = 1e-8     # relative to l_i


def _classical():
    """Case 1: 10 kg climber on segment 1, 100 kg station, constant total length 100 km."""
    reel = ThreePhaseReel(start=1000.0, target=60000.0, speed=1.0, ramp_time=200.0, t0=3000.0)
    el = Elevator(ORBIT, ANCHOR_RADIUS, 10.0, 100.0, reel, ComplementLength(100000.0, reel))
    return el, reel, 0.0


def _hover_out():
    """Case 2: 100 kg station on a fixed 10 km segment, 10 kg end-mass reeled out."""
    reel = ThreePhaseReel(start=2000.0, target=60000.0, speed=1.0, ramp_time=200.0, t0=5000.0)
    el = Elevator(ORBIT, ANCHOR_RADIUS, 100.0, 10.0, ConstantLength(10000.0), reel)
    return el, reel, 0.3


def _hover_in():
    """Case 3: as case 2, end-mass reeled in from 60 km to 5 km (libration grows to ~1 rad)."""
    reel = ThreePhaseReel(start=60000.0, target=5000.0, speed=1.0, ramp_time=200.0, t0=5000.0)
    el = Elevator(ORBIT, ANCHOR_RADIUS, 100.0, 10.0, ConstantLength(10000.0), reel)
    return el, reel, 2.0


# With ramp_time = 200 s the reel's peak acceleration pi V / (2 t_v) ~ 7.9e-3 m/s^2 exceeds the
# net tidal pull on the 10 kg end-mass (~2.5e-3 m/s^2 at 2 km), so in the hovering cases T2 goes
# briefly negative (~ -0.06 N) in the reel-out acceleration and reel-in braking ramps. Both models
# treat the segments as rigid bilateral constraints, so that is still an exact equation check.
CASES = {'classical': _classical, 'hover_reel_out': _hover_out, 'hover_reel_in': _hover_in}
TH1_0, TH2_0 = 0.1, -0.1


def _sample_times(reel):
    """~200 instants: uniform over the window plus clusters around each reel phase boundary."""
    times = list(np.linspace(0.0, WINDOW, 172))
    for boundary in reel.phase_boundaries:
        times.extend(boundary + dt for dt in (-50.0, -5.0, -0.5, 0.5, 5.0, 50.0, 120.0))
    return np.unique(np.clip(times, 0.0, WINDOW))


@functools.lru_cache(maxsize=None)
def _run(name):
    """Integrate both models for a case; return (times, main, reference, ref states, el, f0)."""
    el, reel, f0 = CASES[name]()
    t_eval = _sample_times(reel)
    main = solve_ivp(rhs, (0.0, WINDOW), [f0, TH1_0, TH2_0, 0.0, 0.0], args=(el,),
                     method='DOP853', rtol=1e-11, atol=1e-12, t_eval=t_eval)
    assert main.success, main.message
    y0 = ref.initial_state(el, 0.0, f0, TH1_0, TH2_0, 0.0, 0.0)
    other = ref.integrate(el, f0, y0, (0.0, WINDOW), t_eval)
    main_out = np.array([(main.y[1, k], main.y[2, k], main.y[3, k], main.y[4, k],
                          *tensions(t, main.y[:, k], el)) for k, t in enumerate(t_eval)])
    ref_out = np.array([ref.to_angles(el, f0, t, other.y[:, k]) for k, t in enumerate(t_eval)])
    return t_eval, main, main_out, ref_out, other, el, f0


def _angle_diff(a, b):
    return np.abs(np.remainder(a - b + math.pi, 2.0 * math.pi) - math.pi)


@pytest.mark.parametrize('name', sorted(CASES))
def test_reel_manoeuvre_inside_window(name):
    """All four phase boundaries of the reel law fall inside the compared window."""
    _, reel, _ = CASES[name]()
    assert 0.0 < reel.phase_boundaries[0] and reel.phase_boundaries[-1] < WINDOW - 1000.0


@pytest.mark.parametrize('name', sorted(CASES))
def test_angles_agree(name):
    """th1, th2 of the main model match the inertial Cartesian reference."""
    _, _, main_out, ref_out, _, _, _ = _run(name)
    for i in (0, 1):
        err = np.max(_angle_diff(main_out[:, i], ref_out[:, i]))
        assert err < ANGLE_TOL, f'th{i + 1}: max |diff| = {err:.3e} rad'


@pytest.mark.parametrize('name', sorted(CASES))
def test_rates_agree(name):
    """th1', th2' of the main model match the reference (relative to their max)."""
    _, _, main_out, ref_out, _, _, _ = _run(name)
    for i in (2, 3):
        scale = np.max(np.abs(main_out[:, i]))
        err = np.max(np.abs(main_out[:, i] - ref_out[:, i])) / scale
        assert err < RATE_TOL, f'w{i - 1}: max |diff| / max |w| = {err:.3e}'


@pytest.mark.parametrize('name', sorted(CASES))
def test_tensions_agree(name):
    """T1, T2 of the main model match the reference's Lagrange multipliers."""
    _, _, main_out, ref_out, _, _, _ = _run(name)
    for i in (4, 5):
        scale = np.max(np.abs(main_out[:, i]))
        err = np.max(np.abs(main_out[:, i] - ref_out[:, i])) / scale
        assert err < TENSION_TOL, f'T{i - 3}: max |diff| / max |T| = {err:.3e}'


@pytest.mark.parametrize('name', sorted(CASES))
def test_true_anomaly_agrees_with_kepler(name):
    """The main model's integrated f equals the solution of Kepler's equation."""
    t_eval, main, _, _, _, el, f0 = _run(name)
    kep = ref.KeplerOrbit(el.orbit, f0)
    err = max(abs(main.y[0, k] - kep.true_anomaly(t)) for k, t in enumerate(t_eval))
    assert err < ANOMALY_TOL


@pytest.mark.parametrize('name', sorted(CASES))
def test_reference_keeps_constraints(name):
    """| |P1 - A| - l1 | / l1 and | |P2 - P1| - l2 | / l2 stay below 1e-8 over the run."""
    t_eval, _, _, _, other, el, f0 = _run(name)
    errs = np.array([ref.constraint_errors(el, f0, t, other.y[:, k])
                     for k, t in enumerate(t_eval)])
    assert np.max(np.abs(errs)) < CONSTRAINT_TOL


def test_reference_orbit_is_keplerian():
    """The orbit obeys d'' = -GM d / |d|^3, r = p / (1 + e cos f), f(0) = f0, f = arg d."""
    f0 = 2.5
    kep = ref.KeplerOrbit(ORBIT, f0)
    gm = ORBIT.gm_mars + ORBIT.gm_phobos
    p = ORBIT.semi_major_axis * (1.0 - ORBIT.eccentricity ** 2)
    assert abs(kep.true_anomaly(0.0) - f0) < 1e-13
    for t in np.linspace(0.0, WINDOW, 37):
        d, _, ddd = kep.relative(t)
        r = math.hypot(*d)
        f = kep.true_anomaly(t)
        assert abs(r - p / (1.0 + ORBIT.eccentricity * math.cos(f))) < 1e-12 * r
        assert _angle_diff(math.atan2(d[1], d[0]), f) < 1e-13
        for k in (0, 1):
            assert abs(ddd[k] + gm * d[k] / r ** 3) < 1e-12 * gm / r ** 2


def test_reference_anchor_derivatives():
    """A' and A'' match central differences of A and A' (h = 1 s, error ~1e-8 relative)."""
    kep = ref.KeplerOrbit(ORBIT, 0.7)
    h = 1.0
    for t in np.linspace(1.0, WINDOW, 11):
        (a, va, aa), lo, hi = (kep.anchor(t + dt, ANCHOR_RADIUS) for dt in (0.0, -h, h))
        for k in (0, 1):
            assert abs((hi[0][k] - lo[0][k]) / (2 * h) - va[k]) < 1e-7 * math.hypot(*va)
            assert abs((hi[1][k] - lo[1][k]) / (2 * h) - aa[k]) < 1e-7 * math.hypot(*aa)


def test_reference_state_round_trip():
    """Converting initial_state back with to_angles returns the angles and rates."""
    el, _, _ = _classical()
    for t0, f0 in ((0.0, 0.3), (4000.0, -1.2)):
        state = ref.initial_state(el, t0, f0, 0.2, -0.3, 1e-4, -2e-4)
        th1, th2, w1, w2, _, _ = ref.to_angles(el, f0, t0, state)
        assert abs(th1 - 0.2) < 1e-11 and abs(th2 + 0.3) < 1e-11
        assert abs(w1 - 1e-4) < 1e-12 and abs(w2 + 2e-4) < 1e-12
