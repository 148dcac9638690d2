"""The run summary (what summary.json holds), computed from a sampled time series.

The same function serves the core's own runs and, later, summaries read back from bags:
extremes are taken over the samples and, when the integrator saw them, over the exact swing
extrema and tension extremes of every step.
"""

import math

import numpy as np


def _stats(values, extra_min=math.inf, extra_max=-math.inf) -> dict:
    values = np.asarray(values, dtype=float)
    return {'min': float(min(values.min(), extra_min)),
            'max': float(max(values.max(), extra_max)),
            'final': float(values[-1])}


def summarize(s, series: dict, log, reason: str, l1_height: float, probe: dict | None,
              envelope: dict, wall_s: float) -> dict:
    """summary.json's mapping; `log` may be None (then only the samples count)."""
    angle_extra = [(math.inf, -math.inf), (math.inf, -math.inf)]
    tension_extra = [(math.inf, -math.inf), (math.inf, -math.inf)]
    slack = 0
    nfev = 0
    if log is not None:
        for i in (0, 1):
            thetas = [e[1] for e in log.extrema[i]]
            if thetas:
                angle_extra[i] = (min(thetas), max(thetas))
            tension_extra[i] = (log.tension_min[i], log.tension_max[i])
        slack, nfev = log.slack_events, log.nfev
    t = series['t_s']
    adiabatic = None
    model = envelope.get('adiabatic_rad', np.empty(0))
    if len(model) and np.all(model > 0.0):      # A(l) = 0 without an initial swing: no ratio
        rel = np.abs(envelope['numeric_rad'] - model) / model
        adiabatic = {'max_relative_difference': float(rel.max()),
                     'median_relative_difference': float(np.median(rel)),
                     'final_numeric_amplitude_rad': float(envelope['numeric_rad'][-1]),
                     'final_adiabatic_amplitude_rad': float(envelope['adiabatic_rad'][-1]),
                     'constant_C': float(envelope['constant']),
                     'cycles': int(len(envelope['numeric_rad']))}
    return {
        'scenario': s.scenario,
        'configuration': s.configuration,
        't_end_s': float(t[-1]),
        'theta1_rad': _stats(series['theta1_rad'], *angle_extra[0]),
        'theta2_rad': _stats(series['theta2_rad'], *angle_extra[1]),
        'tension1_N': _stats(series['tension1_N'], *tension_extra[0]),
        'tension2_N': _stats(series['tension2_N'], *tension_extra[1]),
        'l1_m': {'initial': float(series['l1_m'][0]), 'final': float(series['l1_m'][-1])},
        'l2_m': {'initial': float(series['l2_m'][0]), 'final': float(series['l2_m'][-1])},
        'slack_events': int(slack),
        'l1_point_above_anchor_m': float(l1_height),
        'adiabatic': adiabatic,
        'probe': probe,
        'termination': {'reason': reason, 't_s': float(t[-1]),
                        'l1_m': float(series['l1_m'][-1]), 'l2_m': float(series['l2_m'][-1])},
        'solver': {'method': 'DOP853', 'rtol': s.rtol, 'atol': s.atol, 'rhs_evals': int(nfev),
                   'wall_s': float(wall_s)},
    }
