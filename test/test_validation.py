"""docs/validation.md: every figure holds at the tolerance the document states.

And the committed document is the generator's output (`make validation`) on this machine and on
a generic CPU: the same text, each figure within its spread across machines
(`validation.figures.accepts`), but for the machine figures (wall times) and the long runs,
which only the generator measures.

The runs behind the figures are computed once per session (validation.runs
caches them), so the document test costs nothing beyond the figures' own.
"""

import os
from pathlib import Path
import subprocess
import sys

from package_helpers import run_without_rclpy
import pytest
from validation import document
from validation.checks import FIGURES
from validation.figures import accepts, CHECKED, Figure, printed_within, sci

ROOT = Path(__file__).resolve().parents[1]
DOCUMENT = ROOT / 'docs' / 'validation.md'
CHECKED_KEYS = [key for key, figure in FIGURES.items() if figure.kind == CHECKED]
VALUES = document.Values(measured=(CHECKED,))      # shared by every test of the session
# NumPy 2's x86 dispatch groups above its X86_V2 baseline (unknown names are ignored)
NUMPY_DISPATCHED = 'X86_V3 X86_V4 AVX512_ICL AVX512_SPR'


@pytest.mark.parametrize('key', CHECKED_KEYS)
def test_figure_holds_at_its_stated_tolerance(key):
    figure = FIGURES[key]
    value = VALUES.value(key)
    assert figure.holds(value), f'{key} ({figure.label}): ' + ' | '.join(figure.cells(value))


def test_the_document_states_every_figure_defined():
    used = document.Values(measured=())
    document.render(used)
    assert used.used == set(FIGURES)


def test_committed_document_is_the_generators_output():
    found = document.differences(VALUES, DOCUMENT.read_text())
    assert not found, ('docs/validation.md differs from its regeneration; run `make validation`:'
                       '\n' + '\n'.join(found)[:6000])


def test_a_figure_is_accepted_within_its_spread_and_refused_past_it():
    figure = Figure('x', 'x', lambda: 0.0, sci(2), 'rad', reference=0.01, relation='abs',
                    tolerance=1e-3, spread=1e-4)
    value = 0.0123449                          # prints 1.2e-2; difference +2.3e-3
    assert accepts(figure, 0, value, '1.2e\N{MINUS SIGN}2 rad')
    assert not accepts(figure, 0, value, '1.3e\N{MINUS SIGN}2 rad')
    assert not accepts(figure, 0, value, '1.2e\N{MINUS SIGN}2 m')     # the text must be equal
    # a value at a rounding boundary may print either way within its spread
    boundary = Figure('y', 'y', lambda: 0.0, sci(2), spread=1e-4)
    assert accepts(boundary, None, 0.012500001, '1.2e\N{MINUS SIGN}2')
    assert accepts(boundary, None, 0.012500001, '1.3e\N{MINUS SIGN}2')
    assert not accepts(boundary, None, 0.012500001, '1.4e\N{MINUS SIGN}2')
    assert printed_within('T = 1,234.5 N', ['T = 1,234.4 N', 'T = 1,234.6 N'])
    assert not printed_within('T = 1,234.8 N', ['T = 1,234.4 N', 'T = 1,234.6 N'])


def test_a_noise_figure_prints_its_bound_not_its_noise():
    figure = Figure('z', 'z', lambda: 0.0, sci(1), 'rad', reference=0.0, relation='abs',
                    tolerance=5e-7, noise=True)
    assert figure.show(2e-7) == figure.show(9e-8) == 'below 5e\N{MINUS SIGN}7 rad'
    assert figure.cells(2e-7)[2] == '\N{EM DASH}'
    assert figure.show(6e-7) == '6e\N{MINUS SIGN}7 rad' and not figure.holds(6e-7)


@pytest.mark.xdist_group('generic_cpu')
@pytest.mark.skipif(os.environ.get('PHOBOS_GENERIC_CPU') != '1',
                    reason='a second regeneration of every figure (4 minutes): run by `make '
                           'validation`, or here with PHOBOS_GENERIC_CPU=1')
def test_the_document_holds_on_a_generic_cpu(tmp_path):
    """Numba compiling for no CPU in particular (no FMA, no wide vectors), from an empty cache.

    And NumPy on its baseline kernels (its AVX2 and AVX-512 ones turned off). Regenerates the
    checked figures in a process of its own and requires the committed text.
    """
    env = {**os.environ, 'NUMBA_CPU_NAME': 'generic', 'NUMBA_CACHE_DIR': str(tmp_path / 'nb'),
           'NPY_DISABLE_CPU_FEATURES': NUMPY_DISPATCHED, 'MPLBACKEND': 'Agg'}
    done = subprocess.run([sys.executable, '-m', 'validation', '--check',
                           str(DOCUMENT)], cwd=ROOT, env=env, capture_output=True, text=True,
                          timeout=1800)
    assert done.returncode == 0, done.stdout[-6000:] + done.stderr[-3000:]
    assert ' 0 differences' in done.stdout


def test_the_validation_package_runs_without_rclpy():
    code = ('from validation import document, measures\n'
            'assert measures.l1_balance() < 1e-12\n'
            'print(sorted(m for m in sys.modules if m.startswith("rclpy") and sys.modules[m]))\n')
    out = run_without_rclpy(code, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == '[]'
