"""`python -m phobos_elevator_ros.validation [--out PATH]` (`make validation`).

Run every check and write the validation document (default docs/validation.md).
"""

import argparse
from pathlib import Path
import sys
import time

from . import checks, document, walls


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='python -m phobos_elevator_ros.validation',
                                     description=__doc__)
    parser.add_argument('--out', default='docs/validation.md',
                        help='where to write the document (default docs/validation.md)')
    args = parser.parse_args(argv)
    start = time.perf_counter()
    walls.warm_up()
    values = document.Values()
    text = document.render(values)
    failed = [key for key in sorted(values.used)
              if not checks.FIGURES[key].holds(values.value(key))]
    Path(args.out).write_text(text)
    print(f'wrote {args.out}: {len(values.used)} figures in {time.perf_counter() - start:.0f} s')
    for key in failed:
        figure = checks.FIGURES[key]
        cells = ' | '.join(figure.cells(values.value(key)))
        print(f'check failed: {key}: {figure.label}: {cells}', file=sys.stderr)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
