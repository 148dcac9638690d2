"""`phobos-elevator launch`: the scenario through the whole ROS graph, recorded to a bag."""

import json
from pathlib import Path

from ..core import scenario
from ..core.errors import ConfigurationError
from .simulate import format_summary

# ends of a run that are failures of the run, not events of the physics (slack, swing)
FAILURES = ('command_timeout', 'integration_error')


def handle(args) -> int:
    from ..bag_summary import bag_summary
    from ..graph import run_graph
    overrides = dict(scenario.parse_override(item) for item in args.set)
    sc = scenario.load(args.scenario, overrides)
    bag = args.bag or Path('runs') / f'{sc.scenario}-bag'
    if bag.exists() and any(bag.iterdir()):
        raise ConfigurationError('--bag', str(bag), 'exists and is not empty')
    bag.parent.mkdir(parents=True, exist_ok=True)
    run = run_graph(sc, bag, controller=not args.no_controller, processes=args.processes,
                    extra_subscribers=args.wait_for_subscribers)
    summary = bag_summary(bag)
    summary['solver']['wall_s'] = run.wall_s
    if run.interrupted:
        summary['termination']['reason'] = 'interrupted'
    (bag / 'summary.json').write_text(json.dumps(summary, indent=2) + '\n')
    print(format_summary(summary))
    counts = ', '.join(f'{k} {v}' for k, v in sorted(summary['messages'].items()))
    print(f'  graph wall {run.wall_s:.1f} s; bag {bag} ({counts})')
    if run.interrupted:
        return 130
    return 1 if summary['termination']['reason'] in FAILURES else 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        'launch', help='run a scenario through the ROS 2 graph and record it',
        description='Start the dynamics, controller, separation (with a release) and recorder '
                    'nodes, run the scenario to its end, close the bag, print the summary.')
    parser.add_argument('scenario', metavar='SCENARIO_OR_FILE')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE')
    parser.add_argument('--bag', type=Path, default=None, metavar='DIR',
                        help='bag folder to create (default runs/<scenario>-bag)')
    parser.add_argument('--no-controller', action='store_true',
                        help='leave /elevator/reel_command to an external controller')
    parser.add_argument('--processes', action='store_true',
                        help='run each node in its own process')
    parser.add_argument('--wait-for-subscribers', type=int, default=0, metavar='N',
                        help='start only when N more nodes (your tools) read the joint states')
    parser.set_defaults(func=handle)
