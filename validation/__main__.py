"""`python -m validation [--out PATH | --check PATH]` (`make validation`).

Run every check and write the validation document (default docs/validation.md); or, with
`--check`, measure the checked figures (no wall times, no long runs) and say where a committed
document departs from them, exit 1 if it does anywhere (as `test/test_validation.py` does, here
for a process of its own: e.g. with `NUMBA_CPU_NAME=generic`).
"""

import argparse
from pathlib import Path
import sys
import time

from phobos_elevator_ros.core.warm_up import warm_up

from . import checks, document
from .figures import CHECKED


def _failed(values) -> list[str]:
    failed = []
    for key in sorted(values.used):
        figure = checks.FIGURES[key]
        if figure.kind in values.measured and not figure.holds(values.value(key)):
            cells = ' | '.join(figure.cells(values.value(key)))
            failed.append(f'check failed: {key}: {figure.label}: {cells}')
    return failed


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog='python -m validation',
                                     description=__doc__)
    action = parser.add_mutually_exclusive_group()
    action.add_argument('--out', default='docs/validation.md',
                        help='where to write the document (default docs/validation.md)')
    action.add_argument('--check', metavar='PATH',
                        help='compare the committed document PATH with the checked figures')
    args = parser.parse_args(argv)
    start = time.perf_counter()
    if args.check:
        values = document.Values(measured=(CHECKED,))
        found = document.differences(values, Path(args.check).read_text())
        found += _failed(values)
        for line in found:
            print(line)
        print(f'{args.check}: {len(values.used)} figures, {len(found)} differences, '
              f'{time.perf_counter() - start:.0f} s')
        return 1 if found else 0
    warm_up()                    # no wall time below includes Numba's compilation
    values = document.Values()
    text = document.render(values)
    failed = _failed(values)
    Path(args.out).write_text(text)
    print(f'wrote {args.out}: {len(values.used)} figures in {time.perf_counter() - start:.0f} s')
    for line in failed:
        print(line, file=sys.stderr)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
