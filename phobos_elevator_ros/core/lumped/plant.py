"""The lumped-mass tether as a `core.plant.Plant`: the elastic chain with mass of `tether`.

Its samples keep the chain's packed model of their instant (the laws and topology then), so the
series is made once at the end (`simulation.sample_rows`). The feedback law measures the chords
anchor-m1 and m1-m2 and the top element of each segment; the chord angles' extremes come from
the samples and the swing extrema the chain's loop finds.
"""

import time

import numpy as np

from .integrator import (
    ST_PHI,
    ST_SLACK,
    ST_TMAX,
    ST_TMAX_S,
    ST_TMAX_T,
    ST_TMIN,
    ST_TOP_MAX,
    ST_TOP_MIN,
)
from .simulation import (
    chain_integrator,
    chain_release_state,
    chord_state,
    lumped_summary,
    sample_rows,
    slack_intervals,
)
from .tether import CM_LAW1, CM_LAW2, m1_node, positions, tensions
from ..control.libration_damping import Measurement
from ..control.reel_law import law_eval
from ..plant import anchor_point, Plant, Sample, TetherEvent
from ..rigid.integrator import Event, RunLog
from ..rigid.libration import l1_height_above_anchor
from ..rigid.simulation import SimulationResult
from ..run_summary import summarize
from ..status import EventKind

# the chain loop's events as diagnostics: (level, message)
CHAIN_EVENTS = {EventKind.SLACK_START: ('WARN', 'segment {} slack'),
                EventKind.TAUT_AGAIN: ('WARN', 'segment {} taut again'),
                EventKind.SNAP: ('WARN', 'segment {} snap tension {:.6g} N')}


class LumpedPlant(Plant):
    """The chain (`tether_model: lumped`), integrated by the scheme `lumped_integrator` names.

    `defer_signals` as `ChainIntegrator`'s: for a command's own process, not a ROS node's.
    """

    def __init__(self, s, reeled_law, defer_signals: bool = False):
        super().__init__(s, reeled_law)
        self.integrator = chain_integrator(s, self.elevator, defer_signals)
        self._events_seen = 0
        self._log_now()

    def _log_now(self):
        integ = self.integrator
        integ.log.t.append(integ.t)
        integ.log.y.append(integ.y.copy())
        integ.log.models.append(integ.model)

    def _set_elevator(self, el):
        self.elevator = el
        self.integrator.set_laws(el.law1, el.law2)

    def watch(self, progress):
        self.integrator.progress = progress

    @property
    def t(self) -> float:
        return self.integrator.t

    def warm_up(self):
        chain_integrator(self.scenario, self.elevator).advance(1e-3, [1e-3])

    def advance(self, t_stop: float, stamps) -> bool:
        """Integrate to t_stop; False when the tether broke or hit Phobos (not for slack)."""
        return self.integrator.advance(t_stop, stamps)

    def end(self) -> tuple[str, str] | None:
        end = self.integrator.ended
        if end is None:
            return None
        return end.kind.label, (f'{end.kind.label} at t = {end.t:.3f} s, {end.value:.1f} m of '
                                'tether from the anchor')

    def measurement(self) -> Measurement:
        """Return the chord angles and rates, the laws' (unstretched) lengths, top tensions."""
        integ = self.integrator
        t, y, model = integ.t, integ.y, integ.model
        th1, th2, w1, w2 = chord_state(y, model)[:4]
        (l1, v1, _), (l2, v2, _) = law_eval(model[CM_LAW1], t), law_eval(model[CM_LAW2], t)
        top = tensions(t, y, model)
        return Measurement(th1, th2, w1, w2, l1, v1, l2, v2, float(top[0]),
                           float(top[m1_node(model) + 1]))

    def now(self) -> Sample:
        integ = self.integrator
        return self._sample(integ.t, integ.y, integ.model)

    def samples(self) -> list[Sample]:
        log = self.integrator.log
        samples = [self._sample(t, y, model) for t, y, model in zip(log.t, log.y, log.models)]
        del log.t[:], log.y[:], log.models[:]
        for sample in samples:
            if sample.t > 0.0:          # the angles the integration reached, not the start's
                self._track_angle(0, sample.theta[0])
                self._track_angle(1, sample.theta[1])
        return samples

    def _sample(self, t: float, y, model) -> Sample:
        """Every node from the anchor, the elements' tensions and stretched lengths."""
        el = self.elevator
        i1 = m1_node(model)
        th1, th2, w1, w2, _, _ = chord_state(y, model)
        T = tensions(t, y, model)
        points = np.vstack((np.zeros(3), positions(y))) + anchor_point(self.scenario)
        stretched = np.linalg.norm(np.diff(points, axis=0), axis=1)
        l1, l2 = el.law1(t), el.law2(t)
        masses = (i1 + 1, points.shape[0] - 1) if self.attached else (i1 + 1,)
        return Sample(t, float(y[0]), (th1, th2), (w1, w2), (tuple(l1[:2]), tuple(l2[:2])),
                      (float(T[0]), float(T[i1 + 1])), points, np.asarray(T, dtype=float),
                      stretched, masses, i1 + 1)

    def events(self) -> list[TetherEvent]:
        log = self.integrator.log
        events = []
        for kind, t, segment, value in log.events[self._events_seen:]:
            if kind in CHAIN_EVENTS:
                level, text = CHAIN_EVENTS[kind]
                events.append(TetherEvent(t, level, text.format(segment, value),
                                          {'event': kind.label, 't_s': t, 'segment': segment,
                                           'tension_N': value}))
        self._events_seen = len(log.events)
        return events

    def slack_segments(self, sample: Sample) -> list[int]:
        """Segments with an element at zero tension (the loop's slack flags)."""
        stats = self.integrator.stats
        return [k + 1 for k in (0, 1) if stats[ST_SLACK + k] and (k == 0 or self.attached)]

    def extremes(self) -> dict:
        integ = self.integrator
        st = integ.stats
        self._track_extrema(integ.log.extrema)
        slack_starts = sum(1 for e in integ.log.events if e.kind == EventKind.SLACK_START)
        return {'slack_events': slack_starts, 'rhs_evals': integ.log.nfev,
                'tension1_min_N': float(st[ST_TOP_MIN]), 'tension1_max_N': float(st[ST_TOP_MAX]),
                'tension2_min_N': float(st[ST_TOP_MIN + 1]),
                'tension2_max_N': float(st[ST_TOP_MAX + 1]),
                **self._theta_extremes(),
                'element_tension_max_N': float(st[ST_TMAX]),
                'element_tension_max_t_s': float(st[ST_TMAX_T]),
                'element_tension_max_arc_m': float(st[ST_TMAX_S]),
                'element_tension_min_N': float(st[ST_TMIN]),
                'out_of_plane1_max_rad': float(st[ST_PHI]),
                'out_of_plane2_max_rad': float(st[ST_PHI + 1]),
                'nodes': int(integ.chain.nodes)}

    def end_mass_state(self) -> np.ndarray:
        return chain_release_state(self.scenario, self.integrator, self.elevator)

    def release(self) -> np.ndarray:
        """Release the end node's point mass; the tether's own mass stays in the chain."""
        z = self.end_mass_state()
        self.integrator.release_end_mass()
        self.attached = False
        return z

    def result(self, reason: str, wall0: float, probe=None, probe_summary=None):
        """Return the time series, the node table, the summary with its `lumped` block."""
        s, integ = self.scenario, self.integrator
        log = integ.log
        if not log.t or log.t[-1] < integ.t:
            self._log_now()
        series, nodes = sample_rows(s, log)
        run_log = RunLog(nfev=log.nfev, steps=log.steps, extrema=log.extrema)
        run_log.tension_min[:] = integ.stats[ST_TOP_MIN:ST_TOP_MIN + 2].tolist()
        run_log.tension_max[:] = integ.stats[ST_TOP_MAX:ST_TOP_MAX + 2].tolist()
        intervals = slack_intervals(log.events, integ.t)
        run_log.slack_events = len(intervals)
        run_log.events = [Event(EventKind.SLACK, i['start_s'], i['segment'], {})
                          for i in intervals]
        summary = summarize(s, series, run_log, reason,
                            l1_height_above_anchor(s.orbit, s.anchor_radius_m), probe_summary,
                            {}, time.perf_counter() - wall0)
        summary['lumped'] = lumped_summary(s, integ)
        return SimulationResult(s, series, run_log, summary, probe, {}, nodes)
