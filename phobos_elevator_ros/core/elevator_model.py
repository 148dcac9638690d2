"""The elevator as the ROS graph steps it: one interface over the rigid and the lumped tether.

`RigidElevator` (the paper's two massless segments) and `LumpedElevator` (the elastic chain of
`lumped.tether`) take a scenario, take the reeled segment's length law period by period
(`set_reeled_law`), advance to a stop time sampling at given instants (`advance`) and describe
each sample as the graph publishes it (`Sample`), in the Phobos-fixed frame: origin Phobos's
centre, x from Mars towards Phobos, z along the orbit normal.
"""

from dataclasses import dataclass, replace
import math

import numpy as np

from .lumped.integrator import (
    ChainIntegrator,
    ST_PHI,
    ST_SLACK,
    ST_TMAX,
    ST_TMAX_S,
    ST_TMAX_T,
    ST_TMIN,
    ST_TOP_MAX,
    ST_TOP_MIN,
)
from .lumped.simulation import chain_integrator, chain_release_state, chord_state
from .lumped.tether import m1_node, positions, tensions
from .rigid.dynamics import evaluate
from .rigid.integrator import ElevatorIntegrator, stop_reason
from .rigid.simulation import (
    build_elevator,
    initial_state,
    release_state,
    solver_options,
    with_reel,
)
from .scenario import Scenario
from .status import EventKind


@dataclass(frozen=True)
class Sample:
    """One instant of the run as published.

    The true anomaly f of Phobos's orbit; chord angles (rad) and rates (rad/s) of both segments,
    their lengths (m) and rates (m/s), the top element's tension of each (N); the tether's polyline
    `points` (anchor first, then every node, m) with the tension (N) and stretched length (m) of
    the element ending at each point; `masses` the rows of `points` that are the climber/station
    and the end-mass (while attached).
    """

    t: float
    f: float
    theta: tuple
    theta_rate: tuple
    lengths: tuple          # ((l1, l1'), (l2, l2'))
    tensions: tuple         # (T1, T2)
    points: np.ndarray      # (n + 1, 3)
    element_tensions: np.ndarray   # (n,)
    element_lengths: np.ndarray    # (n,)
    masses: tuple           # indices into points
    first_of_segment2: int  # index of segment 2's first element


@dataclass(frozen=True)
class TetherEvent:
    """Something the run met inside a step: diagnostics level name, message, key values."""

    t: float
    level: str              # 'WARN' or 'ERROR'
    message: str
    values: dict


def _anchor(s: Scenario) -> np.ndarray:
    return np.array((-s.anchor_radius_m, 0.0, 0.0))


class _Model:
    """What both models share: the scenario's `Elevator` with the reeled segment's law.

    The other segment's law follows: constant, or the classical complement.
    """

    def __init__(self, s: Scenario, reeled_law):
        self.scenario = s
        self.elevator = build_elevator(s)[0]
        self.attached = True
        self.theta_range = [[math.inf, -math.inf], [math.inf, -math.inf]]
        self._events_seen = 0
        self.elevator = with_reel(self.elevator, s, reeled_law)

    def reeled_law(self):
        el = self.elevator
        return el.law1 if self.scenario.reeled_segment == 1 else el.law2

    @property
    def t(self) -> float:
        return self.integrator.t

    def _track_angle(self, i: int, theta: float):
        """Widen segment i's (0 or 1) range of chord angles to include theta."""
        low, high = self.theta_range[i]
        self.theta_range[i] = [min(low, theta), max(high, theta)]


class RigidElevator(_Model):
    """The paper's model: `ElevatorIntegrator` on two massless, rigid segments."""

    def __init__(self, s: Scenario, reeled_law):
        super().__init__(s, reeled_law)
        self.integrator = ElevatorIntegrator(self.elevator, 0.0, initial_state(s),
                                             solver_options(s))

    def warm_up(self):
        """Compile (or load) the kernels now, not inside the first control period."""
        s = self.scenario
        ElevatorIntegrator(self.elevator, 0.0, initial_state(s), solver_options(s)).advance(
            1e-3, [1e-3])

    def set_reeled_law(self, law):
        self.elevator = with_reel(self.elevator, self.scenario, law)
        self.integrator.elevator = self.elevator

    def advance(self, t_stop: float, stamps) -> tuple:
        """Integrate to t_stop, sampling at `stamps`.

        (samples, events, end) with end None while the run goes on, else (termination reason,
        message) at the state `now()`.
        """
        log = self.integrator.log
        running = self.integrator.advance(t_stop, stamps)
        samples = [self.sample(t, y) for t, y in zip(log.t, log.y)]
        del log.t[:], log.y[:]
        for i in (0, 1):
            for _, theta, _ in log.extrema[i]:
                self._track_angle(i, theta)
            del log.extrema[i][:]
        events = [TetherEvent(e.t, 'ERROR', f'slack segment {e.segment}',
                              {'t_s': e.t, 'segment': e.segment, 'length_m': e.detail.get('l_m')})
                  for e in log.events[self._events_seen:] if e.kind == EventKind.SLACK]
        self._events_seen = len(log.events)
        if running:
            return samples, events, None
        stop = self.integrator.stopped
        return samples, events, (stop_reason(stop), f'{stop.kind.label} of segment '
                                                    f'{stop.segment} at t = {stop.t:.3f} s')

    def now(self) -> Sample:
        return self.sample(self.integrator.t, self.integrator.y)

    def sample(self, t: float, y) -> Sample:
        el, s = self.elevator, self.scenario
        _, _, t1, t2, k = evaluate(t, y, el)
        l1, l2 = el.law1(t), el.law2(t)
        phobos_x = el.orbit.nu * el.orbit.kinematics(y[0])[0]
        points = [_anchor(s), np.array((k.x1 - phobos_x, k.y1, 0.0))]
        if self.attached:
            points.append(np.array((k.x2 - phobos_x, k.y2, 0.0)))
        n = len(points) - 1
        return Sample(t, float(y[0]), (float(y[1]), float(y[2])), (float(y[3]), float(y[4])),
                      (tuple(l1[:2]), tuple(l2[:2])), (t1, t2), np.array(points),
                      np.array((t1, t2)[:n]), np.array((l1[0], l2[0])[:n]),
                      tuple(range(1, n + 1)), 1)

    def slack_segments(self, sample: Sample) -> list:
        return [i + 1 for i, tension in enumerate(sample.tensions)
                if tension <= 0.0 and (i == 0 or self.attached)]

    def release(self) -> np.ndarray:
        """Return the end-mass's state (f, x, y, vx, vy) now, in the elevator's orbit model.

        The end-mass leaves the model.
        """
        t, y = self.integrator.t, self.integrator.y
        z = release_state(self.scenario, self.elevator, t, y)
        self.attached = False
        self.elevator = replace(self.elevator, m2=0.0)
        self.integrator.elevator = self.elevator
        self.integrator.stop_slack_checks(2)
        return z

    def extremes(self) -> dict:
        """Return the run's counts and extremes so far, found inside the integrator's steps."""
        log = self.integrator.log
        return {'slack_events': log.slack_events, 'rhs_evals': log.nfev,
                'tension1_min_N': log.tension_min[0], 'tension1_max_N': log.tension_max[0],
                'tension2_min_N': log.tension_min[1], 'tension2_max_N': log.tension_max[1],
                'theta1_min_rad': self.theta_range[0][0],
                'theta1_max_rad': self.theta_range[0][1],
                'theta2_min_rad': self.theta_range[1][0],
                'theta2_max_rad': self.theta_range[1][1]}


# the chain loop's events as diagnostics: (level, message)
CHAIN_EVENTS = {EventKind.SLACK_START: ('WARN', 'segment {} slack'),
                EventKind.TAUT_AGAIN: ('WARN', 'segment {} taut again'),
                EventKind.SNAP: ('WARN', 'segment {} snap tension {:.6g} N')}


class LumpedElevator(_Model):
    """The elastic chain with mass (`tether_model: lumped`).

    Chord angles from its nodes, their extremes from the samples and the swing extrema the chain's
    loop finds.
    """

    def __init__(self, s: Scenario, reeled_law):
        super().__init__(s, reeled_law)
        self.integrator = self._chain()

    def _chain(self) -> ChainIntegrator:
        s, el = self.scenario, self.elevator
        return chain_integrator(s, el)

    def warm_up(self):
        self._chain().advance(1e-3, [1e-3])

    def set_reeled_law(self, law):
        self.elevator = with_reel(self.elevator, self.scenario, law)
        self.integrator.set_laws(self.elevator.law1, self.elevator.law2)

    def advance(self, t_stop: float, stamps) -> tuple:
        integ = self.integrator
        log = integ.log
        running = integ.advance(t_stop, stamps)
        samples = [self.sample(t, y, model) for t, y, model in zip(log.t, log.y, log.models)]
        del log.t[:], log.y[:], log.models[:]
        for sample in samples:
            self._track_angle(0, sample.theta[0])
            self._track_angle(1, sample.theta[1])
        for i in (0, 1):
            for _, theta, _ in log.extrema[i]:
                self._track_angle(i, theta)
            del log.extrema[i][:]
        events = []
        for kind, t, segment, value in log.events[self._events_seen:]:
            if kind in CHAIN_EVENTS:
                level, text = CHAIN_EVENTS[kind]
                events.append(TetherEvent(t, level, text.format(segment, value),
                                          {'event': kind.label, 't_s': t, 'segment': segment,
                                           'tension_N': value}))
        self._events_seen = len(log.events)
        if running:
            return samples, events, None
        end = integ.ended
        return samples, events, (end.kind.label, f'{end.kind.label} at t = {end.t:.3f} s, '
                                                 f'{end.value:.1f} m of tether from the anchor')

    def now(self) -> Sample:
        return self.sample(self.integrator.t, self.integrator.y, self.integrator.model)

    def sample(self, t: float, y, model) -> Sample:
        el = self.elevator
        i1 = m1_node(model)
        th1, th2, w1, w2, _, _ = chord_state(y, model)
        T = tensions(t, y, model)
        points = np.vstack((np.zeros(3), positions(y))) + _anchor(self.scenario)
        stretched = np.linalg.norm(np.diff(points, axis=0), axis=1)
        l1, l2 = el.law1(t), el.law2(t)
        masses = (i1 + 1, points.shape[0] - 1) if self.attached else (i1 + 1,)
        return Sample(t, float(y[0]), (th1, th2), (w1, w2), (tuple(l1[:2]), tuple(l2[:2])),
                      (float(T[0]), float(T[i1 + 1])), points, np.asarray(T, dtype=float),
                      stretched, masses, i1 + 1)

    def slack_segments(self, sample: Sample) -> list:
        """Segments with an element at zero tension (the loop's slack flags)."""
        stats = self.integrator.stats
        return [k + 1 for k in (0, 1) if stats[ST_SLACK + k] and (k == 0 or self.attached)]

    def release(self) -> np.ndarray:
        """Return the end node's state now (or a rest release, as configured).

        Its point mass leaves the chain, the tether's own mass stays.
        """
        integ = self.integrator
        z = chain_release_state(self.scenario, integ, self.elevator)
        integ.release_end_mass()
        self.attached = False
        return z

    def extremes(self) -> dict:
        integ = self.integrator
        st = integ.stats
        slack_starts = sum(1 for e in integ.log.events if e.kind == EventKind.SLACK_START)
        return {'slack_events': slack_starts, 'rhs_evals': integ.log.nfev,
                'tension1_min_N': float(st[ST_TOP_MIN]), 'tension1_max_N': float(st[ST_TOP_MAX]),
                'tension2_min_N': float(st[ST_TOP_MIN + 1]),
                'tension2_max_N': float(st[ST_TOP_MAX + 1]),
                'theta1_min_rad': self.theta_range[0][0],
                'theta1_max_rad': self.theta_range[0][1],
                'theta2_min_rad': self.theta_range[1][0],
                'theta2_max_rad': self.theta_range[1][1],
                'element_tension_max_N': float(st[ST_TMAX]),
                'element_tension_max_t_s': float(st[ST_TMAX_T]),
                'element_tension_max_arc_m': float(st[ST_TMAX_S]),
                'element_tension_min_N': float(st[ST_TMIN]),
                'out_of_plane1_max_rad': float(st[ST_PHI]),
                'out_of_plane2_max_rad': float(st[ST_PHI + 1]),
                'nodes': int(integ.chain.nodes)}


def elevator_model(s: Scenario, reeled_law):
    """Return the scenario's tether model, starting from `reeled_law` on the reeled segment."""
    return (LumpedElevator if s.tether_model == 'lumped' else RigidElevator)(s, reeled_law)
