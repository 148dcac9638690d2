"""A figure of the validation document: what is measured, against what, to which tolerance.

A `Figure` measures a value from the runs and may carry a reference (the paper's figure, an
analytic value, another model's run or a target) with a relation that must hold:
    abs      |value - reference| <= tolerance
    rel      |value / reference - 1| <= tolerance
    max      value <= reference         (a bound or target: reference is the largest allowed)
    min      value >= reference
    equal    value == reference          (outcomes, counts)
A figure without a reference is a measured value stated to the digits printed; the document
test regenerates it and requires the same digits. `kind` says whether the tests assert it
(CHECKED), or it is a machine figure (MACHINE: wall times) or a long run (LONG, minutes) that
only `make validation` measures: those two are neither asserted nor compared.
"""

from dataclasses import dataclass
import math
from typing import Callable

CHECKED, MACHINE, LONG = 'checked', 'machine', 'long'
RELATIONS = ('abs', 'rel', 'max', 'min', 'equal')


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

    def __post_init__(self):
        if (self.relation is None) != (self.reference is None):
            raise ValueError(f'{self.key}: a reference needs a relation and vice versa')
        if self.relation is not None and self.relation not in RELATIONS:
            raise ValueError(f'{self.key}: relation {self.relation!r} not in {RELATIONS}')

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
        return self.fmt(value) + (f' {self.unit}' if self.unit else '')

    def cells(self, value) -> tuple[str, str, str, str]:
        """(measured, reference, difference, tolerance) as the tables print them."""
        measured = self.show(value)
        if self.relation is None:
            return measured, '\N{EM DASH}', '\N{EM DASH}', 'as printed'
        ref = self.reference_value()
        reference = self.show(ref) + (f' ({self.source})' if self.source else '')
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
