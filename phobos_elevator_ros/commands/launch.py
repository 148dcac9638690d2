"""`phobos-elevator launch`: the scenario through the whole ROS graph, recorded to a bag.

Exit status: 0 for a run that ended (completed or a physical stopping event), 1 for a failed run
(`command_timeout`, `integration_error`, `recording_failed`, `node_failed`, `timeout`,
`graph_conflict`, `startup_timeout`), 2 for a bad argument (scenario, `--bag`, another elevator
graph already on the ROS domain) before any node starts, and 128 + the signal's number when the
run was stopped by a signal (130 for SIGINT, 143 for SIGTERM), as a shell reports it. A stopped
run still closes its bag and prints the summary of what was recorded, its end `interrupted at
t = ...`, the stamp of the last recorded joint state.

`--bag DIR` is checked before anything starts: it must not exist or be an empty folder; the
nearest existing ancestor must be a folder (not a file) on a writable file system (os.access,
which for root still refuses a read-only file system) with at least
`outputs.BAG_MIN_FREE_BYTES` free (one chunk and 256 KiB: what the recorder needs to stop
cleanly). Folders created for it are removed
again if the run cannot start. A run whose estimated size (`outputs.estimate`, as for
`simulate`) exceeds `outputs.SIZE_LIMIT_BYTES` is refused before anything starts, unless
`--allow-large`.
"""

import json
from pathlib import Path
import signal
import sys

from . import add_scenario_arguments, bounded, MAX_READERS
from ..bag.layout import anything_recorded
from ..core import scenario
from ..outputs import (
    check_bag_path,
    check_size,
    make_bag_dir,
    remove_folders,
    SIZE_LIMIT_BYTES,
)
from ..report import format_summary

# ends of a run that are failures of the run, not events of the physics (slack, swing)
DISCOVERY_RANGES = ('localhost', 'subnet', 'off', 'system_default')


def last_joint_state_s(bag) -> float | None:
    """Return the header stamp (s) of the last joint state recorded in the bag.

    None when it holds none or its chunks fail their CRCs (`summarize` then says why).
    """
    from mcap.reader import make_reader

    from .. import interfaces as ifc
    from ..bag.types import typestore
    for path in sorted(Path(bag).glob('*.mcap')):
        with open(path, 'rb') as stream:
            try:
                for _, _, message in make_reader(stream, validate_crcs=True).iter_messages(
                        topics=[ifc.JOINT_STATES], reverse=True):
                    msg = typestore().deserialize_cdr(
                        message.data, 'sensor_msgs/msg/JointState')
                    return msg.header.stamp.sec + msg.header.stamp.nanosec / 1e9
            except Exception:       # a damaged file: no stamp trusted from it
                return None
    return None


def _end_reason(run) -> str | None:
    """Return the termination reason the launcher imposes, or None to keep the bag's."""
    if run.signal is not None:
        return 'interrupted'
    if run.failure:
        return run.failure.split(':')[0]
    return 'interrupted' if run.interrupted else None


def handle(args) -> int:
    from ..nodes.graph import StopRequest
    with StopRequest() as stop:       # a signal from here on stops the run in order
        return _launch(args, stop)


def _launch(args, stop) -> int:
    overrides = dict(scenario.parse_override(item) for item in args.set)
    sc = scenario.load(args.scenario, overrides)
    if not args.allow_large:
        check_size(sc)         # the bag holds the samples simulate's files do, in CDR
    bag = args.bag or Path('runs') / f'{sc.scenario}-bag'
    check_bag_path(bag)
    from ..bag.summary import bag_summary
    from ..nodes.graph import run_graph
    from ..nodes.runner import restrict_discovery
    restrict_discovery(args.discovery_range.upper())      # for every node process too
    created = make_bag_dir(bag)
    try:
        run = run_graph(sc, bag, controller=not args.no_controller, processes=args.processes,
                        extra_subscribers=args.wait_for_subscribers, stop=stop)
    except BaseException:
        if not bag.is_dir() or not any(bag.iterdir()):
            remove_folders(created)
        raise
    reason = _end_reason(run)
    stopped_by = signal.Signals(run.signal).name if run.signal is not None else None
    status = 128 + run.signal if run.signal is not None else None
    if not anything_recorded(bag):
        remove_folders(created)
        print(f'phobos-elevator: {"stopped by " + stopped_by if stopped_by else "error"}: '
              f'{run.failure or reason or "the run ended"} before anything was recorded; '
              f'{bag} not kept', file=sys.stderr)
        return status or 1
    if not (bag / 'metadata.yaml').is_file():
        hint = f'; `phobos-elevator recover {bag}` rebuilds a bag from what was written'
        print(f'phobos-elevator: error: {bag}: the bag was not closed '
              f'({run.failure or reason or "no data"}){hint}', file=sys.stderr)
        return status or 1
    try:
        summary = bag_summary(bag)
    except (ValueError, IndexError):   # ended before the first state
        if stopped_by:                 # a signal in start-up (waiting for readers): nothing ran
            remove_folders(created)
            print(f'phobos-elevator: stopped by {stopped_by}: {reason} before a state was '
                  f'recorded; {bag} not kept', file=sys.stderr)
            return status
        from ..bag.summary import recorded_termination
        end = recorded_termination(bag)
        print(f'phobos-elevator: error: {reason or end.get("reason", "run ended")} before a state '
              f'was recorded{": " + end["detail"] if "detail" in end else ""}; bag {bag}',
              file=sys.stderr)
        return status or 1
    summary['solver']['wall_s'] = run.wall_s
    if reason is not None:
        summary['termination']['reason'] = reason
        t_last = last_joint_state_s(bag)
        if t_last is not None:
            summary['termination']['t_s'] = t_last
    if stopped_by:
        summary['termination']['signal'] = stopped_by
    if run.failure:
        summary['termination']['failure'] = run.failure
    (bag / 'summary.json').write_text(json.dumps(summary, indent=2, allow_nan=False) + '\n')
    print(format_summary(summary))
    counts = ', '.join(f'{k} {v}' for k, v in sorted(summary['messages'].items()))
    print(f'  graph wall {run.wall_s:.1f} s; bag {bag} ({counts})')
    if stopped_by:
        print(f'  stopped by {stopped_by}: the bag holds what was recorded before it')
    if run.failure:
        print(f'phobos-elevator: error: run failed: {run.failure}', file=sys.stderr)
    if status is not None:
        return status
    from ..interfaces import FAILED_TERMINATIONS
    return 1 if summary['termination']['reason'] in FAILED_TERMINATIONS else 0


def register(parser) -> None:
    parser.description = (
        'Start the dynamics, controller, separation (hovering runs) and recorder nodes, run the '
        'scenario to its end, close the bag, print the summary. SIGINT/SIGTERM stop the run '
        'cleanly (exit status 130/143).')
    add_scenario_arguments(parser)
    parser.add_argument('--bag', type=Path, default=None, metavar='DIR',
                        help='bag folder to create (default runs/<scenario>-bag)')
    parser.add_argument('--no-controller', action='store_true',
                        help='leave /elevator/reel_command to an external controller')
    parser.add_argument('--processes', action='store_true',
                        help='run each node in its own process')
    parser.add_argument('--wait-for-subscribers', type=bounded(int, 0, MAX_READERS), default=0,
                        metavar='N', help='start only when N more nodes (your tools) read the '
                                          f'joint states (0 to {MAX_READERS})')
    parser.add_argument('--discovery-range', choices=DISCOVERY_RANGES, default='localhost',
                        help='ROS_AUTOMATIC_DISCOVERY_RANGE of every node (default localhost: '
                             'no other host can see or drive the graph; subnet opens it to the '
                             'local network)')
    parser.add_argument('--allow-large', action='store_true',
                        help='run even if the estimated outputs plus memory (as for simulate) '
                             f'exceed {SIZE_LIMIT_BYTES / 1024 ** 3:g} GiB')
    parser.set_defaults(func=handle)
