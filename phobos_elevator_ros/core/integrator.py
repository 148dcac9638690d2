"""Integration of the elevator by DOP853, compiled with Numba, with the run's events per step.

The scheme is Dormand and Prince's 8(5,3) pair with its 7th-order dense output (Hairer,
Norsett and Wanner, Solving ODEs I, sec. II.5 and II.6), with the coefficients of SciPy's own
DOP853 and the same step-size control (safety 0.9, factors 0.2 to 10, error exponent -1/8,
Hairer's initial step), so that it takes the steps `scipy.integrate.DOP853` would take; what is
compiled is the loop around the right-hand side, which in SciPy runs in Python.

Each call of `advance` starts afresh (the reel law's acceleration jumps at its phase
boundaries, and the ROS dynamics node changes the law every control period) from the last
accepted step size, then for every accepted step it
- refuses a non-finite state or a non-positive length (IntegrationError),
- tracks the tensions' extremes (at five points of the step, refined by a golden-section
  search where a new extreme lies inside) and finds by bisection on the dense output the
  instants where a tension crosses zero (slack), where an angle rate changes sign (swing
  extrema, kept for the oscillation envelope) and where |theta| reaches the swing limit,
- samples the state at the requested output times.
"""

from dataclasses import dataclass, field
import math

from numba import njit, types
from numba.typed import List
import numpy as np
# the Butcher tableau of DOP853 (Hairer's dop853.f), as SciPy tabulates it
from scipy.integrate._ivp import dop853_coefficients as tableau

from .elevator_dynamics import Elevator, length_error, solve, tensions
from .errors import IntegrationError
from .reel_law import law_eval

_N_STAGES = tableau.N_STAGES                 # 12 stages, plus f at the new point
_A = np.ascontiguousarray(tableau.A)         # 16 x 16, the last 3 rows for the dense output
_B = np.ascontiguousarray(tableau.B)
_C = np.ascontiguousarray(tableau.C)
_E3 = np.ascontiguousarray(tableau.E3)
_E5 = np.ascontiguousarray(tableau.E5)
_D = np.ascontiguousarray(tableau.D)
_SAFETY, _MIN_FACTOR, _MAX_FACTOR, _EXPONENT = 0.9, 0.2, 10.0, -1.0 / 8.0
_XTOL = 1e-9                                 # s, for the instants of events

# statuses of the compiled loop
DONE, STOPPED, STEP_TOO_SMALL, NON_FINITE, LENGTH = 0, 1, 2, 3, 4
SLACK, SWING_LIMIT = 0.0, 1.0
_EXTREMUM = types.UniTuple(types.float64, 4)  # (segment index, t, theta, l)
_EVENT = types.UniTuple(types.float64, 5)     # (kind, t, segment, detail 1, detail 2)


@dataclass(frozen=True)
class SolverOptions:
    """Tolerances: `atol` applies to f and the angles (rad), `atol * rate_scale` to the rates."""

    rtol: float = 1e-10
    atol: float = 1e-10
    rate_scale: float = 1e-3     # s^-1: typical angle rate per radian of swing
    max_step: float = math.inf
    on_slack: str = 'stop'       # 'stop' or 'continue'
    max_swing: float = math.pi / 2.0


@dataclass
class Event:
    """Something that happened at sim time `t`: kind, segment (1 or 2, or 0) and detail."""

    kind: str
    t: float
    segment: int = 0
    detail: dict = field(default_factory=dict)


@dataclass
class RunLog:
    """What the integrator saw: samples, extrema, events and counters."""

    t: list = field(default_factory=list)
    y: list = field(default_factory=list)
    extrema: list = field(default_factory=lambda: ([], []))  # per segment: (t, theta, l)
    events: list = field(default_factory=list)
    tension_min: list = field(default_factory=lambda: [math.inf, math.inf])
    tension_max: list = field(default_factory=lambda: [-math.inf, -math.inf])
    slack_events: int = 0
    nfev: int = 0
    steps: int = 0


# -- the compiled scheme ----------------------------------------------------------------------
@njit(cache=True)
def _derivative(t, y, model, out):
    """dy/dt into `out`; returns min(l1, l2) for the caller's check."""
    s = solve(t, y, model[0], model[1], model[2])
    out[0] = s[4]
    out[1] = y[3]
    out[2] = y[4]
    out[3] = s[0]
    out[4] = s[1]
    return min(s[13], s[14])


@njit(cache=True)
def _stage(t, y, h, K, s, model, tmp):
    """Stage s: K[s] = f(t + c_s h, y + h sum_q a_sq K[q]); returns min(l1, l2) there."""
    for j in range(y.shape[0]):
        acc = 0.0
        for q in range(s):
            acc += _A[s, q] * K[q, j]
        tmp[j] = y[j] + h * acc
    return _derivative(t + _C[s] * h, tmp, model, K[s])


@njit(cache=True)
def _rk_step(t, y, h, K, model, y_new, tmp):
    """One DOP853 step of size h from (t, y), K[0] = f(t, y); K[12] = f(t + h, y_new).
    Returns (min length seen, t where it was seen)."""
    lmin, t_at = math.inf, t
    for s in range(1, _N_STAGES):
        ls = _stage(t, y, h, K, s, model, tmp)
        if ls < lmin:
            lmin, t_at = ls, t + _C[s] * h
    for j in range(y.shape[0]):
        acc = 0.0
        for q in range(_N_STAGES):
            acc += _B[q] * K[q, j]
        y_new[j] = y[j] + h * acc
    ls = _derivative(t + h, y_new, model, K[_N_STAGES])
    if ls < lmin:
        lmin, t_at = ls, t + h
    return lmin, t_at


@njit(cache=True)
def _error_norm(K, h, y, y_new, rtol, atol):
    """Hairer's combined 5th/3rd-order error estimate, RMS-scaled by atol + rtol |y|."""
    e5, e3 = 0.0, 0.0
    n = y.shape[0]
    for j in range(n):
        scale = atol[j] + max(abs(y[j]), abs(y_new[j])) * rtol
        a5, a3 = 0.0, 0.0
        for q in range(_N_STAGES + 1):
            a5 += K[q, j] * _E5[q]
            a3 += K[q, j] * _E3[q]
        e5 += (a5 / scale) ** 2
        e3 += (a3 / scale) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n)


@njit(cache=True)
def _initial_step(t, y, f, t_stop, max_step, rtol, atol, model):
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
    _derivative(t + h0, y1, model, f1)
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
def _dense_coefficients(t_old, y_old, h, K, y_new, model, F, tmp):
    """The 7th-order interpolant of the step (three more stages), into F (7 x n)."""
    for s in range(_N_STAGES + 1, 16):
        _stage(t_old, y_old, h, K, s, model, tmp)
    for j in range(y_old.shape[0]):
        delta = y_new[j] - y_old[j]
        F[0, j] = delta
        F[1, j] = h * K[0, j] - delta
        F[2, j] = 2.0 * delta - h * (K[_N_STAGES, j] + K[0, j])
        for i in range(4):
            acc = 0.0
            for q in range(16):
                acc += _D[i, q] * K[q, j]
            F[3 + i, j] = h * acc


@njit(cache=True)
def _dense(t_old, h, y_old, F, t, out):
    """The interpolant at t, into out."""
    x = (t - t_old) / h
    for j in range(y_old.shape[0]):
        acc = 0.0
        for i in range(7):
            acc += F[6 - i, j]
            acc *= x if i % 2 == 0 else 1.0 - x
        out[j] = acc + y_old[j]
    return out


# -- the compiled event scan -------------------------------------------------------------------
@njit(cache=True)
def _length(law, t):
    return law_eval(law, t)[0]


@njit(cache=True)
def _tension(t, step, model, i, tmp):
    """T_i (i = 0 or 1) on the interpolant of `step` = (t_old, h, y_old, F)."""
    _dense(step[0], step[1], step[2], step[3], t, tmp)
    return solve(t, tmp, model[0], model[1], model[2])[2 + i]


@njit(cache=True)
def _component(t, step, j, tmp):
    return _dense(step[0], step[1], step[2], step[3], t, tmp)[j]


@njit(cache=True)
def _root(what, i, a, b, fa, step, model, limit, tmp):
    """Bisection for the instant in [a, b] where quantity `what` changes sign, given its value
    fa at a: 0 = T_i, 1 = rate of theta_i, 2 = |theta_i| - limit."""
    while b - a > _XTOL + 4.4e-16 * abs(b):
        m = 0.5 * (a + b)
        if what == 0:
            fm = _tension(m, step, model, i, tmp)
        elif what == 1:
            fm = _component(m, step, 3 + i, tmp)
        else:
            fm = abs(_component(m, step, 1 + i, tmp)) - limit
        if (fm > 0.0) == (fa > 0.0):
            a, fa = m, fm
        else:
            b = m
    return 0.5 * (a + b)


@njit(cache=True)
def _golden_max(a, b, sign, i, step, model, tmp):
    """Largest sign * T_i on [a, b] by golden-section search, to 1e-6 of the step + 1e-9 s."""
    xtol = 1e-6 * step[1] + 1e-9
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    c, d = b - g * (b - a), a + g * (b - a)
    fc = sign * _tension(c, step, model, i, tmp)
    fd = sign * _tension(d, step, model, i, tmp)
    best = max(fc, fd)
    while b - a > xtol:
        if fc > fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = sign * _tension(c, step, model, i, tmp)
            best = max(best, fc)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = sign * _tension(d, step, model, i, tmp)
            best = max(best, fd)
    return best


@njit(cache=True)
def _track_tension_extremes(t_old, t_new, step, model, tmin, tmax, tmp):
    """Tension extremes inside a step: five samples, and where an interior one beats the run's
    extreme so far and its neighbours, a golden-section search around it."""
    ts = np.empty(5)
    col = np.empty((5, 2))
    for q in range(5):
        ts[q] = t_old + (t_new - t_old) * 0.25 * q
        col[q, 0] = _tension(ts[q], step, model, 0, tmp)
        col[q, 1] = _tension(ts[q], step, model, 1, tmp)
    for i in range(2):
        for sign in (1.0, -1.0):
            k = 1
            for j in (2, 3):
                if sign * col[j, i] > sign * col[k, i]:
                    k = j
            record = tmax[i] if sign > 0.0 else tmin[i]
            v = sign * col[k, i]
            if v <= sign * record or v < max(sign * col[k - 1, i], sign * col[k + 1, i]):
                continue
            best = max(v, _golden_max(ts[k - 1], ts[k + 1], sign, i, step, model, tmp))
            if sign > 0.0:
                tmax[i] = best
            else:
                tmin[i] = -best


@njit(cache=True)
def _scan_step(t_old, t_new, step, y_old, y_new, model, max_swing, stop_on_slack, slack,
               tmin, tmax, extrema, events, tmp):
    """Log what happens within one accepted step; return (the time the run reaches, whether
    a stopping event ended it there, that event)."""
    law1, law2 = model[1], model[2]
    s_new = solve(t_new, y_new, model[0], law1, law2)
    for i in range(2):
        tmin[i] = min(tmin[i], s_new[2 + i])
        tmax[i] = max(tmax[i], s_new[2 + i])
    _track_tension_extremes(t_old, t_new, step, model, tmin, tmax, tmp)
    stop_at, stopped, stop_is_slack = t_new, False, False
    stop_event = (0.0, 0.0, 0.0, 0.0, 0.0)
    for i in range(2):            # swing extrema: th_i' changes sign
        if y_old[3 + i] * y_new[3 + i] < 0.0:
            te = _root(1, i, t_old, t_new, y_old[3 + i], step, model, 0.0, tmp)
            theta = _component(te, step, 1 + i, tmp)
            length = (_length(law1, te) if i == 0 else _length(law2, te))
            extrema.append((float(i), te, theta, length))
    s_old = solve(t_old, y_old, model[0], law1, law2)
    for i in range(2):            # slack: a tension reaches zero
        tension = s_new[2 + i]
        if tension <= 0.0 and slack[i] == 0.0:
            before = s_old[2 + i]
            ts = t_new if before <= 0.0 else _root(0, i, t_old, t_new, before, step, model,
                                                   0.0, tmp)
            slack[i] = 1.0
            length = _length(law1, ts) if i == 0 else _length(law2, ts)
            event = (SLACK, ts, float(i + 1), length, 0.0)
            events.append(event)
            if stop_on_slack and ts < stop_at:
                stop_at, stopped, stop_is_slack, stop_event = ts, True, True, event
        elif tension > 0.0:
            slack[i] = 0.0
    for i in range(2):            # swing limit
        if abs(y_new[1 + i]) >= max_swing:
            g_old = abs(y_old[1 + i]) - max_swing
            ts = t_new if g_old >= 0.0 else _root(2, i, t_old, t_new, g_old, step, model,
                                                  max_swing, tmp)
            if ts < stop_at:
                theta = _component(ts, step, 1 + i, tmp)
                length = _length(law1, ts) if i == 0 else _length(law2, ts)
                stop_at, stopped, stop_is_slack = ts, True, False
                stop_event = (SWING_LIMIT, ts, float(i + 1), theta, length)
    if stopped and not stop_is_slack:
        events.append(stop_event)
    return stop_at, stopped, stop_event


@njit(cache=True)
def _rows(records, width):
    """A typed list of tuples as an array (cheaper to hand back to Python than the list)."""
    out = np.empty((len(records), width))
    for i, record in enumerate(records):
        for j in range(width):
            out[i, j] = record[j]
    return out


@njit(cache=True)
def _run(t, y0, t_stop, h_abs, model, rtol, atol, max_step, max_swing, stop_on_slack,
         samples, slack, tmin, tmax):
    """Integrate from (t, y0) to t_stop or a stopping event. Returns (status, t, y, next step
    size, RHS evaluations, steps, sampled states, their count, extrema, events, detail): the
    detail is the stopping event if status is STOPPED, else the failure's value first."""
    out = np.empty((samples.shape[0], y0.shape[0]))
    extrema = List.empty_list(_EXTREMUM)
    events = List.empty_list(_EVENT)
    status, t, y, h_next, nfev, steps, k, detail = _integrate(
        t, y0, t_stop, h_abs, model, rtol, atol, max_step, max_swing, stop_on_slack, samples,
        slack, tmin, tmax, out, extrema, events)
    return (status, t, y, h_next, nfev, steps, out, k, _rows(extrema, 4), _rows(events, 5),
            detail)


@njit(cache=True)
def _integrate(t, y0, t_stop, h_abs, model, rtol, atol, max_step, max_swing, stop_on_slack,
               samples, slack, tmin, tmax, out, extrema, events):
    """The step loop of `_run`, filling `out` (samples), `extrema` and `events`."""
    n = y0.shape[0]
    y = y0.copy()
    K = np.zeros((16, n))
    F = np.zeros((7, n))
    y_new, tmp, tmp2 = np.empty(n), np.empty(n), np.empty(n)
    k, steps = 0, 0
    lmin = _derivative(t, y, model, K[0])
    nfev = 1
    if not lmin > 0.0:
        return LENGTH, t, y, h_abs, nfev, steps, k, (lmin, 0.0, 0.0, 0.0, 0.0)
    if not h_abs > 0.0:
        h_abs = _initial_step(t, y, K[0], t_stop, max_step, rtol, atol, model)
        nfev += 1
    h_next = h_abs
    while True:
        min_step = 10.0 * abs(np.nextafter(t, math.inf) - t)
        h_abs = min(h_abs, max_step)
        if h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                return STEP_TOO_SMALL, t, y, h_next, nfev, steps, k, (h_abs, 0.0, 0.0, 0.0, 0.0)
            t_new = min(t + h_abs, t_stop)
            h = t_new - t
            h_abs = abs(h)
            lmin, t_at = _rk_step(t, y, h, K, model, y_new, tmp)
            nfev += _N_STAGES
            if not lmin > 0.0:
                return LENGTH, t_at, y, h_next, nfev, steps, k, (lmin, 0.0, 0.0, 0.0, 0.0)
            err = _error_norm(K, h, y, y_new, rtol, atol)
            if not math.isfinite(err):
                err = math.inf
            if err < 1.0:
                factor = _MAX_FACTOR if err == 0.0 else min(_MAX_FACTOR,
                                                           _SAFETY * err ** _EXPONENT)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                break
            h_abs *= max(_MIN_FACTOR, _SAFETY * err ** _EXPONENT)
            rejected = True
        for j in range(n):
            if not math.isfinite(y_new[j]):
                return NON_FINITE, t_new, y_new, h_next, nfev, steps, k, (0.0, 0.0, 0.0, 0.0, 0.0)
        if t_new < t_stop:        # the last step is cut short by t_stop: not typical
            h_next = h_abs
        _dense_coefficients(t, y, h, K, y_new, model, F, tmp)
        nfev += 3
        step = (t, h, y, F)
        t_end, stopped, stop_event = _scan_step(t, t_new, step, y, y_new, model, max_swing,
                                                stop_on_slack, slack, tmin, tmax, extrema,
                                                events, tmp2)
        while k < samples.shape[0] and samples[k] <= t_end:
            _dense(t, h, y, F, samples[k], out[k])
            k += 1
        steps += 1
        if stopped:
            y_end = np.empty(n)
            _dense(t, h, y, F, t_end, y_end)
            return STOPPED, t_end, y_end, h_next, nfev, steps, k, stop_event
        t = t_new
        y[:] = y_new
        K[0, :] = K[_N_STAGES, :]
        if t >= t_stop:
            return DONE, t, y, h_next, nfev, steps, k, (0.0, 0.0, 0.0, 0.0, 0.0)


class ElevatorIntegrator:
    """Advances (t, y) of an `Elevator`, logging events into `log`."""

    def __init__(self, elevator: Elevator, t0: float, y0, options: SolverOptions = SolverOptions()):
        self.elevator = elevator
        self.options = options
        self.t = float(t0)
        self.y = np.array(y0, dtype=float)
        self.log = RunLog()
        self.stopped: Event | None = None
        self._step = 0.0                 # 0: no step taken yet, start from Hairer's guess
        self._slack = np.zeros(2)
        o = options
        self._atol = np.array((o.atol, o.atol, o.atol, o.atol * o.rate_scale, o.atol * o.rate_scale))
        self._tmin = np.full(2, math.inf)
        self._tmax = np.full(2, -math.inf)
        t1, t2 = tensions(self.t, self.y, elevator)
        self._tmin[:] = self._tmax[:] = (t1, t2)
        self._publish_extremes()

    def _publish_extremes(self):
        self.log.tension_min[:] = self._tmin.tolist()
        self.log.tension_max[:] = self._tmax.tolist()

    def advance(self, t_stop: float, sample_times=()) -> bool:
        """Integrate up to t_stop (or an earlier stopping event); sample at `sample_times`
        (ascending). Returns False when a stopping event ended the run (see `stopped`)."""
        if self.stopped is not None:
            return False
        if t_stop <= self.t:
            return True
        samples = np.array([s for s in sample_times if self.t < s <= t_stop], dtype=float)
        o = self.options
        status, t, y, h_next, nfev, steps, out, k, extrema, events, detail = _run(
            self.t, self.y, float(t_stop), self._step, self.elevator.packed, o.rtol, self._atol,
            o.max_step, o.max_swing, o.on_slack == 'stop', samples, self._slack, self._tmin,
            self._tmax)
        log = self.log
        log.nfev += nfev
        log.steps += steps
        self._step = h_next
        self._publish_extremes()
        log.t.extend(samples[:k].tolist())
        log.y.extend(out[:k])
        for i, te, theta, length in extrema.tolist():
            log.extrema[int(i)].append((te, theta, length))
        for event in events.tolist():
            log.slack_events += event[0] == SLACK
            log.events.append(_event(event))
        if status == LENGTH:
            raise IntegrationError(length_error(detail[0], t))
        if status == STEP_TOO_SMALL:
            raise IntegrationError(f'DOP853 failed at t = {t:.6g} s: Required step size is '
                                   f'less than spacing between numbers ({detail[0]:.3g} s).')
        if status == NON_FINITE:
            raise IntegrationError(f'non-finite state at t = {t:.6g} s: {y}')
        self.t, self.y = float(t), y
        if status == STOPPED:
            self.stopped = _event(detail)
            return False
        return True


def _event(record) -> Event:
    """An Event from the compiled loop's (kind, t, segment, detail 1, detail 2)."""
    kind, t, segment, d1, d2 = record
    if kind == SLACK:
        return Event('slack', t, int(segment), {'l_m': d1})
    return Event('swing_limit', t, int(segment), {'theta_rad': d1, 'l_m': d2})
