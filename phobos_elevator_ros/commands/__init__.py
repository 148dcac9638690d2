"""Sub-commands of the `phobos-elevator` tool (`cli.COMMANDS`), one module each with `register`."""

import argparse

from ..core.errors import shown

# ROS 2 on Linux: at most 120 processes per domain and host (docs: About Domain ID)
MAX_READERS = 120


def add_scenario_arguments(parser, set_help: str = 'override a scenario parameter '
                                                   '(repeatable)') -> None:
    """SCENARIO_OR_FILE and --set NAME=VALUE, as every scenario-running command takes them."""
    parser.add_argument('scenario', metavar='SCENARIO_OR_FILE',
                        help='a built-in scenario name (see `phobos-elevator scenarios`) or a '
                             'ROS 2 parameters YAML file')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help=set_help)


def bounded(kind, low, high, open_low: bool = False):
    """Return an argparse `type` reading `kind` (int or float) in [low, high] ((low, high]).

    Anything else (text, NaN, infinities, out of range) is refused at parse time with one line
    naming the option, the value given and the range (cli._Parser.error), exit status 2.
    """
    what = 'a whole number' if kind is int else 'a number'
    allowed = f'{what} in {"(" if open_low else "["}{low:g}, {high:g}]'

    def check(text: str):
        try:
            value = kind(text)
        except (ValueError, OverflowError):
            value = None
        if value is None or not ((low < value) if open_low else (low <= value)) \
                or not value <= high:
            raise argparse.ArgumentTypeError(f'{shown(text)} is not {allowed}')
        return value
    return check
