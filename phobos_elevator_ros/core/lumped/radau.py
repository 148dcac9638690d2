"""The lumped-mass tether integrated by the 3-stage Radau IIA method (order 5), compiled.

Radau IIA with s = 3 (Hairer and Wanner, Solving ODEs II, sec. IV.8, their code RADAU5, and
scipy's `integrate/_ivp/radau.py`): collocation at c = ((4 - sqrt 6) / 10, (4 + sqrt 6) / 10,
1), order 5, stiffly accurate and L-stable. The stage increments Z_i = Y_i - y solve
    Z = h (A x I) F(t + c h, y + Z),
by simplified Newton iterations with the Jacobian J of the chain (`lumped_implicit`'s: the
elements' axial spring, damper and geometric stiffness). With A^-1 = T diag(mu_r, mu_c,
conj mu_c) T^-1 and W = (T^-1 x I) Z, an iteration solves one real system (mu_r / h I - J) and
one complex one (mu_c / h I - J) (eq. IV.8.15-8.16), each block tridiagonal in 3 x 3 blocks:
with hg = h / mu, (mu / h I - J) z = r is (I - hg J) z = hg r, `lumped_implicit`'s reduced
block Thomas solve with a real or a complex hg, O(N) each.

The error estimate is RADAU5's (eq. IV.8.19-8.20): err = (mu_r / h I - J)^-1 (f(t, y) +
(e Z) / h), repeated once with f(t, y + err) after a rejection, in `lumped_implicit`'s norm
(the state's and the elements' RMS, scaled by atol + rtol |y|); the step follows Gustafsson's
predictive controller (eq. IV.8.25), err^(-1/4). The stiff, undamped modes of the chain that the
scheme damps are filtered out of err by the solve, so they do not bind the step. Between the
step's ends the state is the collocation polynomial, y + sum_k Q_k x^(k+1) (Q = Z^T P), the
dense output events and samples read (`implicit.dense`, `implicit.accepted_tail`).
"""

import math

from numba.typed import List
import numpy as np

from .implicit import (
    _error_norm,
    _linear_solve,
    accepted_tail,
    assemble,
    element_jacobians,
)
from .integrator import _EVENT, _NOTHING, ChainIntegrator
from .tether import chain_forces
from ..integration.block_tridiagonal import factor
from ..integration.dop853 import initial_step, records_array
from ..integration.kernel_cache import njit
from ..status import DONE, GUARD, NON_FINITE, STEP_TOO_SMALL, STOPPED

# Radau IIA, 3 stages (Hairer and Wanner IV.8; the constants as scipy's radau.py)
S6 = 6.0 ** 0.5
C = np.array(((4.0 - S6) / 10.0, (4.0 + S6) / 10.0, 1.0))
E = np.array((-13.0 - 7.0 * S6, -13.0 + 7.0 * S6, -1.0)) / 3.0
MU_REAL = 3.0 + 3.0 ** (2.0 / 3.0) - 3.0 ** (1.0 / 3.0)
MU_COMPLEX = (3.0 + 0.5 * (3.0 ** (1.0 / 3.0) - 3.0 ** (2.0 / 3.0))
              - 0.5j * (3.0 ** (5.0 / 6.0) + 3.0 ** (7.0 / 6.0)))
T = np.array(((0.09443876248897524, -0.14125529502095421, 0.03002919410514742),
              (0.25021312296533332, 0.20412935229379994, -0.38294211275726192),
              (1.0, 1.0, 0.0)))
TI = np.array(((4.17871859155190428, 0.32768282076106237, 0.52337644549944951),
               (-4.17871859155190428, -0.32768282076106237, 0.47662355450055044),
               (0.50287263494578682, -2.57192694985560522, 0.59603920482822492)))
TI_COMPLEX = np.ascontiguousarray(TI[1] + 1j * TI[2])
P = np.array(((13.0 / 3.0 + 7.0 * S6 / 3.0, -23.0 / 3.0 - 22.0 * S6 / 3.0, 10.0 / 3.0 + 5.0 * S6),
              (13.0 / 3.0 - 7.0 * S6 / 3.0, -23.0 / 3.0 + 22.0 * S6 / 3.0, 10.0 / 3.0 - 5.0 * S6),
              (1.0 / 3.0, -8.0 / 3.0, 10.0 / 3.0)))
NEWTON_MAXITER = 6
_MIN_FACTOR, _MAX_FACTOR = 0.2, 10.0


@njit(cache=True)
def predict_factor(h, h_old, error, error_old):
    """Gustafsson's predictive step factor (Hairer and Wanner eq. IV.8.25), without safety."""
    if error == 0.0:
        return _MAX_FACTOR
    multiplier = 1.0
    if h_old > 0.0 and error_old > 0.0:
        multiplier = h / h_old * (error_old / error) ** 0.25
    return min(1.0, multiplier) * error ** -0.25


@njit(cache=True)
def _newton(t, y, h, Z, model, systems, scale, tol, work):
    """Solve the collocation system for Z (3 x n, holding the first guess), simplified Newton.

    Returns (converged, iterations, rate, smallest guard, t where seen).
    """
    K, mass, real, cplx = systems
    F, W, dW, stage, rhs, rhs_c, rv, rv_c = work
    n = y.shape[0]
    hr, hc = h / MU_REAL, h / MU_COMPLEX
    for i in range(3):
        for q in range(n):
            W[i, q] = TI[i, 0] * Z[0, q] + TI[i, 1] * Z[1, q] + TI[i, 2] * Z[2, q]
    guard, t_at = math.inf, t
    norm_old, rate = -1.0, -1.0
    for it in range(NEWTON_MAXITER):
        for i in range(3):
            for q in range(n):
                stage[q] = y[q] + Z[i, q]
            g = chain_forces(t + C[i] * h, stage, model, F[i])
            if g < guard:
                guard, t_at = g, t + C[i] * h
        if not guard > 0.0:
            return False, it + 1, rate, guard, t_at
        for q in range(n):
            rhs[q] = hr * (TI[0, 0] * F[0, q] + TI[0, 1] * F[1, q] + TI[0, 2] * F[2, q]
                           - W[0, q] / hr)
            rhs_c[q] = hc * (TI_COMPLEX[0] * F[0, q] + TI_COMPLEX[1] * F[1, q]
                             + TI_COMPLEX[2] * F[2, q] - (W[1, q] + 1j * W[2, q]) / hc)
        _linear_solve(hr, K, mass, real[0], real[1], real[2], rhs, rv)
        _linear_solve(hc, K, mass, cplx[0], cplx[1], cplx[2], rhs_c, rv_c)
        acc = 0.0
        for q in range(n):
            dW[0, q], dW[1, q], dW[2, q] = rhs[q], rhs_c[q].real, rhs_c[q].imag
            acc += (dW[0, q] ** 2 + dW[1, q] ** 2 + dW[2, q] ** 2) / scale[q] ** 2
        norm = math.sqrt(acc / (3 * n))
        if not math.isfinite(norm):
            return False, it + 1, rate, guard, t_at
        if norm_old > 0.0:
            rate = norm / norm_old
            if rate >= 1.0 or rate ** (NEWTON_MAXITER - it) / (1.0 - rate) * norm > tol:
                return False, it + 1, rate, guard, t_at
        for i in range(3):
            for q in range(n):
                W[i, q] += dW[i, q]
        for i in range(3):
            for q in range(n):
                Z[i, q] = T[i, 0] * W[0, q] + T[i, 1] * W[1, q] + T[i, 2] * W[2, q]
        if norm == 0.0 or (rate > 0.0 and rate / (1.0 - rate) * norm < tol):
            return True, it + 1, rate, guard, t_at
        norm_old = norm
    return False, NEWTON_MAXITER, rate, guard, t_at


@njit(cache=True)
def _factor_systems(h, systems):
    """Assemble and factor I - (h / mu) J for the real and the complex eigenvalue.

    Returns the worse factor quality (0: singular).
    """
    K, mass, real, cplx = systems
    D = real[5]
    assemble(h / MU_REAL, K, D, mass, real[0], real[3], real[4])
    quality = factor(real[0], real[3], real[4], real[1], real[2])
    assemble(h / MU_COMPLEX, K, D, mass, cplx[0], cplx[3], cplx[4])
    return min(quality, factor(cplx[0], cplx[3], cplx[4], cplx[1], cplx[2]))


@njit(cache=True)
def _error(y, f0, Z, h, systems, source, rhs, rv):
    """RADAU5's error estimate into rhs: (mu_r / h I - J)^-1 (source + (e Z) / h).

    `source` is f(t, y), or f(t, y + err) for the second estimate after a rejection.
    """
    K, mass, real, _ = systems
    hr = h / MU_REAL
    for q in range(y.shape[0]):
        rhs[q] = hr * (source[q] + (E[0] * Z[0, q] + E[1] * Z[1, q] + E[2] * Z[2, q]) / h)
    _linear_solve(hr, K, mass, real[0], real[1], real[2], rhs, rv)


@njit(cache=True)
def run(t, y0, t_stop, h_abs, model, rtol, atol, max_step, samples, stats, carried, resume,
        max_steps):
    """Integrate from (t, y0) towards t_stop: `lumped_integrator._run`'s interface and returns.

    At most `max_steps` steps; `carried` keeps from one call to the next (`resume`) the last
    step's polynomial Q (rows 0-2, the next step's first Newton guess) and in row 3 its size and
    the controller's last step and error.
    """
    n = y0.shape[0]
    nodes = model[1].shape[0]
    out = np.empty((samples.shape[0], n))
    events = List.empty_list(_EVENT)
    y = y0.copy()
    f0, y_new, scratch, point = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    Z, Q = np.zeros((3, n)), carried[0:3]
    work = (np.empty((3, n)), np.empty((3, n)), np.empty((3, n)), np.empty(n), np.empty(n),
            np.empty(n, dtype=np.complex128), np.empty((nodes, 3)),
            np.empty((nodes, 3), dtype=np.complex128))
    rhs, rv = work[4], work[6]
    K, mass = np.zeros((nodes, 3, 3)), np.empty(nodes)
    real = (np.empty((nodes, 3, 3)), np.empty((nodes, 3, 3)), np.empty((nodes, 3, 3)),
            np.empty((nodes, 3, 3)), np.empty((nodes, 3, 3)), np.zeros((nodes, 3, 3)))
    cplx = (np.empty((nodes, 3, 3), dtype=np.complex128),
            np.empty((nodes, 3, 3), dtype=np.complex128),
            np.empty((nodes, 3, 3), dtype=np.complex128),
            np.empty((nodes, 3, 3), dtype=np.complex128),
            np.empty((nodes, 3, 3), dtype=np.complex128))
    systems = (K, mass, real, cplx)
    scale = np.empty(n)
    tol = max(10.0 * 2.220446049250313e-16 / rtol, min(0.03, rtol ** 0.5))
    k, steps, nfev = 0, 0, 0
    h_prev, h_old, error_old = 0.0, 0.0, 0.0
    if resume:
        h_prev, h_old, error_old = carried[3, 0], carried[3, 1], carried[3, 2]
    else:
        guard = chain_forces(t, y, model, f0)
        nfev = 1
        if not guard > 0.0:
            return GUARD, t, y, h_abs, nfev, steps, out, k, records_array(events, 4), guard
        if not h_abs > 0.0:
            h_abs = initial_step(t, y, f0, t_stop, max_step, rtol, atol, model)
            nfev += 1
    h_next = h_abs
    while True:
        chain_forces(t, y, model, f0)
        element_jacobians(y, model, K, real[5])
        mass[:] = model[3][nodes:2 * nodes]
        nfev += 1
        min_step = 10.0 * abs(np.nextafter(t, math.inf) - t)
        h_abs = max(min(h_abs, max_step), min_step)
        for q in range(n):
            scale[q] = atol[q] + rtol * abs(y[q])
        rejected = False
        while True:
            if h_abs < min_step:
                return (STEP_TOO_SMALL, t, y, h_next, nfev, steps, out, k,
                        records_array(events, 4), h_abs)
            t_new = min(t + h_abs, t_stop)
            h = t_new - t
            for i in range(3):                   # the last polynomial, extrapolated
                if h_prev > 0.0:
                    x = 1.0 + C[i] * h / h_prev
                    for q in range(n):
                        Z[i, q] = (Q[0, q] * (x - 1.0) + Q[1, q] * (x * x - 1.0)
                                   + Q[2, q] * (x * x * x - 1.0))
                else:
                    Z[i, :] = 0.0
            converged, iterations, guard, t_at = False, 0, math.inf, t
            if _factor_systems(h, systems) > 0.0:
                converged, iterations, rate, guard, t_at = _newton(t, y, h, Z, model, systems,
                                                                   scale, tol, work)
            nfev += 3 * iterations
            if not guard > 0.0:
                return GUARD, t_at, y, h_next, nfev, steps, out, k, records_array(events, 4), guard
            if not converged:
                h_abs *= 0.5
                rejected = True
                continue
            for q in range(n):
                y_new[q] = y[q] + Z[2, q]
            _error(y, f0, Z, h, systems, f0, rhs, rv)
            error = _error_norm(y, y_new, rhs, rtol, atol)
            if rejected and error > 1.0:
                for q in range(n):
                    point[q] = y[q] + rhs[q]
                chain_forces(t, point, model, scratch)
                nfev += 1
                _error(y, f0, Z, h, systems, scratch, rhs, rv)
                error = _error_norm(y, y_new, rhs, rtol, atol)
            if not math.isfinite(error):
                error = math.inf
            safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + iterations)
            change = predict_factor(h, h_old, error, error_old)
            if error <= 1.0:
                h_abs = h * min(_MAX_FACTOR, safety * change)
                if rejected:
                    h_abs = min(h_abs, h)
                h_old, error_old = h, error
                break
            h_abs = h * max(_MIN_FACTOR, safety * change)
            rejected = True
        for q in range(n):
            if not math.isfinite(y_new[q]):
                records = records_array(events, 4)
                return NON_FINITE, t_new, y, h_next, nfev, steps, out, k, records, 0.0
        if t_new < t_stop:
            h_next = h_abs
        for m in range(3):
            for q in range(n):
                Q[m, q] = P[0, m] * Z[0, q] + P[1, m] * Z[1, q] + P[2, m] * Z[2, q]
        h_prev = h
        carried[3, 0], carried[3, 1], carried[3, 2] = h_prev, h_old, error_old
        end, t_end, k = accepted_tail(t, h, t_new, y, Q, model, samples, out, k, scratch, point,
                                      stats, events)
        nfev += 4
        steps += 1
        if end != _NOTHING:
            return (STOPPED, t_end, point, h_next, nfev, steps, out, k, records_array(events, 4),
                    end)
        t = t_new
        y[:] = y_new
        if t >= t_stop or steps >= max_steps:
            return DONE, t, y, h_next, nfev, steps, out, k, records_array(events, 4), 0.0


class RadauChainIntegrator(ChainIntegrator):
    """`ChainIntegrator` with Radau IIA between topology changes (`lumped_integrator: radau`)."""

    kernel = staticmethod(run)
