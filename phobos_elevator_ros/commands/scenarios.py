"""`phobos-elevator scenarios`: list the built-in scenarios, one line each."""

from ..core import scenario


def describe(name: str) -> str:
    """Return the first comment line of the scenario file, without its '#'."""
    path = scenario.resolve(name)
    for line in path.read_text().splitlines():
        if line.startswith('#'):
            return line.lstrip('# ').strip()
    return ''


def handle(args) -> int:
    names = scenario.builtin_names()
    width = max(len(n) for n in names)
    for name in names:
        print(f'{name:<{width}}  {describe(name)}')
    return 0


def register(parser) -> None:
    parser.set_defaults(func=handle)
