"""A scenario run under a feedback reel law, integrated control period by control period.

It does what the lockstep graph does: at each control instant t_k the law reads the
measurement (the joint state the dynamics node would publish), its command's points become a
`SampledLengthLaw` for [t_k, t_k + T], and the integrator advances one period, sampling the
telemetry instants in it. The core and the graph thus run the same law on the same samples.
The plant is the rigid model or the lumped-mass tether (`tether_model`): with the chain the law
reads the chords anchor-m1 and m1-m2 and the top element of each segment, and its command moves
the unstretched length at the reel or the climber.
"""

import math
import time

import numpy as np

from .libration_damping import LibrationDamping, Measurement, station_position
from .reel_law import law_eval, SampledLengthLaw
from ..lumped import simulation as lumped_simulation
from ..lumped.simulation import chord_state
from ..lumped.tether import CM_LAW1, CM_LAW2, m1_node, tensions as chain_tensions
from ..rigid import adiabatic
from ..rigid.dynamics import evaluate, sampled_columns
from ..rigid.integrator import ElevatorIntegrator, stop_reason
from ..rigid.libration import l1_height_above_anchor
from ..rigid.simulation import (
    build_elevator,
    COLUMNS,
    hovering_envelope,
    initial_state,
    SimulationResult,
    solver_options,
    with_reel,
)
from ..run_summary import summarize


def measure(el, t: float, y) -> Measurement:
    """Return what /elevator/joint_states carries at (t, y)."""
    t1, t2 = evaluate(t, y, el)[2:4]
    (l1, v1, _), (l2, v2, _) = el.law1(t), el.law2(t)
    return Measurement(float(y[1]), float(y[2]), float(y[3]), float(y[4]), l1, v1, l2, v2,
                       t1, t2)


def swing_window(s) -> float:
    """Return the span over which the final swing is measured, s.

    The hold after arrival, and at least one small-swing period at the final length (hovering:
    2 pi / omega(l_e) of eq. 64; classical: the whole tether's 2 pi / (3^0.5 n), the tidal
    limit).
    """
    if s.configuration == 'hovering':
        omega = adiabatic.omega(s.orbit, station_position(s), s.reel_target_m)
    else:
        omega = math.sqrt(3.0) * s.orbit.mean_motion
    return max(s.hold_time_s, 2.0 * math.pi / omega)


def final_amplitude(t, theta, extrema, window: float) -> float:
    """Half the peak-to-peak of theta over the last `window` seconds of a run.

    From the samples (t, theta) and the swing extrema [(t, theta, l), ...] the integrator found,
    rad.
    """
    start = t[-1] - window
    values = [float(v) for tv, v in zip(t, theta) if tv >= start]
    values += [e[1] for e in extrema if e[0] >= start]
    return 0.5 * (max(values) - min(values))


class RigidPlant:
    """The rigid model under the law.

    Its integrator, and the sampled rows of each period (computed with that period's laws).
    """

    def __init__(self, s, el):
        self.s, self.el = s, el
        self.integrator = ElevatorIntegrator(el, 0.0, initial_state(s), solver_options(s))
        self.rows = [sampled_columns(np.zeros(1), self.integrator.y[None, :], *el.packed)[0]]

    def measure(self) -> Measurement:
        return measure(self.el, self.integrator.t, self.integrator.y)

    def advance(self, el, t_stop: float, stamps) -> bool:
        """Integrate to t_stop on the laws of `el`; False when a stopping event ended it."""
        self.el = self.integrator.elevator = el
        running = self.integrator.advance(t_stop, stamps)
        log = self.integrator.log
        if log.t:
            self.rows.append(sampled_columns(np.array(log.t), np.array(log.y), *el.packed)[0])
            del log.t[:], log.y[:]
        if not running:
            self.rows.append(sampled_columns(np.array([self.integrator.t]),
                                             self.integrator.y[None, :], *el.packed)[0])
        return running

    def stop_reason(self) -> str:
        return stop_reason(self.integrator.stopped)

    def result(self, reason: str, wall0: float) -> SimulationResult:
        s, log = self.s, self.integrator.log
        data = np.concatenate(self.rows)
        _, keep = np.unique(data[:, 0], return_index=True)
        series = {name: data[keep, i] for i, name in enumerate(COLUMNS)}
        log.t[:], log.y[:] = series['t_s'].tolist(), list(data[keep, 1:6])
        envelope = hovering_envelope(s, self.el, log) if s.configuration == 'hovering' else {}
        summary = summarize(s, series, log, reason,
                            l1_height_above_anchor(s.orbit, s.anchor_radius_m),
                            None, envelope, time.perf_counter() - wall0)
        return SimulationResult(s, series, log, summary, None, envelope)


class LumpedPlant:
    """The lumped-mass tether under the law.

    The law measures the chords and the top elements (what /elevator/joint_states carries for it)
    and moves the unstretched lengths.
    """

    def __init__(self, s, el):
        self.s = s
        self.integrator = lumped_simulation.start(s, el)

    def measure(self) -> Measurement:
        return measure_chain(self.integrator.t, self.integrator.y, self.integrator.model)

    def advance(self, el, t_stop: float, stamps) -> bool:
        """Integrate to t_stop on the laws of `el`.

        False when the tether broke or hit Phobos (slack does not stop it).
        """
        self.integrator.set_laws(el.law1, el.law2)
        return self.integrator.advance(t_stop, stamps)

    def stop_reason(self) -> str:
        return self.integrator.ended.kind.label

    def result(self, reason: str, wall0: float) -> SimulationResult:
        return lumped_simulation.result(self.s, self.integrator, reason, wall0)


def measure_chain(t: float, y, model) -> Measurement:
    """Return the chain's joint state.

    Chord angles and rates, the laws' lengths and rates (the unstretched tether deployed), the top
    element's tension of each segment.
    """
    th1, th2, w1, w2 = chord_state(y, model)[:4]
    (l1, v1, _), (l2, v2, _) = law_eval(model[CM_LAW1], t), law_eval(model[CM_LAW2], t)
    top = chain_tensions(t, y, model)
    return Measurement(th1, th2, w1, w2, l1, v1, l2, v2, float(top[0]),
                       float(top[m1_node(model) + 1]))


def run_controlled(s, progress=None, sample_times=None):
    """Integrate scenario `s` under its feedback law with either tether model.

    A SimulationResult as `core.run.simulate`. The series is sampled at the telemetry instants (or
    `sample_times`) and the end.
    """
    wall0 = time.perf_counter()
    law = LibrationDamping(s)
    el = with_reel(build_elevator(s)[0], s,
                   SampledLengthLaw((0.0,), (s.reel_start_m,), (0.0,), (0.0,)))
    plant = (LumpedPlant if s.tether_model == 'lumped' else RigidPlant)(s, el)
    t_max = s.start_time_s + s.max_duration_s
    if progress is not None and s.tether_model == 'lumped':   # also inside a control period
        plant.integrator.progress = lambda t: progress(t, t_max)
    wanted = None if sample_times is None else np.asarray(sorted(sample_times), dtype=float)
    t_ns, periods = 0, 0
    while True:
        points = law.command(t_ns, plant.measure())
        if points is None:
            reason = 'time_limit' if law.timed_out else 'completed'
            break
        el = with_reel(el, s, SampledLengthLaw(*zip(*points)))
        t_next = t_ns + law.period_ns
        if wanted is None:
            stamps = [ns / 1e9 for ns in range(t_ns + s.telemetry_period_ns, t_next + 1,
                                               s.telemetry_period_ns)]
        else:
            stamps = wanted[(wanted > t_ns / 1e9) & (wanted <= t_next / 1e9)].tolist()
        running = plant.advance(el, t_next / 1e9, stamps)
        periods += 1
        if not running:
            reason = plant.stop_reason()
            break
        t_ns = t_next
        if progress is not None:
            progress(t_ns / 1e9, t_max)
    result = plant.result(reason, wall0)
    # the target is reached at the end of the final quintic, if the run got there
    reached = law.final is not None and result.series['t_s'][-1] >= law.final_end_s
    arrival = float(law.final_end_s) if reached else None
    result.summary['reel_control'] = control_summary(
        s, result.series, result.log.extrema[s.reeled_segment - 1], arrival, periods)
    return result


def control_summary(s, series: dict, extrema, arrival_s, periods: int) -> dict:
    """summary['reel_control']: the arrival at the target (s, None if not reached).

    The control periods run, the largest |theta| of the reeled segment and its final swing (rad),
    from the samples and the integrator's swing extrema (none for a run read from a bag).
    """
    swing = series['theta1_rad' if s.reeled_segment == 1 else 'theta2_rad']
    return {
        'law': s.reel_law,
        'arrival_s': arrival_s,
        'control_periods': periods,
        'max_abs_theta_rad': float(max(np.abs(swing).max(),
                                       max((abs(e[1]) for e in extrema), default=0.0))),
        'final_amplitude_rad': final_amplitude(series['t_s'], swing, extrema, swing_window(s)),
    }
