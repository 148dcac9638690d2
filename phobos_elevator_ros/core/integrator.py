"""Integration of the elevator with SciPy's DOP853, with the run's events detected per step.

The solver is imported here only, so that it can be swapped. Each call of `advance` starts a
fresh solver (the reel law's acceleration jumps at its phase boundaries, and the ROS dynamics
node changes the law every control period), from the last accepted step size, then for every
accepted step it
- refuses a non-finite state (IntegrationError),
- tracks the tensions' extremes (also inside the step, refined by a bounded Brent search where
  a new extreme lies) and finds, by Brent's method on the dense output, the instants
  where a tension crosses zero (slack), where an angle rate changes sign (swing extrema, kept
  for the oscillation envelope) and where |theta| reaches the swing limit,
- samples the state at the requested output times.
"""

from dataclasses import dataclass, field
import math

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq, minimize_scalar

from .elevator_dynamics import Elevator, rhs, tensions
from .errors import IntegrationError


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


class ElevatorIntegrator:
    """Advances (t, y) of an `Elevator`, logging events into `log`."""

    def __init__(self, elevator: Elevator, t0: float, y0, options: SolverOptions = SolverOptions()):
        self.elevator = elevator
        self.options = options
        self.t = float(t0)
        self.y = np.array(y0, dtype=float)
        self.log = RunLog()
        self.stopped: Event | None = None
        self._step = None
        self._slack = [False, False]
        self._observe_point(self.t, self.y)
        o = options
        self._atol = np.array((o.atol, o.atol, o.atol, o.atol * o.rate_scale, o.atol * o.rate_scale))

    def _observe_point(self, t, y):
        t1, t2 = tensions(t, y, self.elevator)
        log = self.log
        for i, tension in enumerate((t1, t2)):
            log.tension_min[i] = min(log.tension_min[i], tension)
            log.tension_max[i] = max(log.tension_max[i], tension)
        return t1, t2

    def advance(self, t_stop: float, sample_times=()) -> bool:
        """Integrate up to t_stop (or an earlier stopping event); sample at `sample_times`.

        Returns False when a stopping event ended the run (see `stopped`).
        """
        if self.stopped is not None:
            return False
        if t_stop <= self.t:
            return True
        samples = [s for s in sample_times if self.t < s <= t_stop]
        fun = lambda t, y: rhs(t, y, self.elevator)  # noqa: E731
        # a restart begins with the last accepted step size rather than a fresh guess
        first = None if self._step is None else min(self._step, t_stop - self.t)
        solver = DOP853(fun, self.t, self.y, t_stop, rtol=self.options.rtol, atol=self._atol,
                        max_step=self.options.max_step, first_step=first)
        k = 0
        while solver.status == 'running':
            message = solver.step()
            if solver.status == 'failed':
                raise IntegrationError(f'DOP853 failed at t = {solver.t:.6g} s: {message}')
            t_new, y_new = solver.t, solver.y
            if not np.all(np.isfinite(y_new)):
                raise IntegrationError(f'non-finite state at t = {t_new:.6g} s: {y_new}')
            dense = solver.dense_output()
            if solver.t < t_stop:          # the last step is cut short by t_stop: not typical
                self._step = solver.step_size
            t_end = self._scan_step(solver.t_old, t_new, dense)
            while k < len(samples) and samples[k] <= t_end:
                self.log.t.append(samples[k])
                self.log.y.append(dense(samples[k]))
                k += 1
            self.log.steps += 1
            if t_end < t_new:
                self.t, self.y = t_end, dense(t_end)
                self.log.nfev += solver.nfev
                return False
        self.log.nfev += solver.nfev
        self.t, self.y = solver.t, solver.y.copy()
        return True

    def _track_tension_extremes(self, t_old, t_new, dense):
        """Tension extremes inside a step: three interior samples, and where one of them
        beats the run's extreme so far, Brent's bounded search around it."""
        el, log = self.elevator, self.log
        ts = [t_old + (t_new - t_old) * q for q in (0.0, 0.25, 0.5, 0.75, 1.0)]
        values = [tensions(t, dense(t), el) for t in ts]
        for i in (0, 1):
            column = [v[i] for v in values]
            for sign, record in ((1.0, log.tension_max), (-1.0, log.tension_min)):
                k = max(range(1, 4), key=lambda j: sign * column[j])
                if sign * column[k] <= sign * record[i] or \
                        sign * column[k] < max(sign * column[k - 1], sign * column[k + 1]):
                    continue
                best = minimize_scalar(lambda t: -sign * tensions(t, dense(t), el)[i],
                                       bounds=(ts[k - 1], ts[k + 1]), method='bounded',
                                       options={'xatol': 1e-6 * (t_new - t_old) + 1e-9})
                record[i] = sign * max(sign * column[k], -best.fun)

    def _scan_step(self, t_old, t_new, dense) -> float:
        """Log what happens within one accepted step; return the time the run reaches."""
        el, log, opts = self.elevator, self.log, self.options
        y_old, y_new = dense(t_old), dense(t_new)
        t1, t2 = self._observe_point(t_new, y_new)
        self._track_tension_extremes(t_old, t_new, dense)
        stop_at, stop_event = t_new, None
        # swing extrema: th_i' changes sign
        for i in (0, 1):
            if y_old[3 + i] * y_new[3 + i] < 0.0:
                te = brentq(lambda t: dense(t)[3 + i], t_old, t_new, xtol=1e-9)
                law = el.law1 if i == 0 else el.law2
                log.extrema[i].append((te, float(dense(te)[1 + i]), law(te)[0]))
        # slack: a tension reaches zero
        for i, tension in enumerate((t1, t2)):
            if tension <= 0.0 and not self._slack[i]:
                before = tensions(t_old, y_old, el)[i]
                ts = t_new if before <= 0.0 else brentq(
                    lambda t: tensions(t, dense(t), el)[i], t_old, t_new, xtol=1e-9)
                self._slack[i] = True
                log.slack_events += 1
                event = Event('slack', ts, i + 1, {'l_m': (el.law1, el.law2)[i](ts)[0]})
                log.events.append(event)
                if opts.on_slack == 'stop' and ts < stop_at:
                    stop_at, stop_event = ts, event
            elif tension > 0.0:
                self._slack[i] = False
        # swing limit
        for i in (0, 1):
            if abs(y_new[1 + i]) >= opts.max_swing:
                g = lambda t: abs(dense(t)[1 + i]) - opts.max_swing  # noqa: E731
                ts = t_new if g(t_old) >= 0.0 else brentq(g, t_old, t_new, xtol=1e-9)
                if ts < stop_at:
                    event = Event('swing_limit', ts, i + 1,
                                  {'theta_rad': float(dense(ts)[1 + i]),
                                   'l_m': (el.law1, el.law2)[i](ts)[0]})
                    stop_at, stop_event = ts, event
        if stop_event is not None:
            if stop_event.kind != 'slack':
                log.events.append(stop_event)
            self.stopped = stop_event
        return stop_at
