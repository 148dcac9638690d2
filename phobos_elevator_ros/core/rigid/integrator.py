"""Integration of the elevator with the compiled DOP853 of `dop853`, events scanned per step.

Each call of `advance` starts afresh (the reel law's acceleration jumps at its phase
boundaries, and the ROS dynamics node changes the law every control period) from the last
accepted step size, then for every accepted step it
- refuses a non-finite state or a non-positive length (IntegrationError),
- tracks the tensions' extremes (at five points of the step, refined by a golden-section
  search where a new extreme lies inside) and finds by bisection on the dense output the
  instants where a tension crosses zero (slack), where an angle rate changes sign (swing
  extrema, kept for the oscillation envelope) and where |theta| reaches the swing limit,
- samples the state at the requested output times.
The step loop (dop853's `integrate`, with the scan as its `observe_step`) is compiled, so no
Python runs between two steps.
"""

from dataclasses import dataclass, field
import math

from numba import types
from numba.extending import overload
from numba.typed import List
import numpy as np

from .dynamics import (
    Elevator,
    length_error,
    M_LAW1,
    M_LAW2,
    M_PARAMS,
    S_T1,
    solve,
    tensions,
    Y_TH1,
    Y_W1,
)
from ..control.reel_law import law_eval
from ..errors import IntegrationError
from ..integration.dop853 import dense, integrate, observe_step, records_array
from ..integration.kernel_cache import njit
from ..status import EventKind, SLACK, Status, STOPPED, SWING_LIMIT

_XTOL = 1e-9                                 # s, for the instants of events
_TENSION, _RATE, _SWING = 0, 1, 2            # what `_root` finds the zero of
_NO_LIMIT = 2 ** 62                          # steps: the run is not cut into chunks

_EXTREMUM = types.UniTuple(types.float64, 4)  # (segment index, t, theta, l)
_EVENT = types.UniTuple(types.float64, 5)     # (kind, t, segment, detail 1, detail 2)
# the fields of an _EVENT row: kind (EventKind), t (s), segment (1 or 2), its details: for
# SLACK l (m), for SWING_LIMIT theta (rad) and l (m)
E_KIND, E_T, E_SEGMENT, E_DETAIL1, E_DETAIL2 = 0, 1, 2, 3, 4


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

    kind: EventKind
    t: float
    segment: int = 0
    detail: dict = field(default_factory=dict)


def stop_reason(event: Event) -> str:
    """summary.json's termination reason for a run the stopping `event` ended."""
    return 'slack_segment' if event.kind == EventKind.SLACK else event.kind.label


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


# -- the compiled event scan -------------------------------------------------------------------
@njit(cache=True)
def _length(law, t):
    return law_eval(law, t)[0]


@njit(cache=True)
def _tension(t, step, model, i, tmp):
    """T_i (i = 0 or 1) on the interpolant of `step` = (t_old, h, y_old, F)."""
    t_old, h, y_old, F = step
    dense(t_old, h, y_old, F, t, tmp)
    return solve(t, tmp, model[M_PARAMS], model[M_LAW1], model[M_LAW2])[S_T1 + i]


@njit(cache=True)
def _component(t, step, j, tmp):
    t_old, h, y_old, F = step
    return dense(t_old, h, y_old, F, t, tmp)[j]


@njit(cache=True)
def _root(what, i, a, b, fa, step, model, limit, tmp):
    """Bisection for the instant in [a, b] where quantity `what` changes sign.

    Given its value fa at a: _TENSION = T_i, _RATE = rate of theta_i, _SWING = |theta_i| - limit.
    """
    while b - a > _XTOL + 4.4e-16 * abs(b):
        m = 0.5 * (a + b)
        if what == _TENSION:
            fm = _tension(m, step, model, i, tmp)
        elif what == _RATE:
            fm = _component(m, step, Y_W1 + i, tmp)
        else:
            fm = abs(_component(m, step, Y_TH1 + i, tmp)) - limit
        if (fm > 0.0) == (fa > 0.0):
            a, fa = m, fm
        else:
            b = m
    return 0.5 * (a + b)


@njit(cache=True)
def _golden_max(a, b, sign, i, step, model, tmp):
    """Largest sign * T_i on [a, b] by golden-section search, to 1e-6 of the step + 1e-9 s."""
    _, h, _, _ = step
    xtol = 1e-6 * h + 1e-9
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
    """Tension extremes inside a step.

    Five samples, and where an interior one beats the run's extreme so far and its neighbours, a
    golden-section search around it.
    """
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
    """Log what happens within one accepted step.

    Return (the time the run reaches, whether a stopping event ended it there, that event).
    """
    law1, law2 = model[M_LAW1], model[M_LAW2]
    s_new = solve(t_new, y_new, model[M_PARAMS], law1, law2)
    for i in range(2):
        tmin[i] = min(tmin[i], s_new[S_T1 + i])
        tmax[i] = max(tmax[i], s_new[S_T1 + i])
    _track_tension_extremes(t_old, t_new, step, model, tmin, tmax, tmp)
    stop_at, stopped, stop_is_slack = t_new, False, False
    stop_event = (0.0, 0.0, 0.0, 0.0, 0.0)
    for i in range(2):            # swing extrema: th_i' changes sign
        if y_old[Y_W1 + i] * y_new[Y_W1 + i] < 0.0:
            te = _root(_RATE, i, t_old, t_new, y_old[Y_W1 + i], step, model, 0.0, tmp)
            theta = _component(te, step, Y_TH1 + i, tmp)
            length = (_length(law1, te) if i == 0 else _length(law2, te))
            extrema.append((float(i), te, theta, length))
    s_old = solve(t_old, y_old, model[M_PARAMS], law1, law2)
    for i in range(2):            # slack: a tension reaches zero
        tension = s_new[S_T1 + i]
        if tension <= 0.0 and slack[i] == 0.0:
            before = s_old[S_T1 + i]
            ts = t_new if before <= 0.0 else _root(_TENSION, i, t_old, t_new, before, step,
                                                   model, 0.0, tmp)
            slack[i] = 1.0
            length = _length(law1, ts) if i == 0 else _length(law2, ts)
            event = (float(SLACK), ts, float(i + 1), length, 0.0)
            events.append(event)
            if stop_on_slack and ts < stop_at:
                stop_at, stopped, stop_is_slack, stop_event = ts, True, True, event
        elif tension > 0.0:
            slack[i] = 0.0
    for i in range(2):            # swing limit
        if abs(y_new[Y_TH1 + i]) >= max_swing:
            g_old = abs(y_old[Y_TH1 + i]) - max_swing
            ts = t_new if g_old >= 0.0 else _root(_SWING, i, t_old, t_new, g_old, step, model,
                                                  max_swing, tmp)
            if ts < stop_at:
                theta = _component(ts, step, Y_TH1 + i, tmp)
                length = _length(law1, ts) if i == 0 else _length(law2, ts)
                stop_at, stopped, stop_is_slack = ts, True, False
                stop_event = (float(SWING_LIMIT), ts, float(i + 1), theta, length)
    if stopped and not stop_is_slack:
        events.append(stop_event)
    return stop_at, stopped, stop_event


@overload(observe_step)
def _observe_step(t, h, t_new, y, y_new, F, model, watch):
    """dop853's hook for the elevator's model = Elevator.packed: `_scan_step` on the step.

    watch = (max_swing, stop_on_slack, slack, tmin, tmax, extrema, events, tmp, stop): `stop`
    takes the stopping event.
    """
    if not (isinstance(model, types.BaseTuple) and len(model) == 3):
        return None

    def implementation(t, h, t_new, y, y_new, F, model, watch):
        max_swing, stop_on_slack, slack, tmin, tmax, extrema, events, tmp, stop = watch
        t_end, stopped, stop_event = _scan_step(t, t_new, (t, h, y, F), y, y_new, model,
                                                max_swing, stop_on_slack, slack, tmin, tmax,
                                                extrema, events, tmp)
        if not stopped:
            return t_end, False, y_new, 0
        for j in range(5):
            stop[j] = stop_event[j]
        y_end = np.empty(y.shape[0])
        dense(t, h, y, F, t_end, y_end)
        return t_end, True, y_end, 0
    return implementation


@njit(cache=True)
def _run(t, y0, t_stop, h_abs, model, rtol, atol, max_step, max_swing, stop_on_slack,
         samples, slack, tmin, tmax):
    """Integrate from (t, y0) to t_stop or a stopping event (dop853's `integrate`).

    Returns (status, t, y, next step size, RHS evaluations, steps, sampled states, their count,
    extrema, events, detail): the detail is the stopping event if status is STOPPED, else the
    failure's value first.
    """
    n = y0.shape[0]
    out = np.empty((samples.shape[0], n))
    extrema = List.empty_list(_EXTREMUM)
    events = List.empty_list(_EVENT)
    stop = np.zeros(5)
    watch = (max_swing, stop_on_slack, slack, tmin, tmax, extrema, events, np.empty(n), stop)
    status, t, y, h_next, nfev, steps, k, value = integrate(
        t, y0, t_stop, h_abs, model, rtol, atol, max_step, np.zeros((16, n)), samples, out,
        watch, False, _NO_LIMIT)
    detail = ((stop[0], stop[1], stop[2], stop[3], stop[4]) if status == STOPPED
              else (value, 0.0, 0.0, 0.0, 0.0))
    return (status, t, y, h_next, nfev, steps, out, k, records_array(extrema, 4),
            records_array(events, 5), detail)


class ElevatorIntegrator:
    """Advances (t, y) of an `Elevator`, logging events into `log`."""

    def __init__(self, elevator: Elevator, t0: float, y0,
                 options: SolverOptions = SolverOptions()):
        self.elevator = elevator
        self.options = options
        self.t = float(t0)
        self.y = np.array(y0, dtype=float)
        self.log = RunLog()
        self.stopped: Event | None = None
        self._step = 0.0                 # 0: no step taken yet, start from Hairer's guess
        self._slack = np.zeros(2)
        o = options
        rates = o.atol * o.rate_scale
        self._atol = np.array((o.atol, o.atol, o.atol, rates, rates))
        self._tmin = np.array(tensions(self.t, self.y, elevator))   # the run's extremes so far
        self._tmax = self._tmin.copy()
        self._publish_extremes()

    def stop_slack_checks(self, segment: int):
        """Check segment (1 or 2) for slack no more: its mass left (a release), T = 0 is no event.

        Marked as slack already, the scan reports no new start; with no mass at its end its
        tension stays zero, so the mark is never cleared.
        """
        self._slack[segment - 1] = 1.0

    def _publish_extremes(self):
        self.log.tension_min[:] = self._tmin.tolist()
        self.log.tension_max[:] = self._tmax.tolist()

    def advance(self, t_stop: float, sample_times=()) -> bool:
        """Integrate up to t_stop (or an earlier stopping event).

        Sample at `sample_times` (ascending). Returns False when a stopping event ended the run
        (see `stopped`).
        """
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
            log.slack_events += event[E_KIND] == SLACK
            log.events.append(_event(event))
        status = Status(status)
        if status == Status.GUARD:
            raise IntegrationError(length_error(detail[0], t))
        if status == Status.STEP_TOO_SMALL:
            raise IntegrationError(f'DOP853 failed at t = {t:.6g} s: Required step size is '
                                   f'less than spacing between numbers ({detail[0]:.3g} s).')
        if status == Status.NON_FINITE:
            raise IntegrationError(f'non-finite state at t = {t:.6g} s: {y}')
        self.t, self.y = float(t), y
        if status == Status.STOPPED:
            self.stopped = _event(detail)
            return False
        return True


def _event(record) -> Event:
    """Return an Event from a row of the compiled loop (E_KIND..E_DETAIL2)."""
    kind, t, segment = EventKind(int(record[E_KIND])), record[E_T], int(record[E_SEGMENT])
    if kind == EventKind.SLACK:
        return Event(kind, t, segment, {'l_m': record[E_DETAIL1]})
    return Event(kind, t, segment, {'theta_rad': record[E_DETAIL1], 'l_m': record[E_DETAIL2]})
