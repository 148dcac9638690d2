"""A figure of the validation document: what is measured, against what, to which tolerance.

A `Figure` measures a value from the runs and may carry a reference (the paper's figure, an
analytic value, another model's run or a target) with a relation that must hold:
    abs      |value - reference| <= tolerance
    rel      |value / reference - 1| <= tolerance
    max      value <= reference         (a bound or target: reference is the largest allowed)
    min      value >= reference
    equal    value == reference          (outcomes, counts)
A figure without a reference is a measured value stated to the digits printed. `kind` says
whether the tests assert it (CHECKED), or it is a machine figure (MACHINE: wall times) or a long
run (LONG, minutes) that only `make validation` measures: those two are neither asserted nor
compared.

Numba and BLAS pick their instructions by CPU (fused multiply-add, vector width), so a figure's
last bits differ from one machine to the next. Each figure states how far: `spread`, relative to
its value (default `SPREAD`), widened to the figure's noise floor. The document test accepts a
committed figure when each printed number lies within the numbers printed for the regenerated
value moved by its spread, give or take half a unit of its last digit (`Figure.accepts`). A
figure that is itself at rounding level (`noise=True`: a round-off residual, the difference of
two formulations of the same physics) is printed as its bound, "below 5e-7 rad", not as its
noise: the tolerance of an `abs` relation to 0, the reference of a `max` relation.
"""

from dataclasses import dataclass
import math
import re
from typing import Callable

CHECKED, MACHINE, LONG = 'checked', 'machine', 'long'
RELATIONS = ('abs', 'rel', 'max', 'min', 'equal')
SPREAD = 1e-6      # default spread of a figure across machines, relative to its value
# a printed number: sign, digits with thousands commas, decimals, exponent (the formats below)
NUMBER = re.compile('[+\N{MINUS SIGN}-]?[0-9][0-9,]*(?:\\.([0-9]+))?'
                    '(?:e([+\N{MINUS SIGN}-]?[0-9]+))?')


def _plain(value: float, decimals: int) -> str:
    return f'{value:,.{max(decimals, 0)}f}'.replace('-', '\N{MINUS SIGN}')


def fixed(decimals: int) -> Callable[[float], str]:
    """Format with fixed decimals, thousands separated.

    fixed(1)(472367.2) -> '472,367.2'
    """
    return lambda v: _plain(v, decimals)


def sig(digits: int) -> Callable[[float], str]:
    """`digits` significant digits, never in exponent form.

    sig(3)(0.01534) -> '0.0153'
    """
    def format_(v: float) -> str:
        if v == 0.0 or not math.isfinite(v):
            return _plain(v, digits - 1) if math.isfinite(v) else str(v)
        decimals = digits - 1 - math.floor(math.log10(abs(v)))
        return _plain(round(v, decimals), decimals)
    return format_


def sci(digits: int) -> Callable[[float], str]:
    """Exponent form.

    sci(2)(3.14e-7) -> '3.1e-7'
    """
    def format_(v: float) -> str:
        if v == 0.0:
            return '0'
        mantissa, exponent = f'{v:.{digits - 1}e}'.split('e')
        return f'{mantissa}e{int(exponent)}'.replace('-', '\N{MINUS SIGN}')
    return format_


def percent(decimals: int) -> Callable[[float], str]:
    """Return a fraction as per cent.

    percent(1)(0.0678) -> '6.8 %'
    """
    return lambda v: _plain(100.0 * v, decimals) + ' %'


def days(decimals: int = 2) -> Callable[[float], str]:
    """Seconds as days.

    days()(175559.0) -> '2.03 d'
    """
    return lambda v: _plain(v / 86400.0, decimals) + ' d'


def text(v) -> str:
    return str(v)


def listing(each: Callable[[float], str], sep: str = ', ') -> Callable[[list], str]:
    """Return a sequence, each element formatted.

    listing(sig(2))([0.98, 0.35]) -> '0.98, 0.35'
    """
    return lambda values: sep.join(each(v) for v in values)


@dataclass(frozen=True)
class Figure:
    key: str
    label: str
    measure: Callable[[], object]
    fmt: Callable[[object], str] = sig(4)
    unit: str = ''
    reference: object = None          # a value, or a callable giving it
    source: str = ''                  # where the reference comes from
    relation: str | None = None
    tolerance: float = 0.0
    kind: str = CHECKED
    diff_fmt: Callable[[float], str] = sig(2)
    spread: float = SPREAD            # across machines, relative to the value
    noise: bool = False               # a value at rounding level: printed as its bound

    def __post_init__(self):
        if (self.relation is None) != (self.reference is None):
            raise ValueError(f'{self.key}: a reference needs a relation and vice versa')
        if self.relation is not None and self.relation not in RELATIONS:
            raise ValueError(f'{self.key}: relation {self.relation!r} not in {RELATIONS}')
        if self.noise and not (self.relation == 'max' or (self.relation == 'abs'
                                                          and self.reference == 0.0)):
            raise ValueError(f'{self.key}: a noise figure needs a max relation or abs to 0')

    def bound(self) -> float:
        """Return the bound a noise figure prints: the reference of `max`, else the tolerance."""
        return self.reference_value() if self.relation == 'max' else self.tolerance

    def reference_value(self):
        return self.reference() if callable(self.reference) else self.reference

    def holds(self, value) -> bool:
        """Whether `value` meets the reference at the stated tolerance (True without one)."""
        if self.relation is None:
            return True
        ref = self.reference_value()
        if self.relation == 'abs':
            return abs(value - ref) <= self.tolerance
        if self.relation == 'rel':
            return abs(value / ref - 1.0) <= self.tolerance
        if self.relation == 'max':
            return value <= ref
        if self.relation == 'min':
            return value >= ref
        return value == ref

    def show(self, value) -> str:
        """Return the value as the document prints it, with its unit."""
        if self.noise and self.holds(value):
            return f'below {self._with_unit(self.bound())}'
        return self._with_unit(value)

    def _with_unit(self, value) -> str:
        return self.fmt(value) + (f' {self.unit}' if self.unit else '')

    def cells(self, value, ref=None) -> tuple[str, str, str, str]:
        """(measured, reference, difference, tolerance) as the tables print them.

        `ref` stands for the reference's value when given.
        """
        measured = self.show(value)
        if self.relation is None:
            return measured, '\N{EM DASH}', '\N{EM DASH}', 'as printed'
        ref = self.reference_value() if ref is None else ref
        reference = self._with_unit(ref) + (f' ({self.source})' if self.source else '')
        if self.noise and self.holds(value):
            return (measured, reference, '\N{EM DASH}', '\N{PLUS-MINUS SIGN}' +
                    self.diff_fmt(self.tolerance) + (f' {self.unit}' if self.unit else '')
                    if self.relation == 'abs' else 'at most the reference')
        if self.relation == 'rel':
            return (measured, reference, _signed(sci(2)(value / ref - 1.0)),
                    f'\N{PLUS-MINUS SIGN}{_relative(self.tolerance)} relative')
        if self.relation == 'equal':
            return measured, reference, '\N{EM DASH}', 'exactly'
        unit = f' {self.unit}' if self.unit else ''
        difference = _signed(self.diff_fmt(value - ref)) + unit
        if self.relation == 'abs':
            return (measured, reference, difference,
                    f'\N{PLUS-MINUS SIGN}{self.diff_fmt(self.tolerance)}{unit}')
        bound = 'at most' if self.relation == 'max' else 'at least'
        return measured, reference, difference, f'{bound} the reference'


def _signed(number: str) -> str:
    """Return a formatted difference with its sign: '+' before a positive one."""
    return number if number.startswith('\N{MINUS SIGN}') or number == '0' else '+' + number


def _relative(tolerance: float) -> str:
    return percent(1 if tolerance < 0.1 else 0)(tolerance) if tolerance >= 1e-3 else \
        sci(1)(tolerance)


def _moved(value, by: float, spread: float):
    """Value (a number, or each number of a sequence) moved by `by` times its spread."""
    if isinstance(value, bool) or not isinstance(value, (float, list, tuple)):
        return value
    if isinstance(value, (list, tuple)):
        return type(value)(_moved(v, by, spread) for v in value)
    return value + by * spread * abs(value)


def _numbers(text: str) -> list[tuple[float, float]]:
    """Each number printed in `text`, with half a unit of its last printed digit."""
    found = []
    for match in NUMBER.finditer(text):
        token = match.group(0).replace('\N{MINUS SIGN}', '-').replace(',', '')
        decimals = len(match.group(1) or '')
        exponent = int((match.group(2) or '0').replace('\N{MINUS SIGN}', '-'))
        found.append((float(token), 0.5 * 10.0 ** (exponent - decimals)))
    return found


def printed_within(text: str, renderings) -> bool:
    """Whether `text` is shaped as the renderings, each number within theirs.

    Within the smallest and largest of the renderings' numbers at that place, give or take half
    a unit of each one's last digit.
    """
    shape = NUMBER.sub('#', text)
    if any(NUMBER.sub('#', r) != shape for r in renderings):
        return False
    columns = zip(_numbers(text), *(_numbers(r) for r in renderings))
    for (number, _), *ours in columns:
        if not min(n - h for n, h in ours) <= number <= max(n + h for n, h in ours):
            return False
    return True


def accepts(figure: Figure, part, value, text: str) -> bool:
    """Whether `text` is what `part` of the figure (None: the prose; 0-3: a table cell) prints.

    For the regenerated `value` moved by the figure's spread, and a measured (callable)
    reference moved by its own, in the directions that move the difference most.
    """
    ref = figure.reference_value() if figure.relation is not None else None
    moves = (-1.0, 0.0, 1.0)
    renderings = []
    for by in moves:
        moved = _moved(value, by, figure.spread)
        if part is None:
            renderings.append(figure.show(moved))
        else:
            moved_ref = _moved(ref, -by, figure.spread) if callable(figure.reference) else ref
            renderings.append(figure.cells(moved, moved_ref)[part])
    return printed_within(text, renderings)
