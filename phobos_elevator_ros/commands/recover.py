"""`phobos-elevator recover BAG`: a complete bag rebuilt from the intact chunks of a damaged one.

BAG's recorder was killed (no metadata.yaml, no footer) or its files are damaged (chunks that do
not match their CRC). Reads BAG's MCAP file(s) whole, keeps every intact chunk, writes its
messages, unchanged, into a new bag (default `BAG-recovered` next to BAG) with metadata.yaml and a
finalised MCAP file; prints per file how it ends, each chunk it left out and why, how many
messages it kept and dropped, and the count per topic. BAG is not modified.
"""

from pathlib import Path

from ..core.errors import ConfigurationError


def handle(args) -> int:
    from ..bag.layout import mcap_files
    from ..bag.salvage import default_output, recover_bag
    bag = args.bag
    mcap_files(bag, closed=False)          # a folder with .mcap files, else one line
    out = args.out or default_output(bag)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigurationError('--out', str(out), 'exists and is not an empty folder')
    result = recover_bag(bag, out)
    dropped, exact = 0, True
    for name, found in result['files']:
        state = 'ends with its footer' if found.complete else \
            f'cut short ({found.end or "ends without its footer"})'
        print(f'{bag / name}: {state}; {len(found.chunks)} intact chunks, '
              f'{len(found.messages)} messages kept')
        for defect in found.defects:
            held = '' if defect.messages is None else f' ({defect.messages} messages)'
            print(f'  left out {defect.where()}{held}: {defect.reason}')
        lost, known = found.dropped()
        dropped, exact = dropped + lost, exact and known
    if result['orphaned']:
        print(f'  left out {result["orphaned"]} messages whose channel was defined only in a '
              'damaged chunk')
        dropped += result['orphaned']
    total = sum(result['counts'].values())
    lost = f'{dropped} messages dropped' if exact else \
        f'{dropped} counted messages dropped, and those of a chunk cut short or unindexed'
    print(f'recovered {total} messages into {result["out"]} ({lost}):')
    for topic, count in sorted(result['counts'].items()):
        print(f'  {topic}: {count}')
    return 0


def register(parser) -> None:
    parser.description = (
        "Read BAG's MCAP files, keep every chunk that matches its CRC and write them into a new, "
        'finalised bag (metadata.yaml, summary, indexes).')
    parser.add_argument('bag', type=Path, metavar='BAG')
    parser.add_argument('--out', type=Path, default=None, metavar='DIR',
                        help='bag folder to create (default BAG-recovered next to BAG)')
    parser.set_defaults(func=handle)
