"""`phobos-elevator recover BAG`: a complete bag rebuilt from one whose recorder was killed.

Reads BAG's MCAP file(s) sequentially up to the first incomplete chunk and writes every message
found, unchanged, into a new bag (default `BAG-recovered` next to BAG) with metadata.yaml and a
finalised MCAP file; prints how many messages it recovered per topic. BAG is not modified.
"""

from pathlib import Path

from ..core.errors import ConfigurationError


def handle(args) -> int:
    from ..bag.recover import default_output, recover_bag
    bag = args.bag
    if not bag.is_dir() or not any(bag.glob('*.mcap')):
        raise ConfigurationError('BAG', str(bag), 'is not a bag folder with an .mcap file')
    out = args.out or default_output(bag)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigurationError('--out', str(out), 'exists and is not an empty folder')
    result = recover_bag(bag, out)
    for name, scan in result['files']:
        state = 'complete' if scan.complete else \
            f'cut short ({scan.stopped_by or "ends without a footer"})'
        print(f'{bag / name}: {state}; {scan.chunks} whole chunks, '
              f'{len(scan.messages)} messages')
    total = sum(result['counts'].values())
    print(f'recovered {total} messages into {result["out"]}:')
    for topic, count in sorted(result['counts'].items()):
        print(f'  {topic}: {count}')
    return 0


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        'recover', help='rebuild a complete bag from a cut-short one (recorder killed)',
        description="Read the whole chunks of BAG's MCAP file and write them into a new, "
                    'finalised bag (metadata.yaml, summary, indexes).')
    parser.add_argument('bag', type=Path, metavar='BAG')
    parser.add_argument('--out', type=Path, default=None, metavar='DIR',
                        help='bag folder to create (default BAG-recovered next to BAG)')
    parser.set_defaults(func=handle)
