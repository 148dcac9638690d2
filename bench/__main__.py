"""`python -m bench [--rows 1,2,...]`: the benchmark suite; see bench/README.md.

Prints one table (medians over repetitions, ratios) and writes it, with the raw measurements,
the targets and the profiles, to bench/results/latest.json.
"""

import argparse
import os
import sys

# The graph runs and the recorder talk DDS: keep them off other people's domains, on this host.
DOMAINS = range(121, 131)


def _set_ros_environment(domain: int) -> None:
    if domain not in DOMAINS or domain + 1 not in DOMAINS:
        raise SystemExit(f'bench: --domain {domain}: must be in 121-129 (the recorder row uses '
                         'the next one as well)')
    os.environ['ROS_DOMAIN_ID'] = str(domain)
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


def parse_args(argv=None):
    parser = argparse.ArgumentParser(prog='python -m bench', description=__doc__)
    parser.add_argument('--rows', default='1,2,3,4,5,6,7',
                        help='comma-separated rows to run (default all: 1,2,3,4,5,6,7)')
    parser.add_argument('--reps', type=int, default=3,
                        help='repetitions of each timed core/baseline run (median reported)')
    parser.add_argument('--sweep-runs', default='auto',
                        help="row 6: number of release lengths (200, 40, ...) or 'auto' (200 "
                             'if the estimate fits the time budget, else 40)')
    parser.add_argument('--budget-s', type=float, default=540.0,
                        help='wall budget of the whole suite used by --sweep-runs auto')
    parser.add_argument('--rates', default='1000,2500,5000,10000,20000',
                        help='row 4: publish rates, msg/s')
    parser.add_argument('--rate-duration-s', type=float, default=3.0,
                        help='row 4: seconds of publishing per rate')
    parser.add_argument('--domain', type=int,
                        default=int(os.environ.get('BENCH_ROS_DOMAIN_ID', '127')),
                        help='ROS_DOMAIN_ID of the graph runs (121-129; row 4 uses domain + 1)')
    parser.add_argument('--no-profile', action='store_true',
                        help='skip the cProfile lines of targets not met')
    parser.add_argument('--out', default=None,
                        help='JSON output (default bench/results/latest.json)')
    args = parser.parse_args(argv)
    text = args.rows
    try:
        args.rows = sorted({int(r) for r in text.split(',') if r.strip()})
    except ValueError:
        parser.error(f'--rows {text!r}: comma-separated numbers 1-7')
    if not args.rows or any(r not in range(1, 8) for r in args.rows):
        parser.error(f'--rows {text!r}: rows are 1-7')
    if args.reps < 1:
        parser.error('--reps must be >= 1')
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    _set_ros_environment(args.domain)
    from .suite import Suite
    return Suite(args).run()


if __name__ == '__main__':
    sys.exit(main())
