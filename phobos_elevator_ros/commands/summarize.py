"""`phobos-elevator summarize BAG`: the run summary computed from a recorded bag."""

import json
from pathlib import Path

from ..report import format_summary


def handle(args) -> int:
    from ..bag.summary import bag_summary
    summary = bag_summary(args.bag)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(format_summary(summary))
    return 0


def register(parser) -> None:
    parser.add_argument('bag', type=Path, metavar='BAG')
    parser.add_argument('--json', action='store_true', help='print summary.json instead')
    parser.set_defaults(func=handle)
