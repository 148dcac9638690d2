"""The rigid tether as a `core.plant.Plant`: `ElevatorIntegrator` on two massless segments.

The samples (t, y) the integrator logs become rows of `simulation.COLUMNS` on the laws they were
integrated with: when the laws change (a feedback law's command, a release), when the samples
are taken and at the end, in one compiled call each; the run's series is those rows.
"""

from dataclasses import replace
import time

import numpy as np

from .dynamics import evaluate
from .integrator import ElevatorIntegrator, stop_reason
from .libration import l1_height_above_anchor
from .simulation import (
    COLUMNS,
    hovering_envelope,
    initial_state,
    release_state,
    sampled_rows,
    SimulationResult,
    solver_options,
)
from ..control.libration_damping import Measurement
from ..plant import anchor_point, Plant, Sample, TetherEvent
from ..run_summary import summarize
from ..status import EventKind


class RigidPlant(Plant):
    """The paper's model (eqs. 21-22), its state y = (f, th1, th2, th1', th2')."""

    def __init__(self, s, reeled_law):
        super().__init__(s, reeled_law)
        self.integrator = ElevatorIntegrator(self.elevator, 0.0, initial_state(s),
                                             solver_options(s))
        self._rows = []
        self._events_seen = 0
        self.integrator.log.t.append(0.0)
        self.integrator.log.y.append(self.integrator.y.copy())

    def _set_elevator(self, el):
        self._flush()
        self.elevator = self.integrator.elevator = el

    @property
    def t(self) -> float:
        return self.integrator.t

    def warm_up(self):
        s = self.scenario
        ElevatorIntegrator(self.elevator, 0.0, initial_state(s), solver_options(s)).advance(
            1e-3, [1e-3])

    def _flush(self):
        """Turn the samples the integrator logged into rows of COLUMNS on the laws in force."""
        log = self.integrator.log
        if log.t:
            self._rows.append(sampled_rows(self.elevator, log.t, log.y))
            del log.t[:], log.y[:]

    def advance(self, t_stop: float, stamps) -> bool:
        return self.integrator.advance(t_stop, stamps)

    def end(self) -> tuple[str, str] | None:
        stop = self.integrator.stopped
        if stop is None:
            return None
        return stop_reason(stop), (f'{stop.kind.label} of segment {stop.segment} at '
                                   f't = {stop.t:.3f} s')

    def measurement(self) -> Measurement:
        t, y = self.integrator.t, self.integrator.y
        t1, t2 = evaluate(t, y, self.elevator)[2:4]
        (l1, v1, _), (l2, v2, _) = self.elevator.law1(t), self.elevator.law2(t)
        return Measurement(float(y[1]), float(y[2]), float(y[3]), float(y[4]), l1, v1, l2, v2,
                           t1, t2)

    def now(self) -> Sample:
        t, y = self.integrator.t, self.integrator.y
        return self._sample(sampled_rows(self.elevator, (t,), y)[0])

    def samples(self) -> list[Sample]:
        self._flush()
        rows, self._rows = self._rows, []
        return [self._sample(row) for block in rows for row in block]

    def _sample(self, row) -> Sample:
        """Return the sample of one row of COLUMNS: the masses' polyline from the anchor."""
        t, f, th1, th2, w1, w2, l1, v1, l2, v2, t1, t2, x1, y1, x2, y2 = row.tolist()
        orbit = self.scenario.orbit
        phobos_x = orbit.nu * orbit.kinematics(f)[0]
        points = [anchor_point(self.scenario), np.array((x1 - phobos_x, y1, 0.0))]
        if self.attached:
            points.append(np.array((x2 - phobos_x, y2, 0.0)))
        n = len(points) - 1
        return Sample(t, f, (th1, th2), (w1, w2), ((l1, v1), (l2, v2)), (t1, t2),
                      np.array(points), np.array((t1, t2)[:n]), np.array((l1, l2)[:n]),
                      tuple(range(1, n + 1)), 1)

    def events(self) -> list[TetherEvent]:
        log = self.integrator.log
        events = [TetherEvent(e.t, 'ERROR', f'slack segment {e.segment}',
                              {'t_s': e.t, 'segment': e.segment, 'length_m': e.detail.get('l_m')})
                  for e in log.events[self._events_seen:] if e.kind == EventKind.SLACK]
        self._events_seen = len(log.events)
        return events

    def slack_segments(self, sample: Sample) -> list[int]:
        """Segments whose tension at `sample` is not positive."""
        return [i + 1 for i, tension in enumerate(sample.tensions)
                if tension <= 0.0 and (i == 0 or self.attached)]

    def extremes(self) -> dict:
        log = self.integrator.log
        self._track_extrema(log.extrema)
        return {'slack_events': log.slack_events, 'rhs_evals': log.nfev,
                'tension1_min_N': log.tension_min[0], 'tension1_max_N': log.tension_max[0],
                'tension2_min_N': log.tension_min[1], 'tension2_max_N': log.tension_max[1],
                **self._theta_extremes()}

    def end_mass_state(self) -> np.ndarray:
        return release_state(self.scenario, self.elevator, self.integrator.t, self.integrator.y)

    def release(self) -> np.ndarray:
        """Release the end-mass: its mass leaves the model, segment 2 is not checked for slack."""
        z = self.end_mass_state()
        self._set_elevator(replace(self.elevator, m2=0.0))
        self.attached = False
        self.integrator.stop_slack_checks(2)
        return z

    def result(self, reason: str, wall0: float, probe=None, probe_summary=None):
        """Return the series of the rows not taken, the end's appended if it was not sampled."""
        s, integ = self.scenario, self.integrator
        self._flush()
        if not self._rows or self._rows[-1][-1, 0] < integ.t:
            self._rows.append(sampled_rows(self.elevator, (integ.t,), integ.y))
        data = np.concatenate(self._rows)
        series = {name: data[:, i] for i, name in enumerate(COLUMNS)}
        log = integ.log
        log.t[:], log.y[:] = series['t_s'].tolist(), list(data[:, 1:6])
        envelope = hovering_envelope(s, log) if s.configuration == 'hovering' else {}
        summary = summarize(s, series, log, reason,
                            l1_height_above_anchor(s.orbit, s.anchor_radius_m), probe_summary,
                            envelope, time.perf_counter() - wall0)
        return SimulationResult(s, series, log, summary, probe, envelope)
