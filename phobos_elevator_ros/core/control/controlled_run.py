"""A scenario run under a feedback reel law, integrated control period by control period.

It does what the lockstep graph does: at each control instant t_k the law reads the plant's
measurement (the joint state the dynamics node would publish), its command's points become a
`SampledLengthLaw` for [t_k, t_k + T], and the plant advances one period, sampling the
telemetry instants in it. The core and the graph thus run the same law on the same samples.
The plant (`core.plant.Plant`) is the rigid model or the lumped-mass tether (`tether_model`):
with the chain the law reads the chords anchor-m1 and m1-m2 and the top element of each segment,
and its command moves the unstretched length at the reel or the climber.
"""

import math
import time

import numpy as np

from .libration_damping import LibrationDamping, station_position
from .reel_law import SampledLengthLaw
from ..plant import Plant
from ..rigid import adiabatic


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


def run_controlled(plant: Plant, progress=None, sample_times=None,
                   wall0: float | None = None):
    """Integrate the plant's scenario under its feedback law, from the plant's start.

    A SimulationResult as `core.run.simulate`. The series is sampled at the telemetry instants (or
    `sample_times`) and the end; `wall0` the run's start (`time.perf_counter`, default now).
    """
    wall0 = time.perf_counter() if wall0 is None else wall0
    s = plant.scenario
    law = LibrationDamping(s)
    t_max = s.start_time_s + s.max_duration_s
    if progress is not None:           # the chain's also inside a control period
        plant.watch(lambda t: progress(t, t_max))
    wanted = None if sample_times is None else np.asarray(sorted(sample_times), dtype=float)
    t_ns, periods = 0, 0
    while True:
        points = law.command(t_ns, plant.measurement())
        if points is None:
            reason = 'time_limit' if law.timed_out else 'completed'
            break
        plant.set_reeled_law(SampledLengthLaw(*zip(*points)))
        t_next = t_ns + law.period_ns
        if wanted is None:
            stamps = [ns / 1e9 for ns in range(t_ns + s.telemetry_period_ns, t_next + 1,
                                               s.telemetry_period_ns)]
        else:
            stamps = wanted[(wanted > t_ns / 1e9) & (wanted <= t_next / 1e9)].tolist()
        running = plant.advance(t_next / 1e9, stamps)
        periods += 1
        if not running:
            reason = plant.end()[0]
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
