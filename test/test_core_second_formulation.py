"""The independent inertial Cartesian oracle beside the main (rotating-frame, angles) model.

`validation/cartesian_reference` integrates the two masses in inertial barycentric Cartesian
coordinates with Lagrange-multiplier tensions and an analytic Kepler orbit; `validation.measures`
runs it side by side with `elevator_dynamics.rhs` over three Phobos orbits while the reel laws
go through all their phases. Here: the oracle itself (its orbit, its constraints, its state
conversions) and the true anomaly; the angles, rates and tensions are figures of
docs/validation.md, asserted by test_validation.
"""

import math

import numpy as np
from phobos_elevator_ros.core.environment.orbit import MarsPhobosOrbit
import pytest
from validation import cartesian_reference as ref
from validation.measures import (
    angle_difference,
    second_formulation,
    second_formulation_cases,
    SECOND_WINDOW as WINDOW,
)

ORBIT = MarsPhobosOrbit()           # real eccentricity 0.0151
ANCHOR_RADIUS = 13000.0             # m
# The main model integrates f; Kepler's equation gives it directly (measured ~2e-14 rad).
# The reference's constraint drift with Baumgarte stabilisation is measured <= 2e-9.
ANOMALY_TOL = 1e-9        # rad
CONSTRAINT_TOL = 1e-8     # relative to l_i
CASES = second_formulation_cases()


@pytest.mark.parametrize('name', sorted(CASES))
def test_reel_manoeuvre_inside_window(name):
    """All four phase boundaries of the reel law fall inside the compared window."""
    _, reel, _ = CASES[name]
    assert 0.0 < reel.phase_boundaries[0] and reel.phase_boundaries[-1] < WINDOW - 1000.0


@pytest.mark.parametrize('name', sorted(CASES))
def test_true_anomaly_agrees_with_kepler(name):
    """The main model's integrated f equals the solution of Kepler's equation."""
    run = second_formulation(name)
    el, _, f0 = CASES[name]
    kep = ref.KeplerOrbit(el.orbit, f0)
    err = max(abs(run['main'].y[0, k] - kep.true_anomaly(t)) for k, t in enumerate(run['t']))
    assert err < ANOMALY_TOL


@pytest.mark.parametrize('name', sorted(CASES))
def test_reference_keeps_constraints(name):
    """| |P1 - A| - l1 | / l1 and | |P2 - P1| - l2 | / l2 stay below 1e-8 over the run."""
    run = second_formulation(name)
    el, _, f0 = CASES[name]
    errs = np.array([ref.constraint_errors(el, f0, t, run['reference'].y[:, k])
                     for k, t in enumerate(run['t'])])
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
        assert angle_difference(math.atan2(d[1], d[0]), f) < 1e-13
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
    el, _, _ = CASES['classical']
    for t0, f0 in ((0.0, 0.3), (4000.0, -1.2)):
        state = ref.initial_state(el, t0, f0, 0.2, -0.3, 1e-4, -2e-4)
        th1, th2, w1, w2, _, _ = ref.to_angles(el, f0, t0, state)
        assert abs(th1 - 0.2) < 1e-11 and abs(th2 + 0.3) < 1e-11
        assert abs(w1 - 1e-4) < 1e-12 and abs(w2 + 2e-4) < 1e-12
