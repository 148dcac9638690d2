"""Command-line entry point: ``phobos-elevator <command> [options]``.

Each sub-command lives in its own module exposing ``register(subparsers)``,
which adds a parser and calls ``parser.set_defaults(func=handler)``; the
handler receives the parsed ``argparse.Namespace`` and returns an exit code.
Add such modules to ``_COMMANDS``.
"""

import argparse
import signal
import sys

# Loading the commands (NumPy, Numba, the core) takes a second or more: a Ctrl-C meanwhile is
# noted here and answered by `main` once they are loaded, rather than lost inside an import.
_EARLY_SIGNALS = []
for _sig in (signal.SIGINT, signal.SIGTERM):
    signal.signal(_sig, lambda number, frame: _EARLY_SIGNALS.append(number))

from phobos_elevator_ros import __version__  # noqa: E402
from phobos_elevator_ros.commands import (  # noqa: E402
    launch,
    plot,
    recover,
    replay,
    scenarios,
    simulate,
    summarize,
    sweep,
)
from phobos_elevator_ros.core.errors import ElevatorError  # noqa: E402

# Sub-command modules, each exposing register(subparsers).
_COMMANDS = [simulate, launch, summarize, plot, scenarios, replay, recover, sweep]


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='phobos-elevator',
        description='Phobos space elevator simulation and telemetry tools.')
    parser.add_argument('--version', action='version',
                        version=f'phobos-elevator {__version__}')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND')
    subparsers.required = True
    for module in _COMMANDS:
        module.register(subparsers)
    return parser


def main(argv=None) -> int:
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if _EARLY_SIGNALS:
        print('phobos-elevator: interrupted while starting; nothing was started',
              file=sys.stderr)
        return 128 + _EARLY_SIGNALS[0]
    parser = build_parser()
    args_list = sys.argv[1:] if argv is None else list(argv)
    if not args_list:
        parser.print_help()
        return 2
    args = parser.parse_args(args_list)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print('phobos-elevator: interrupted', file=sys.stderr)
        return 128 + signal.SIGINT
    except ElevatorError as exc:
        print(f'phobos-elevator: error: {exc}', file=sys.stderr)
        return 2 if isinstance(exc, ValueError) else 1
    except MemoryError:
        print('phobos-elevator: error: out of memory (MemoryError): the run stopped, nothing '
              'was kept', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
