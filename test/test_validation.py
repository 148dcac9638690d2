"""docs/validation.md: every figure holds at the tolerance the document states.

And the committed document is the generator's output (`make validation`), but for the machine
figures (wall times) and the long runs, which only the generator measures.

The runs behind the figures are computed once per session (phobos_elevator_ros.validation.runs
caches them), so the document test costs nothing beyond the figures' own.
"""

import difflib
from pathlib import Path

from package_helpers import run_without_rclpy
from phobos_elevator_ros.validation import document
from phobos_elevator_ros.validation.checks import FIGURES
from phobos_elevator_ros.validation.figures import CHECKED
import pytest

DOCUMENT = Path(__file__).resolve().parents[1] / 'docs' / 'validation.md'
CHECKED_KEYS = [key for key, figure in FIGURES.items() if figure.kind == CHECKED]
VALUES = document.Values(measured=(CHECKED,))      # shared by every test of the session


@pytest.mark.parametrize('key', CHECKED_KEYS)
def test_figure_holds_at_its_stated_tolerance(key):
    figure = FIGURES[key]
    value = VALUES.value(key)
    assert figure.holds(value), f'{key} ({figure.label}): ' + ' | '.join(figure.cells(value))


def test_the_document_states_every_figure_defined():
    used = document.Values(measured=())
    document.render(used)
    assert used.used == set(FIGURES)


def _mismatches(rendered: str, committed: str) -> str:
    """Where the committed text departs from the rendering (masks match anything)."""
    shown = rendered.replace(document.MASK, '<machine figure or long run>')
    ours, theirs = rendered.splitlines(), committed.splitlines()
    if len(ours) != len(theirs):
        return '\n'.join(difflib.unified_diff(theirs, shown.splitlines(), 'committed',
                                              'regenerated', lineterm='', n=1))
    return '\n'.join(f'line {k + 1}:\n  committed:   {b}\n  regenerated: {s}'
                     for k, (a, b, s) in enumerate(zip(ours, theirs, shown.splitlines()))
                     if not document.pattern(a).fullmatch(b))


def test_committed_document_is_the_generators_output():
    rendered = document.render(VALUES)
    committed = DOCUMENT.read_text()
    if not document.pattern(rendered).fullmatch(committed):
        pytest.fail('docs/validation.md differs from its regeneration; run `make validation`:\n'
                    + _mismatches(rendered, committed)[:6000])


def test_the_validation_package_runs_without_rclpy():
    code = ('from phobos_elevator_ros.validation import document, measures\n'
            'assert measures.l1_balance() < 1e-12\n'
            'print(sorted(m for m in sys.modules if m.startswith("rclpy") and sys.modules[m]))\n')
    out = run_without_rclpy(code, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == '[]'
