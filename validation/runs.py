"""The runs behind the figures, each computed once per process (functools.cache).

So that the generator and a test session share them.
"""

from functools import cache
import math

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.rigid import simulation
from phobos_elevator_ros.core.rigid.integrator import ElevatorIntegrator
from phobos_elevator_ros.core.run import simulate

DAY = 86400.0
CHUNK_S = 2e4            # sim seconds integrated between two reads of the fine samples


@cache
def _run(name: str, items: tuple) -> simulation.SimulationResult:
    return simulate(scenario.load(name, dict(items)))


def run(name: str, **overrides) -> simulation.SimulationResult:
    """`simulate` of a built-in scenario with `overrides`, once per process."""
    return _run(name, tuple(sorted(overrides.items())))


def _fine_chunks(s, dt: float, t_stop: float):
    """Integrate prescribed-law scenario `s` to t_stop sampled every dt.

    Yielding the time series chunk by chunk (a 0.1 s series of a 2-day run holds 2 million states),
    then the integrator itself.
    """
    el, law = simulation.build_elevator(s)
    integrator = ElevatorIntegrator(el, 0.0, simulation.initial_state(s),
                                    simulation.solver_options(s))
    stops = sorted({b for b in law.phase_boundaries if 0.0 < b < t_stop}
                   | set(np.arange(CHUNK_S, t_stop, CHUNK_S).tolist()) | {t_stop})
    log, k = integrator.log, 1
    for stop in stops:
        count = math.floor(stop / dt + 1e-9)
        running = integrator.advance(stop, np.arange(k, count + 1) * dt)
        k = count + 1
        if log.t:
            yield simulation.time_series(el, np.array(log.t), np.array(log.y))
            del log.t[:], log.y[:]
        if not running:
            break
    yield integrator


@cache
def fine_series(name: str, dt: float, t_stop: float, items: tuple = ()) -> dict:
    """Return the time series of [0, t_stop] sampled every dt (a short window)."""
    *chunks, _ = _fine_chunks(scenario.load(name, dict(items)), dt, t_stop)
    return {key: np.concatenate([c[key] for c in chunks]) for key in chunks[0]}


@cache
def fine_tension_maxima(name: str, dt: float, t_from: float = 0.0) -> dict:
    """Return the largest T1 and T2 of a whole prescribed-law run sampled every dt from t_from on.

    And their instants, beside the integrator's own extremes (the same integration).
    """
    s = scenario.load(name)
    law = simulation.build_elevator(s)[1]
    best = {'tension1_N': (-math.inf, 0.0), 'tension2_N': (-math.inf, 0.0)}
    *chunks, integrator = _fine_chunks(s, dt, law.t_end + s.hold_time_s)
    for chunk in chunks:
        later = chunk['t_s'] >= t_from
        if not later.any():
            continue
        for key in best:
            k = int(np.argmax(np.where(later, chunk[key], -math.inf)))
            if chunk[key][k] > best[key][0]:
                best[key] = (float(chunk[key][k]), float(chunk['t_s'][k]))
    return {'sampled': best, 'integrator': tuple(integrator.log.tension_max)}


def extremes(result, segment: int, t_from: float = 0.0, t_to: float = math.inf) -> tuple:
    """(min, max) of theta_segment over [t_from, t_to].

    From the samples and the integrator's swing extrema, rad.
    """
    t = result.series['t_s']
    theta = result.series[f'theta{segment}_rad']
    inside = (t >= t_from) & (t <= t_to)
    values = theta[inside].tolist() + [e[1] for e in result.log.extrema[segment - 1]
                                       if t_from <= e[0] <= t_to]
    return min(values), max(values)


def half_range(result, segment: int, t_from: float, t_to: float) -> float:
    """Half the peak-to-peak of theta_segment over [t_from, t_to], rad."""
    low, high = extremes(result, segment, t_from, t_to)
    return 0.5 * (high - low)


def first_crossing(t, values, level: float) -> float:
    """Return the first instant where `values` reach `level` from below, interpolated linearly."""
    t, values = np.asarray(t), np.asarray(values)
    k = int(np.argmax(values >= level))
    if values[k] < level or k == 0:
        raise ValueError(f'the series never crosses {level:g} from below')
    return float(np.interp(level, values[k - 1:k + 1], t[k - 1:k + 1]))
