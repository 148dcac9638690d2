"""The run summary and time series read back from a recorded bag (no ROS graph needed).

The scenario comes from the latched /elevator/scenario message the dynamics node publishes;
the series from /elevator/joint_states (states with both segments, before any release) and
/elevator/positions; the end from /elevator/termination; the probe from /probe/outcome.

A bag without a termination message says so (`not_recorded`, at its last state) rather than
guessing why it ended. What only the launcher knows (the graph's wall time, a reason it imposed:
a signal, `recording_failed`) is taken from the summary.json `launch` wrote beside the bag, when
that file describes this bag (its message counts are the bag's); without it the wall time is
None.
"""

import json
from pathlib import Path

import numpy as np
import yaml

from .layout import open_bag
from .reader import read_messages
from .. import interfaces as ifc
from ..core import scenario as core_scenario
from ..core.control.controlled_run import control_summary
from ..core.errors import ConfigurationError
from ..core.lumped.plant import CHAIN_EVENTS
from ..core.lumped.simulation import NODE_COLUMNS, slack_intervals
from ..core.probe.propagator import descent_from_flat
from ..core.rigid.integrator import RunLog
from ..core.rigid.libration import l1_height_above_anchor
from ..core.rigid.simulation import COLUMNS
from ..core.run_summary import summarize

_FLOAT_KEYS = ('periapsis_altitude_km', 'time_of_flight_s', 'entry_interface_time_s',
               'shortest_release_to_surface_km', 'shortest_release_to_entry_interface_km')


NOT_RECORDED = 'not_recorded'     # the termination reason of a bag without a termination message
_LAUNCHER_KEYS = ('reason', 'signal', 'failure')   # what `launch` may set in the termination


def read_run(bag_dir) -> dict:
    """Return {'scenario', 'series', 'termination', 'probe', 'counts', ...} of a recorded run.

    `counts`: the messages read per topic; 'messages': every topic's count.
    """
    bag = open_bag(bag_dir)
    topics = [ifc.SCENARIO, ifc.JOINT_STATES, ifc.POSITIONS, ifc.TERMINATION,
              ifc.PROBE_OUTCOME, ifc.DIAGNOSTICS, ifc.TETHER_NODES, ifc.TETHER_ELEMENTS]
    rows, xy, counts = [], {}, {}
    sc, termination, probe, progress = None, None, None, None
    chain_events = []
    shape, elements = {}, {}
    for topic, _, _, _, msg in read_messages(bag_dir, topics, bag=bag):
        counts[topic] = counts.get(topic, 0) + 1
        if topic == ifc.SCENARIO:
            params = yaml.safe_load(msg.data)['/**']['ros__parameters']
            sc = core_scenario.from_parameters(params)
        elif topic == ifc.JOINT_STATES and len(msg.name) == 4:
            t = (msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec) / 1e9
            rows.append((t, *msg.position, *msg.velocity, *msg.effort[2:]))
        elif topic == ifc.POSITIONS and len(msg.poses) == 2:
            ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            xy[ns] = [(p.position.x, p.position.y) for p in msg.poses]
        elif topic == ifc.TETHER_NODES:
            shape[_stamp_ns(msg)] = [(p.position.x, p.position.y, p.position.z)
                                     for p in msg.poses]
        elif topic == ifc.TETHER_ELEMENTS:
            elements[_stamp_ns(msg)] = (list(msg.position), list(msg.effort))
        elif topic == ifc.DIAGNOSTICS:
            for status in msg.status:       # the dynamics node's running counts and extremes
                values = {kv.key: kv.value for kv in status.values}
                if status.name == 'elevator_dynamics' and 'rhs_evals' in values:
                    progress = values
                if status.name == 'elevator_dynamics' and 'event' in values:
                    chain_events.append(values)         # a lumped tether's slack and snaps
        elif topic == ifc.TERMINATION:
            termination = {'reason': msg.message, **{kv.key: kv.value for kv in msg.values}}
        elif topic == ifc.PROBE_OUTCOME:
            values = {kv.key: kv.value for kv in msg.values}
            probe = {'outcome': msg.message, 'periapsis_source': values.get('periapsis_source')}
            for key in _FLOAT_KEYS:
                if values.get(key) not in (None, 'None'):
                    probe[key] = float(values[key])
            if 'peak_deceleration_mps2' in values:      # the descent (issue 22), nested again
                probe.update(descent_from_flat(values))
    if sc is None:
        raise ConfigurationError('BAG', str(bag_dir), 'has no /elevator/scenario message: not '
                                 'a run of this graph, or one stopped before it started')
    data = np.array(rows, dtype=float).reshape(-1, 11)
    # columns of JointState: th1, th2, l1, l2 | th1', th2', l1', l2' | T1, T2
    series = {'t_s': data[:, 0], 'theta1_rad': data[:, 1], 'theta2_rad': data[:, 2],
              'l1_m': data[:, 3], 'l2_m': data[:, 4], 'theta1_rate_radps': data[:, 5],
              'theta2_rate_radps': data[:, 6], 'l1_rate_mps': data[:, 7],
              'l2_rate_mps': data[:, 8], 'tension1_N': data[:, 9], 'tension2_N': data[:, 10]}
    phobos = [xy.get(round(t * 1e9), [(np.nan, np.nan)] * 2) for t in series['t_s']]
    orbit = sc.orbit
    for i, name in enumerate(('1', '2')):
        # back to the barycentric rotating frame of the core's columns (Phobos at nu r)
        r = np.array([orbit.kinematics(orbit.true_anomaly_at(t, sc.initial_true_anomaly_rad))[0]
                      for t in series['t_s']])
        series[f'x{name}_m'] = np.array([p[i][0] for p in phobos]) + orbit.nu * r
        series[f'y{name}_m'] = np.array([p[i][1] for p in phobos])
    series['f_rad'] = np.array([orbit.true_anomaly_at(t, sc.initial_true_anomaly_rad)
                                for t in series['t_s']])
    series = {c: series[c] for c in COLUMNS}
    return {'scenario': sc, 'series': series, 'termination': termination, 'probe': probe,
            'counts': counts, 'extremes': _extremes(termination or progress or {}),
            'chain_events': chain_events, 'nodes': _node_table(sc, shape, elements),
            'messages': bag.counts()}


def _stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _node_table(sc, shape: dict, elements: dict) -> dict | None:
    """Return a lumped run's node table (core.lumped.simulation.NODE_COLUMNS).

    Built from its recorded shape; `arc_m` is the stretched arc here (the bag holds the elements'
    stretched lengths).
    """
    rows = []
    for ns in sorted(set(shape) & set(elements)):
        lengths, tensions = elements[ns]
        arc = np.cumsum(lengths)
        for j, (x, y, z) in enumerate(shape[ns]):
            rows.append((ns / 1e9, j, arc[j], x + sc.anchor_radius_m, y, z, tensions[j]))
    if not rows:
        return None
    return {name: np.array([row[i] for row in rows]) for i, name in enumerate(NODE_COLUMNS)}


def _extremes(values: dict) -> RunLog | None:
    """Return the run's slack count, evaluations and extremes inside the integrator's steps.

    As the dynamics node reports them (termination, else its latest diagnostics), in a RunLog.
    """
    try:
        log = RunLog(slack_events=int(values['slack_events']), nfev=int(values['rhs_evals']))
        for i in (0, 1):
            log.tension_min[i] = float(values[f'tension{i + 1}_min_N'])
            log.tension_max[i] = float(values[f'tension{i + 1}_max_N'])
            low, high = (float(values[f'theta{i + 1}_{end}_rad']) for end in ('min', 'max'))
            log.extrema[i].extend([(np.nan, theta, np.nan) for theta in (low, high)
                                   if np.isfinite(theta)])
    except (KeyError, ValueError):
        return None          # a bag of an older recorder: the samples alone
    return log


def lumped_block(values: dict, chain_events: list, t_end: float) -> dict:
    """summary.json's `lumped` block of a recorded run.

    From the dynamics node's termination (or latest diagnostics) and its slack and snap events.
    """
    codes = {kind.label: kind for kind in CHAIN_EVENTS}
    events = [(codes[e['event']], float(e['t_s']), int(e['segment']), float(e['tension_N']))
              for e in chain_events if e.get('event') in codes]
    block = {'slack_intervals': slack_intervals(events, t_end)}
    try:
        block.update({
            'largest_element_tension': {
                'tension_N': float(values['element_tension_max_N']),
                't_s': float(values['element_tension_max_t_s']),
                'arc_from_anchor_m': float(values['element_tension_max_arc_m'])},
            'smallest_element_tension_N': float(values['element_tension_min_N']),
            'largest_out_of_plane_rad': {'segment1': float(values['out_of_plane1_max_rad']),
                                         'segment2': float(values['out_of_plane2_max_rad'])},
            'nodes_final': int(values['nodes'])})
    except (KeyError, ValueError):
        pass                # the run stopped before its first diagnostics
    return block


def count_slack(series) -> int:
    """Intervals with a tension <= 0 among the samples."""
    total = 0
    for key in ('tension1_N', 'tension2_N'):
        slack = series[key] <= 0.0
        total += int(slack[0]) + int(np.count_nonzero(slack[1:] & ~slack[:-1]))
    return total


def launcher_summary(bag_dir, messages: dict) -> dict:
    """Return the summary.json `launch` wrote in the bag's folder, or {}.

    {} too when it does not describe this bag: its `messages` are not the bag's counts.
    """
    try:
        written = json.loads((Path(bag_dir) / 'summary.json').read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return {}
    return written if isinstance(written, dict) and written.get('messages') == messages else {}


def _block(summary: dict, key: str) -> dict:
    block = summary.get(key)
    return block if isinstance(block, dict) else {}


def bag_summary(bag_dir, run: dict | None = None) -> dict:
    """summary.json's mapping computed from a bag (`run`: its `read_run`, if read already).

    Extremes over the recorded samples and over what the dynamics node found between them (its
    termination or latest diagnostics).
    """
    run = read_run(bag_dir) if run is None else run
    sc, series, term = run['scenario'], run['series'], run['termination'] or {}
    log = run['extremes']
    launched = launcher_summary(bag_dir, run['messages'])
    wall_s = _block(launched, 'solver').get('wall_s')
    summary = summarize(sc, series, log, term.get('reason', NOT_RECORDED),
                        l1_height_above_anchor(sc.orbit, sc.anchor_radius_m), run['probe'],
                        {}, 0.0)
    summary['solver']['wall_s'] = float(wall_s) if isinstance(wall_s, (int, float)) else None
    if log is None:
        summary['slack_events'] = count_slack(series)
    if 't_s' in term:
        summary['termination']['t_s'] = float(term['t_s'])
    summary['termination'].update({key: value for key, value in
                                   _block(launched, 'termination').items()
                                   if key in _LAUNCHER_KEYS})
    summary['messages'] = run['messages']
    if sc.tether_model == 'lumped':
        summary['lumped'] = lumped_block(term or {}, run['chain_events'],
                                         float(term.get('t_s', series['t_s'][-1])))
    if sc.reel_law != 'three_phase':
        length = series['l1_m' if sc.reeled_segment == 1 else 'l2_m']
        arrived = np.flatnonzero(length == sc.reel_target_m)
        summary['reel_control'] = control_summary(
            sc, series, [], float(series['t_s'][arrived[0]]) if arrived.size else None,
            summary['messages'].get(ifc.REEL_COMMAND, 0))
    return summary


def recorded_termination(bag) -> dict:
    """Return the recorded /elevator/termination status's reason and values, or {}."""
    for _, _, _, _, msg in read_messages(bag, [ifc.TERMINATION]):
        return {'reason': msg.message, **{kv.key: kv.value for kv in msg.values}}
    return {}
