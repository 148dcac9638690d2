"""The figures and examples of the README and docs/ against the commands that make them.

Issue 19, section 5 (the pages of docs/ since issue 20): the table's sim times
(docs/performance.md) are `simulate`'s t_end_s, every sweep example's combinations are runs the
scenario accepts (the release sweep gave 53 error rows past the 1.5e6 m reel travel), and every
`plot` example names its --out.
"""

from pathlib import Path
import re
import shlex

from phobos_elevator_ros import parameter_sweep
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.errors import ConfigurationError
from phobos_elevator_ros.core.run import simulate
import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = '\n'.join(path.read_text() for path in
                   [ROOT / 'README.md', *sorted((ROOT / 'docs').glob('*.md'))])


def sim_time_rows() -> dict:
    """{scenario: sim time (s)} from the table of defaults (docs/performance.md)."""
    rows = re.findall(r'^\| ([a-z-]+) \| 1/\d+ Hz \| ([\d,]+) s[^|]*\|$', PAGES, re.M)
    return {name: float(time.replace(',', '')) for name, time in rows}


def test_the_sim_times_of_the_table_are_those_simulate_writes():
    rows = sim_time_rows()
    assert set(rows) == set(scenario.builtin_names())
    for name, t_end in rows.items():
        t_end_s = simulate(scenario.load(name)).summary['t_end_s']
        assert t_end_s == pytest.approx(t_end, abs=0.5), name


def test_every_sweep_example_runs_only_accepted_combinations():
    joined = PAGES.replace('\\\n', ' ')          # shell line continuations
    examples = [shlex.split(line) for line in
                re.findall(r'^\.venv/bin/phobos-elevator sweep .*', joined, re.M)]
    assert len(examples) >= 3
    for words in examples:
        name = words[2]
        varied = [parameter_sweep.parse_vary(words[i + 1]) for i, w in enumerate(words)
                  if w == '--vary']
        fixed = dict(scenario.parse_override(words[i + 1]) for i, w in enumerate(words)
                     if w == '--set')
        refused = []
        for combo in parameter_sweep.combinations(varied):
            try:
                scenario.load(name, {**fixed, **combo})
            except ConfigurationError as error:
                refused.append(str(error))
        assert refused == [], (words, len(refused), refused[:1])


def test_every_plot_example_names_its_out_folder():
    uses = re.findall(r'phobos-elevator plot [^`\n]*', PAGES)
    assert uses and all('--out' in use for use in uses), uses
