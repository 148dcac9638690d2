"""docs/validation.md: `validation.md.in` with the figures of `checks` filled in.

The template is the document's text with placeholders: `${key}` is the figure `key` as the
prose prints it (escaped as a table cell on a line that starts with `|`), `${checks: key ...}`
a table of those figures' checks (`check_table`), `${table: name}` a table built here from the
constants of `checks` (`TABLES`). A line that ends in a backslash goes on at the next one, whose
indent is dropped: a table row written one cell a line.

`render(values)` writes the document; `values` gives each figure's printed text and table
cells, or a mask for the kinds it does not measure. `differences(values, committed)` says where a
committed document departs from the rendering: its text must be the same but at the masked
figures (wall times, long runs), and each figure within its spread across machines
(`figures.accepts`).
"""

import difflib
from pathlib import Path
import re

from .checks import case_key, CASES, ELEMENTS_M, FIGURES, SPEEDS, TIMED
from .figures import accepts, CHECKED, LONG, MACHINE
from .lumped_checks import CONVERGENCE_COLUMNS, CONVERGENCE_M

TEMPLATE = Path(__file__).with_name('validation.md.in')
PLACEHOLDER = re.compile(r'\$\{([^}]*)\}')
CONTINUED = re.compile(r'\\\n *')      # a backslash at the end of a line, the next one's indent
MASK = '\ue000'            # stands for a figure the rendering did not measure
SLOT = '\ue001{}\ue002'    # stands for the figure printed at that place, in `Slots`


class Values:
    """The figures' values, measured on first use for the kinds in `measured`.

    Records the keys the document uses.
    """

    def __init__(self, measured=(CHECKED, MACHINE, LONG)):
        self.measured = set(measured)
        self.used: set[str] = set()
        self._values: dict = {}

    def value(self, key: str):
        if key not in self._values:
            self._values[key] = FIGURES[key].measure()
        return self._values[key]

    def _masked(self, key: str) -> bool:
        self.used.add(key)
        return FIGURES[key].kind not in self.measured

    def __call__(self, key: str) -> str:
        """Return the figure as the prose prints it."""
        return MASK if self._masked(key) else FIGURES[key].show(self.value(key))

    def cells(self, key: str) -> tuple:
        return (MASK,) * 4 if self._masked(key) else FIGURES[key].cells(self.value(key))


class Slots(Values):
    """A rendering with each measured figure left open: a slot that remembers what goes there.

    Shares the measured values of `values`; `slots[k]` is (key, part) of slot k: part None for
    the prose, 0-3 for a table's cells.
    """

    def __init__(self, values: Values):
        super().__init__(values.measured)
        self._values, self.used = values._values, values.used
        self.slots: list[tuple[str, int | None]] = []

    def _slot(self, key: str, part: int | None) -> str:
        self.slots.append((key, part))
        return SLOT.format(len(self.slots) - 1)

    def __call__(self, key: str) -> str:
        return MASK if self._masked(key) else self._slot(key, None)

    def cells(self, key: str) -> tuple:
        return (MASK,) * 4 if self._masked(key) else tuple(self._slot(key, k) for k in range(4))


def differences(values: Values, committed: str) -> list[str]:
    """Where `committed` departs from the rendering of `values`, one text per place; [] if nowhere.

    Text outside the figures must be equal, a masked figure may be anything within its cell or
    line, and each measured figure must print a value within its spread of the measured one.
    """
    slots = Slots(values)
    pieces = re.split('\ue001([0-9]+)\ue002|(\ue000)', render(slots))
    expression, order = [re.escape(pieces[0])], []
    for k in range(1, len(pieces), 3):
        slot, mask, after = pieces[k:k + 3]
        if slot is not None:
            expression.append('([^\n]*?)')
            order.append(int(slot))
        else:
            expression.append('[^|\n]*?')
        expression.append(re.escape(after))
    match = re.compile(''.join(expression)).fullmatch(committed)
    if match is None:
        shown = render(values).replace(MASK, '<machine figure or long run>')
        return ['the text around the figures differs:\n' + '\n'.join(difflib.unified_diff(
            committed.splitlines(), shown.splitlines(), 'committed', 'regenerated',
            lineterm='', n=1))]
    found = []
    for group, slot in enumerate(order, start=1):
        key, part = slots.slots[slot]
        text = match.group(group).replace('&#124;', '|')      # as `_escape` wrote it
        if not accepts(FIGURES[key], part, values.value(key), text):
            line = committed.count('\n', 0, match.start(group)) + 1
            where = 'prose' if part is None else f'cell {part + 1}'
            expected = (FIGURES[key].show(values.value(key)) if part is None
                        else FIGURES[key].cells(values.value(key))[part])
            found.append(f'line {line}, `{key}` ({where}): committed {text!r}, '
                         f'regenerated {expected!r}')
    return found


def check_table(v: Values, keys) -> str:
    """One row per figure: what, measured, reference, difference, tolerance, check key."""
    lines = ['| figure | measured | reference | difference | tolerance | check |',
             '|---|---|---|---|---|---|']
    for key in keys:
        cells = (FIGURES[key].label,) + v.cells(key) + (f'`{key}`',)
        lines.append('| ' + ' | '.join(_escape(c) for c in cells) + ' |')
    return '\n'.join(lines)


def _escape(text: str) -> str:
    return text.replace('|', '&#124;')


def table(header, rows) -> str:
    lines = ['| ' + ' | '.join(_escape(c) for c in header) + ' |', '|' + '---|' * len(header)]
    lines += ['| ' + ' | '.join(_escape(c) for c in row) + ' |' for row in rows]
    return '\n'.join(lines)


# -- the tables built from the constants of `checks` ------------------------------------------
def wall_times(v: Values) -> str:
    rows = []
    for name in TIMED:
        end = v(f'wall.{name}.end')
        if name == 'probe-release':
            end += f', Mars impact after {v("probe.1500.time")}'
        rows.append((name, v(f'wall.{name}.simulated'), end, v(f'wall.{name}.slack'),
                     v(f'wall.{name}.nfev'), v(f'wall.{name}.core'), v(f'wall.{name}.inprocess'),
                     v(f'wall.{name}.process')))
    return table(('scenario', 'simulated', 'end', 'slack events', 'right-hand-side evaluations',
                  'core wall', 'in-process', '`simulate` wall (with CSV and figures)'), rows)


def feedback_cases(v: Values) -> str:
    rows = []
    for label, overrides in CASES:
        key = f'fb.case.{case_key(overrides)}'
        rows.append((label, v(f'{key}.arrival'), v(f'{key}.swing'), v(f'{key}.final'),
                     v(f'{key}.t2')))
    return table(('change', 'arrival', 'max |th2| (rad)', 'final swing (rad)', 'T2 min'), rows)


def speed_trade(v: Values) -> str:
    return table(('V (m/s)',) + tuple(f'{speed:g}' for speed in SPEEDS),
                 [('arrival',) + tuple(v(f'trade.{s:g}.arrival') for s in SPEEDS),
                  ('final swing',) + tuple(v(f'trade.{s:g}.final') for s in SPEEDS),
                  ('three-phase at V: arrival / end',)
                  + tuple(v(f'trade.{s:g}.three_phase') for s in SPEEDS)])


def element_lengths(v: Values) -> str:
    rows = []
    for m in ELEMENTS_M:
        k = f'long.elements.{m / 1e3:g}'
        rows.append((f'{m / 1e3:g} km' + (' (default)' if m == 100e3 else ''),
                     v(f'{k}.nodes'), v(f'{k}.steps'), v(f'{k}.nfev'), v(f'{k}.wall'),
                     v(f'{k}.largest'), v(f'{k}.final')))
    return table(('`tether_max_element_m`', 'nodes at the end', 'steps',
                  'right-hand-side evaluations', 'wall', 'largest tension', 'final th2'), rows)


def convergence(v: Values) -> str:
    """Issue 23: each element length's figures and, below it, their difference from the above."""
    header = ('elements',) + tuple(label for _, label, _ in CONVERGENCE_COLUMNS) + ('core wall',)
    rows = []
    for k, m in enumerate(CONVERGENCE_M):
        rows.append((f'{m / 1e3:g} km',) + tuple(v(f'conv.{m / 1e3:g}.{key}')
                                                 for key, _, _ in CONVERGENCE_COLUMNS)
                    + (v(f'conv.{m / 1e3:g}.wall'),))
        if k > 0:
            rows.append(('difference',) + tuple(v(f'conv.{m / 1e3:g}.{key}.diff')
                                                for key, _, _ in CONVERGENCE_COLUMNS) + ('',))
    return table(header, rows)


TABLES = {build.__name__: build for build in (wall_times, feedback_cases, speed_trade,
                                              element_lengths, convergence)}


def render(v: Values) -> str:
    """Return the template with every placeholder filled from `v`."""
    text = CONTINUED.sub('', TEMPLATE.read_text())

    def fill(match) -> str:
        kind, colon, names = match.group(1).partition(':')
        if colon and kind == 'checks':
            return check_table(v, names.split())
        if colon and kind == 'table':
            return TABLES[names.strip()](v)
        shown = v(match.group(1))
        in_table = text.startswith('|', text.rfind('\n', 0, match.start()) + 1)
        return _escape(shown) if in_table else shown
    return PLACEHOLDER.sub(fill, text)
