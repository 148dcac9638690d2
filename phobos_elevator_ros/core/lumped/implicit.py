"""The lumped-mass tether integrated by the linearly implicit W-method ROS34PW2, compiled.

Rang and Angermann's ROS34PW2 (BIT 45, 2005): 4 stages, order 3 for any approximation W of
the Jacobian (a W-method), stiffly accurate, L-stable, with an embedded order-2 solution. With
Gamma = (gamma_ij) (gamma_ii = gamma), A = (alpha_ij) Gamma^-1, C = diag(1/gamma) - Gamma^-1,
m = b Gamma^-1 and e = (b - b^) Gamma^-1 (Hairer and Wanner, Solving ODEs II, eq. IV.7.25),
each stage solves
    (I - h gamma J) U_i = h gamma f(t + alpha_i h, y + sum_j<i A_ij U_j) + gamma sum_j<i C_ij U_j
                          + gamma gamma_i h^2 f_t,      gamma_i = sum_j gamma_ij,
    y1 = y + sum m_i U_i,   error estimate  sum e_i U_i,
with one factorisation of W = I - h gamma J per step. J holds what makes the chain stiff: the
elements' pulls on their two nodes (the axial spring and damper and the geometric stiffness T/d
across), which couple only neighbours; gravity, the frame terms and the momentum of arriving
tether are left out of it (a W-method keeps its order for any J). f_t, a forward difference
over 1e-4 of the step, carries the laws' time dependence: without it the stages move the reeled
element's end by the W-corrected amount and its unstretched length by the exact one, and the
stretch between them, centimetres against a reel of half a metre a second, is lost.
With positions u and velocities v, J = [[0, I], [Ku, Kv]], so W z = r reduces to
    (I - h gamma Kv - (h gamma)^2 Ku) z_v = r_v + h gamma Ku r_u,   z_u = r_u + h gamma z_v,
block tridiagonal in 3 x 3 blocks: one block Thomas solve (`block_tridiagonal`), O(N) a stage.

The step size follows the error in node positions and velocities (and f), RMS-scaled by
atol + rtol |y| as DOP853's, and the error of each element (the difference of its end nodes'),
scaled by atol + rtol times its chord: h_new = h min(5, max(0.2, 0.9 err^(-1/3))). Between the
step's ends the state is the cubic Hermite interpolant of (y, f) at both (`dense`); the loop
observes it at the step's middle and end as the explicit loop does, and when a segment's slack
state differs there from the last observation, bisects the interpolant for the instant it
changed (to 1e-6 s) and observes that instant first, so slack, taut-again and the snap watch
start where they happen within the step.
"""

import math

from numba.typed import List
import numpy as np

from .integrator import _EVENT, _NOTHING, _observe, ChainIntegrator, ST_OBS_T, ST_SLACK
from .tether import chain_forces, CP_EA, CP_I1, CP_ZETA, NODE_SIZE
from ..integration.block_tridiagonal import factor, solve
from ..integration.dop853 import initial_step, records_array
from ..integration.kernel_cache import njit
from ..status import ACCEPTED, DONE, GUARD, NON_FINITE, STEP_TOO_SMALL, STOPPED

# ROS34PW2 (Rang and Angermann 2005, table 2.3)
GAMMA = 0.435866521508459
_ALPHA = np.array(((0.0, 0.0, 0.0, 0.0),
                   (0.87173304301691801, 0.0, 0.0, 0.0),
                   (0.84457060015369423, -0.11299064236484185, 0.0, 0.0),
                   (0.0, 0.0, 1.0, 0.0)))
_GAMMA = np.array(((GAMMA, 0.0, 0.0, 0.0),
                   (-0.87173304301691801, GAMMA, 0.0, 0.0),
                   (-0.90338057013044082, 0.054180672388095326, GAMMA, 0.0),
                   (0.24212380706095346, -1.2232505839045147, 0.54526025533510214, GAMMA)))
_B = np.array((0.24212380706095346, -1.2232505839045147, 1.5452602553351020, GAMMA))
_B_HAT = np.array((0.37810903145819369, -0.096042292212423178, 0.5, 0.2179332607542295))
_INV = np.linalg.inv(_GAMMA)
STAGES = 4
A = np.ascontiguousarray(_ALPHA @ _INV)
C = np.ascontiguousarray(np.diag(1.0 / np.diag(_GAMMA)) - _INV)
M = np.ascontiguousarray(_B @ _INV)
E = np.ascontiguousarray((_B - _B_HAT) @ _INV)
C_T = np.ascontiguousarray(_ALPHA.sum(axis=1))        # the stages' times, t + c_i h
G_T = np.ascontiguousarray(_GAMMA.sum(axis=1))        # gamma_i, the weights of h^2 f_t
_SAFETY, _MIN_FACTOR, _MAX_FACTOR, _EXPONENT = 0.9, 0.2, 5.0, -1.0 / 3.0
_LOCATE_S = 1e-6               # slack changes are bisected to this, s
_FT_STEP = 1e-4                # df/dt by a forward difference over this fraction of the step


@njit(cache=True)
def element_jacobians(y, model, K, D):
    """Per element e, dG_e/d(d_e) into K[e] and dG_e/d(w_e) into D[e] (3 x 3 each).

    G_e = T_e d_e / |d_e| is element e's pull on its inner node, d_e and w_e the chord and its
    rate: K = e (k e + c ((w - d' e) / d - (L' / L) e))^T + T / d (I - e e^T), D = c e e^T with
    e = d_e / d, for a taut element (zero when slack or when the damper cancels the spring). Reads
    the tensions, masses, rates and lengths of the last `chain_forces` call (model's work).
    """
    params, point_mass, work = model[0], model[1], model[3]
    n = point_mass.shape[0]
    ea, zeta = params[CP_EA], params[CP_ZETA]
    tension, mass, rate, length = work[:n], work[n:2 * n], work[2 * n:3 * n], work[3 * n:]
    for e in range(n):
        K[e, :, :] = 0.0
        D[e, :, :] = 0.0
        te = tension[e]
        if te <= 0.0:
            continue
        b = 1 + NODE_SIZE * e
        a = b - NODE_SIZE
        ex, ey, ez = y[b], y[b + 1], y[b + 2]
        wx, wy, wz = y[b + 3], y[b + 4], y[b + 5]
        if e > 0:
            ex, ey, ez = ex - y[a], ey - y[a + 1], ez - y[a + 2]
            wx, wy, wz = wx - y[a + 3], wy - y[a + 4], wz - y[a + 5]
        dist = math.sqrt(ex * ex + ey * ey + ez * ez)
        le = length[e]
        mu_e = mass[e - 1] * mass[e] / (mass[e - 1] + mass[e]) if e > 0 else mass[e]
        k = ea / le
        c = 2.0 * zeta * math.sqrt(k * mu_e)
        ex, ey, ez = ex / dist, ey / dist, ez / dist
        ddot = ex * wx + ey * wy + ez * wz
        along = k - c * (ddot / dist + rate[e] / le)      # grad T = along e + (c / d) w
        across = te / dist
        cd = c / dist
        for p, ep in ((0, ex), (1, ey), (2, ez)):
            for q, eq, wq in ((0, ex, wx), (1, ey, wy), (2, ez, wz)):
                K[e, p, q] = ep * (along * eq + cd * wq) - across * ep * eq
                D[e, p, q] = c * ep * eq
            K[e, p, p] += across


@njit(cache=True)
def assemble(hg, K, D, mass, lower, diag, upper):
    """Assemble the blocks of I - hg Kv - hg^2 Ku (Ku, Kv: d(accelerations)/d(u, v)).

    Node j's acceleration is (G_j+1 - G_j) / m_j: d/dx_j = -(K_j + K_j+1) / m_j,
    d/dx_j-1 = K_j / m_j, d/dx_j+1 = K_j+1 / m_j, likewise with D for velocities.
    """
    n = mass.shape[0]
    h2 = hg * hg
    for j in range(n):
        s = 1.0 / mass[j]
        for p in range(3):
            for q in range(3):
                own = hg * D[j, p, q] + h2 * K[j, p, q]
                below = hg * D[j + 1, p, q] + h2 * K[j + 1, p, q] if j + 1 < n else 0.0
                diag[j, p, q] = (1.0 if p == q else 0.0) + (own + below) * s
                lower[j, p, q] = -own * s
                upper[j, p, q] = -below * s


@njit(cache=True)
def _linear_solve(hg, K, mass, lower, inverse, reduced, rhs, rv):
    """Solve W z = rhs in place (rhs the full state vector), with `factor`'s blocks of W.

    z_f = r_f; z_v from the reduced system, z_u = r_u + hg z_v. `rv` is N x 3 scratch.
    """
    n = mass.shape[0]
    for j in range(n):
        b = 1 + NODE_SIZE * j
        for p in range(3):
            acc = 0.0
            for q in range(3):
                here = rhs[b + q]
                up = rhs[b + q - NODE_SIZE] if j > 0 else 0.0
                acc += K[j, p, q] * (up - here)
                if j + 1 < n:
                    acc += K[j + 1, p, q] * (rhs[b + q + NODE_SIZE] - here)
            rv[j, p] = rhs[b + 3 + p] + hg * acc / mass[j]
    solve(lower, inverse, reduced, rv)
    for j in range(n):
        b = 1 + NODE_SIZE * j
        for p in range(3):
            rhs[b + 3 + p] = rv[j, p]
            rhs[b + p] += hg * rv[j, p]


@njit(cache=True)
def _step(t, y, h, f0, ft, model, blocks, U, stage, y_new, err):
    """One ROS34PW2 step of size h from (t, y), f0 = f(t, y), ft = df/dt, J's blocks from (t, y).

    Into y_new and the error estimate err; returns (smallest guard, t where seen, factor
    quality).
    """
    K, D, mass, lower, diag, upper, inverse, reduced, rv = blocks
    hg = h * GAMMA
    assemble(hg, K, D, mass, lower, diag, upper)
    quality = factor(lower, diag, upper, inverse, reduced)
    n = y.shape[0]
    guard, t_at = math.inf, t
    for i in range(STAGES):
        w = GAMMA * G_T[i] * h * h
        if i == 0:
            for q in range(n):
                U[0, q] = hg * f0[q] + w * ft[q]
        else:
            for q in range(n):
                acc = 0.0
                for j in range(i):
                    acc += A[i, j] * U[j, q]
                stage[q] = y[q] + acc
            g = chain_forces(t + C_T[i] * h, stage, model, U[i])
            if g < guard:
                guard, t_at = g, t + C_T[i] * h
            for q in range(n):
                acc = 0.0
                for j in range(i):
                    acc += C[i, j] * U[j, q]
                U[i, q] = hg * U[i, q] + GAMMA * acc + w * ft[q]
        _linear_solve(hg, K, mass, lower, inverse, reduced, U[i], rv)
    for q in range(n):
        acc, est = 0.0, 0.0
        for i in range(STAGES):
            acc += M[i] * U[i, q]
            est += E[i] * U[i, q]
        y_new[q] = y[q] + acc
        err[q] = est
    return guard, t_at, quality


@njit(cache=True)
def _error_norm(y, y_new, err, rtol, atol):
    """Return the larger of two RMS norms of the error estimate.

    The state's errors scaled by atol + rtol max(|y|, |y_new|), and the elements' (the difference
    of their end nodes' errors, in position and velocity) scaled by atol + rtol times the
    element's chord or its rate: a short element far out is held to its own length, not to its
    distance from the anchor.
    """
    acc, chords = 0.0, 0.0
    n = y.shape[0]
    for q in range(n):
        scale = atol[q] + rtol * max(abs(y[q]), abs(y_new[q]))
        acc += (err[q] / scale) ** 2
    for q in range(1, n):
        inner = q - NODE_SIZE
        if inner >= 1:
            d, d_new, e = y[q] - y[inner], y_new[q] - y_new[inner], err[q] - err[inner]
        else:
            d, d_new, e = y[q], y_new[q], err[q]
        scale = atol[q] + rtol * max(abs(d), abs(d_new))
        chords += (e / scale) ** 2
    return math.sqrt(max(acc / n, chords / (n - 1)))


@njit(cache=True)
def hermite(h, y0, f0, y1, f1, Q):
    """Coefficients into Q (3 x n) of the cubic Hermite interpolant of (y0, f0), (y1, f1) h apart.

    In `dense`'s form: y0 + Q_0 x + Q_1 x^2 + Q_2 x^3, x the fraction of the step.
    """
    for q in range(y0.shape[0]):
        rise = y1[q] - y0[q]
        Q[0, q] = h * f0[q]
        Q[1, q] = 3.0 * rise - h * (2.0 * f0[q] + f1[q])
        Q[2, q] = h * (f0[q] + f1[q]) - 2.0 * rise


@njit(cache=True)
def dense(t0, h, y0, Q, t, out):
    """Evaluate at t the step's interpolant y0 + sum_k Q_k x^(k+1), x = (t - t0) / h."""
    x = (t - t0) / h
    for q in range(y0.shape[0]):
        out[q] = y0[q] + x * (Q[0, q] + x * (Q[1, q] + x * Q[2, q]))
    return out


@njit(cache=True)
def _slack_changed(t, y, model, scratch, stats):
    """Whether some segment's slack state at (t, y) differs from the last observation's."""
    chain_forces(t, y, model, scratch)
    n = model[1].shape[0]
    i1 = int(model[0][CP_I1])
    tension = model[3][:n]
    for k in range(2):
        first, last = (0, i1) if k == 0 else (i1 + 1, n - 1)
        slack = 0.0
        for e in range(first, last + 1):
            if tension[e] <= 0.0:
                slack = 1.0
        if slack != stats[ST_SLACK + k]:
            return True
    return False


@njit(cache=True)
def _observe_located(t_prev, t_obs, step, model, scratch, point, stats, events):
    """Observe the step's interpolant at t_obs, after the instant a slack state changed if one did.

    `step` is (t0, h, y0, Q), `dense`'s interpolant. That instant in (t_prev, t_obs] is bisected
    to _LOCATE_S. Returns `_observe`'s (end, where) and the time it ended at.
    """
    t0, h, y0, Q = step
    dense(t0, h, y0, Q, t_obs, point)
    if _slack_changed(t_obs, point, model, scratch, stats):
        lo, hi = t_prev, t_obs
        while hi - lo > _LOCATE_S:
            mid = 0.5 * (lo + hi)
            dense(t0, h, y0, Q, mid, point)
            if _slack_changed(mid, point, model, scratch, stats):
                hi = mid
            else:
                lo = mid
        if hi < t_obs:
            dense(t0, h, y0, Q, hi, point)
            end, where = _observe(hi, point, model, scratch, stats, events)
            if end != _NOTHING:
                return end, where, hi
        dense(t0, h, y0, Q, t_obs, point)
    end, where = _observe(t_obs, point, model, scratch, stats, events)
    return end, where, t_obs


@njit(cache=True)
def accepted_tail(t, h, t_new, y, Q, model, samples, out, k, scratch, point, stats, events):
    """Finish an implicit loop's accepted step from (t, y) to t_new, interpolant Q.

    Observe the chain at the step's middle, and at its end unless the run ended at the middle
    (`_observe_located`), take the samples up to the time the run reaches and log what ended
    it; shared by ROS34PW2 (`run`) and Radau IIA (`radau.run`). Returns (what ended the run or
    _NOTHING, the time it reaches, the samples taken so far); when the run ended, `point`
    holds the state at that time.
    """
    step = (t, h, y, Q)
    end, where, t_end = _observe_located(stats[ST_OBS_T], t + 0.5 * h, step, model, scratch,
                                         point, stats, events)
    if end == _NOTHING:
        end, where, t_end = _observe_located(stats[ST_OBS_T], t_new, step, model, scratch,
                                             point, stats, events)
    while k < samples.shape[0] and samples[k] <= t_end:
        dense(t, h, y, Q, samples[k], out[k])
        k += 1
    if end != _NOTHING:
        events.append((end, t_end, 0.0, where))
        dense(t, h, y, Q, t_end, point)
    return end, t_end, k


@njit(cache=True)
def run(t, y0, t_stop, h_abs, model, rtol, atol, max_step, samples, stats, carried, resume,
        max_steps):
    """Integrate from (t, y0) towards t_stop: `integrator._run`'s interface and returns.

    At most `max_steps` steps; `carried[0]` holds f(t, y) from one call to the next (`resume`).
    """
    n = y0.shape[0]
    nodes = model[1].shape[0]
    out = np.empty((samples.shape[0], n))
    events = List.empty_list(_EVENT)
    y = y0.copy()
    f0, f1, ft = carried[0], np.empty(n), np.empty(n)
    U, Q = np.empty((STAGES, n)), np.empty((3, n))
    stage, y_new, err, scratch, point = (np.empty(n), np.empty(n), np.empty(n), np.empty(n),
                                         np.empty(n))
    K, D = np.zeros((nodes, 3, 3)), np.zeros((nodes, 3, 3))
    mass = np.empty(nodes)
    blocks = (K, D, mass, np.empty((nodes, 3, 3)), np.empty((nodes, 3, 3)),
              np.empty((nodes, 3, 3)), np.empty((nodes, 3, 3)), np.empty((nodes, 3, 3)),
              np.empty((nodes, 3)))
    k, steps, nfev = 0, 0, 0
    if not resume:
        guard = chain_forces(t, y, model, f0)
        nfev = 1
        if not guard > 0.0:
            return GUARD, t, y, h_abs, nfev, steps, out, k, records_array(events, 4), guard
        if not h_abs > 0.0:
            h_abs = initial_step(t, y, f0, t_stop, max_step, rtol, atol, model)
            nfev += 1
            chain_forces(t, y, model, f0)
    h_next = h_abs
    while True:
        element_jacobians(y, model, K, D)
        mass[:] = model[3][nodes:2 * nodes]
        delta = min(max(_FT_STEP * h_abs, 1e-9), 0.5 * (t_stop - t))
        chain_forces(t + delta, y, model, ft)
        for q in range(n):
            ft[q] = (ft[q] - f0[q]) / delta
        nfev += 1
        min_step = 10.0 * abs(np.nextafter(t, math.inf) - t)
        h_abs = max(min(h_abs, max_step), min_step)
        rejected = False
        status = ACCEPTED
        while True:
            if h_abs < min_step:
                status = STEP_TOO_SMALL
                break
            t_new = min(t + h_abs, t_stop)
            h = t_new - t
            guard, t_at, quality = _step(t, y, h, f0, ft, model, blocks, U, stage, y_new, err)
            nfev += STAGES - 1
            if not guard > 0.0:
                return GUARD, t_at, y, h_next, nfev, steps, out, k, records_array(events, 4), guard
            error = _error_norm(y, y_new, err, rtol, atol)
            if not math.isfinite(error) or not quality > 0.0:
                error = math.inf
            if error < 1.0:
                factor_ = (_MAX_FACTOR if error == 0.0
                           else min(_MAX_FACTOR, _SAFETY * error ** _EXPONENT))
                h_abs = h * (min(1.0, factor_) if rejected else factor_)
                break
            h_abs = h * max(_MIN_FACTOR, _SAFETY * error ** _EXPONENT)
            rejected = True
        if status == STEP_TOO_SMALL:
            return status, t, y, h_next, nfev, steps, out, k, records_array(events, 4), h_abs
        for q in range(n):
            if not math.isfinite(y_new[q]):
                records = records_array(events, 4)
                return NON_FINITE, t_new, y, h_next, nfev, steps, out, k, records, 0.0
        if t_new < t_stop:
            h_next = h_abs
        chain_forces(t_new, y_new, model, f1)
        hermite(h, y, f0, y_new, f1, Q)
        end, t_end, k = accepted_tail(t, h, t_new, y, Q, model, samples, out, k, scratch, point,
                                      stats, events)
        nfev += 3
        steps += 1
        if end != _NOTHING:
            return (STOPPED, t_end, point, h_next, nfev, steps, out, k, records_array(events, 4),
                    end)
        t = t_new
        y[:] = y_new
        f0[:] = f1
        if t >= t_stop or steps >= max_steps:
            return DONE, t, y, h_next, nfev, steps, out, k, records_array(events, 4), 0.0


class ImplicitChainIntegrator(ChainIntegrator):
    """`ChainIntegrator` with ROS34PW2 between topology changes (`lumped_integrator: implicit`)."""

    kernel = staticmethod(run)
