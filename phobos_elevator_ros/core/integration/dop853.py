"""DOP853 compiled with Numba, for any system that registers its right-hand side.

Dormand and Prince's 8(5,3) pair with its 7th-order dense output (Hairer, Norsett and Wanner,
Solving ODEs I, sec. II.5-II.6), with the coefficients of SciPy's own DOP853 and the same
step-size control (safety 0.9, factors 0.2 to 10, error exponent -1/8, Hairer's initial step),
so that it takes the steps `scipy.integrate.DOP853` would take; what is compiled is the loop
around the right-hand side, which in SciPy runs in Python.

A system plugs in by registering a compiled implementation of `derivative` for the type of its
`model` (numba.extending.overload): the elevator (rigid/dynamics), the chain (lumped/tether)
and the free probe (probe/propagator). `integrate` is the step loop of the elevator and the
chain: after each accepted step it calls `observe_step`, which each of them implements for its
model type the same way (their events, rigid/integrator and lumped/integrator). The model's
functions are chosen by type at compile time, not passed as arguments: a compiled function
that takes another as an argument is compiled again in every process (Numba keys the cache on
the argument's dispatcher object) and a caller that names it cannot be cached at all.
"""

import math

import numpy as np

# the Butcher tableau of DOP853 (Hairer's dop853.f), as SciPy tabulates it
from scipy.integrate._ivp import dop853_coefficients as tableau

from .kernel_cache import njit
from ..status import ACCEPTED, DONE, GUARD, NON_FINITE, STEP_TOO_SMALL, STOPPED

N_STAGES = tableau.N_STAGES                  # 12 stages, plus f at the new point
_A = np.ascontiguousarray(tableau.A)         # 16 x 16, the last 3 rows for the dense output
_B = np.ascontiguousarray(tableau.B)
_C = np.ascontiguousarray(tableau.C)
_E3 = np.ascontiguousarray(tableau.E3)
_E5 = np.ascontiguousarray(tableau.E5)
_D = np.ascontiguousarray(tableau.D)
_SAFETY, _MIN_FACTOR, _MAX_FACTOR, _EXPONENT = 0.9, 0.2, 10.0, -1.0 / 8.0


def derivative(t, y, model, out):
    """dy/dt of the system `model` describes, into `out`.

    Returns a guard value that must stay > 0 (the elevator's shorter segment; +inf for a system
    without one). Compiled only.
    """
    raise NotImplementedError('derivative is implemented per model type, in compiled code')


def observe_step(t, h, t_new, y, y_new, F, model, watch):
    """Log what happens within the accepted step from (t, y) to (t_new, y_new), interpolant F.

    `watch` holds the model's running records. Returns (the time the run reaches, whether a
    stopping event ended it there, the state there, the right-hand side evaluations made).
    Implemented per model type, in compiled code, as `derivative`.
    """
    raise NotImplementedError('observe_step is implemented per model type, in compiled code')


@njit(cache=True)
def _stage(t, y, h, K, s, model, tmp):
    """Stage s: K[s] = f(t + c_s h, y + h sum_q a_sq K[q]); returns the guard there."""
    for j in range(y.shape[0]):
        acc = 0.0
        for q in range(s):
            acc += _A[s, q] * K[q, j]
        tmp[j] = y[j] + h * acc
    return derivative(t + _C[s] * h, tmp, model, K[s])


@njit(cache=True)
def _rk_step(t, y, h, K, model, y_new, tmp):
    """One step of size h from (t, y), K[0] = f(t, y); K[12] = f(t + h, y_new).

    Returns (smallest guard seen, t where it was seen).
    """
    guard, t_at = math.inf, t
    for s in range(1, N_STAGES):
        g = _stage(t, y, h, K, s, model, tmp)
        if g < guard:
            guard, t_at = g, t + _C[s] * h
    for j in range(y.shape[0]):
        acc = 0.0
        for q in range(N_STAGES):
            acc += _B[q] * K[q, j]
        y_new[j] = y[j] + h * acc
    g = derivative(t + h, y_new, model, K[N_STAGES])
    if g < guard:
        guard, t_at = g, t + h
    return guard, t_at


@njit(cache=True)
def _error_norm(K, h, y, y_new, rtol, atol):
    """Hairer's combined 5th/3rd-order error estimate, RMS-scaled by atol + rtol |y|."""
    e5, e3 = 0.0, 0.0
    n = y.shape[0]
    for j in range(n):
        scale = atol[j] + max(abs(y[j]), abs(y_new[j])) * rtol
        a5, a3 = 0.0, 0.0
        for q in range(N_STAGES + 1):
            a5 += K[q, j] * _E5[q]
            a3 += K[q, j] * _E3[q]
        e5 += (a5 / scale) ** 2
        e3 += (a3 / scale) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)


@njit(cache=True)
def initial_step(t, y, f, t_stop, max_step, rtol, atol, model):
    """Hairer's starting step (Solving ODEs I, sec. II.4), as scipy's select_initial_step."""
    n = y.shape[0]
    interval = abs(t_stop - t)
    d0, d1 = 0.0, 0.0
    for j in range(n):
        scale = atol[j] + abs(y[j]) * rtol
        d0 += (y[j] / scale) ** 2
        d1 += (f[j] / scale) ** 2
    d0, d1 = math.sqrt(d0 / n), math.sqrt(d1 / n)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, interval)
    y1 = y + h0 * f
    f1 = np.empty(n)
    derivative(t + h0, y1, model, f1)
    d2 = 0.0
    for j in range(n):
        scale = atol[j] + abs(y[j]) * rtol
        d2 += ((f1[j] - f[j]) / scale) ** 2
    d2 = math.sqrt(d2 / n) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 8.0)
    return min(100.0 * h0, h1, interval, max_step)


@njit(cache=True)
def accepted_step(t, y, h_abs, t_stop, model, rtol, atol, max_step, K, y_new, tmp):
    """From (t, y) with K[0] = f(t, y), try steps (SciPy's control) until one is accepted or fails.

    Returns (status, t_new, next step size, evaluations, detail): the status is ACCEPTED,
    STEP_TOO_SMALL, NON_FINITE or GUARD (`status`); the detail is the guard value for GUARD (at
    t_new = where it was seen), the step size for STEP_TOO_SMALL.
    """
    n = y.shape[0]
    nfev = 0
    min_step = 10.0 * abs(np.nextafter(t, math.inf) - t)
    h_abs = min(h_abs, max_step)
    if h_abs < min_step:
        h_abs = min_step
    rejected = False
    while True:
        if h_abs < min_step:
            return STEP_TOO_SMALL, t, h_abs, nfev, h_abs
        t_new = min(t + h_abs, t_stop)
        h = t_new - t
        h_abs = abs(h)
        guard, t_at = _rk_step(t, y, h, K, model, y_new, tmp)
        nfev += N_STAGES
        if not guard > 0.0:
            return GUARD, t_at, h_abs, nfev, guard
        err = _error_norm(K, h, y, y_new, rtol, atol)
        if not math.isfinite(err):
            err = math.inf
        if err < 1.0:
            factor = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR, _SAFETY * err ** _EXPONENT)
            if rejected:
                factor = min(1.0, factor)
            h_abs *= factor
            break
        h_abs *= max(_MIN_FACTOR, _SAFETY * err ** _EXPONENT)
        rejected = True
    for j in range(n):
        if not math.isfinite(y_new[j]):
            return NON_FINITE, t_new, h_abs, nfev, 0.0
    return ACCEPTED, t_new, h_abs, nfev, 0.0


@njit(cache=True)
def dense_coefficients(t_old, y_old, h, K, y_new, model, F, tmp):
    """Compute the accepted step's 7th-order interpolant (three more stages), into F (7 x n)."""
    for s in range(N_STAGES + 1, 16):
        _stage(t_old, y_old, h, K, s, model, tmp)
    for j in range(y_old.shape[0]):
        delta = y_new[j] - y_old[j]
        F[0, j] = delta
        F[1, j] = h * K[0, j] - delta
        F[2, j] = 2.0 * delta - h * (K[N_STAGES, j] + K[0, j])
        for i in range(4):
            acc = 0.0
            for q in range(16):
                acc += _D[i, q] * K[q, j]
            F[3 + i, j] = h * acc


@njit(cache=True)
def dense(t_old, h, y_old, F, t, out):
    """Evaluate the interpolant of the step from t_old (size h) at t, into out."""
    x = (t - t_old) / h
    for j in range(y_old.shape[0]):
        acc = 0.0
        for i in range(7):
            acc += F[6 - i, j]
            acc *= x if i % 2 == 0 else 1.0 - x
        out[j] = acc + y_old[j]
    return out


@njit(cache=True, inline='always')
def dense_step(step, t, out):
    """`dense` on a step packed as (t_old, h, y_old, F)."""
    t_old, h, y_old, F = step
    return dense(t_old, h, y_old, F, t, out)


@njit(cache=True)
def records_array(records, width):
    """Return a typed list of event tuples as an array (much cheaper to hand back to Python)."""
    out = np.empty((len(records), width))
    for i, record in enumerate(records):
        for j in range(width):
            out[i, j] = record[j]
    return out


@njit(cache=True)
def integrate(t, y0, t_stop, h_abs, model, rtol, atol, max_step, K, samples, out, watch,
              resume, max_steps):
    """From (t, y0) towards t_stop in at most `max_steps` steps, `observe_step` after each.

    Samples the interpolant at `samples` (ascending) into `out` up to the time the run
    reaches. Returns (status, t, y, next step size, evaluations, steps, samples taken, detail):
    the detail is the guard for GUARD, the step size for STEP_TOO_SMALL. DONE with t < t_stop
    after `max_steps` steps: a call with `resume` continues from there, K[0] holding f(t, y).
    """
    n = y0.shape[0]
    y = y0.copy()
    F = np.zeros((7, n))
    y_new, tmp = np.empty(n), np.empty(n)
    k, steps, nfev = 0, 0, 0
    if not resume:
        guard = derivative(t, y, model, K[0])
        nfev = 1
        if not guard > 0.0:
            return GUARD, t, y, h_abs, nfev, steps, k, guard
        if not h_abs > 0.0:
            h_abs = initial_step(t, y, K[0], t_stop, max_step, rtol, atol, model)
            nfev += 1
    h_next = h_abs
    while True:
        status, t_new, h_abs, evaluations, detail = accepted_step(
            t, y, h_abs, t_stop, model, rtol, atol, max_step, K, y_new, tmp)
        nfev += evaluations
        if status == NON_FINITE:
            return status, t_new, y_new, h_next, nfev, steps, k, detail
        if status != ACCEPTED:
            return status, t_new, y, h_next, nfev, steps, k, detail
        if t_new < t_stop:        # the last step is cut short by t_stop: not typical
            h_next = h_abs
        h = t_new - t
        dense_coefficients(t, y, h, K, y_new, model, F, tmp)
        t_end, stopped, y_end, evaluations = observe_step(t, h, t_new, y, y_new, F, model, watch)
        nfev += 3 + evaluations
        while k < samples.shape[0] and samples[k] <= t_end:
            dense(t, h, y, F, samples[k], out[k])
            k += 1
        steps += 1
        if stopped:
            return STOPPED, t_end, y_end, h_next, nfev, steps, k, 0.0
        t = t_new
        y[:] = y_new
        K[0, :] = K[N_STAGES, :]
        if t >= t_stop or steps >= max_steps:
            return DONE, t, y, h_next, nfev, steps, k, 0.0
