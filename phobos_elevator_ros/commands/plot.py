"""`phobos-elevator plot BAG --out DIR`: the figures of `simulate`, drawn from a bag."""

from pathlib import Path
from types import SimpleNamespace


def handle(args) -> int:
    from .. import plotting
    from ..bag_summary import bag_summary, read_run
    run = read_run(args.bag)
    result = SimpleNamespace(series=run['series'], envelope={}, scenario=run['scenario'],
                             summary=bag_summary(args.bag), probe=None)
    for path in plotting.write_figures(result, args.out):
        print(path)
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser('plot', help='figures of a recorded bag')
    parser.add_argument('bag', type=Path, metavar='BAG')
    parser.add_argument('--out', type=Path, required=True, metavar='DIR')
    parser.set_defaults(func=handle)
