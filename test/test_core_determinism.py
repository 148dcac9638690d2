"""The same scenario run twice gives the same numbers, to the bit.

Nothing in the core is random: there is no seed to record in summary.json, and a run is a
function of its scenario file alone (DOP853 with fixed tolerances, Brent's method for the
events, no threads). `test_core_draws_no_random_numbers` checks that claim on the source;
the other tests check its consequence, across two separate processes (different hash seeds,
different working directories) and within one.
"""

import json
import os
from pathlib import Path
import re
import subprocess
import sys
import time

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.run import simulate

TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']
CORE = Path(__file__).resolve().parents[1] / 'phobos_elevator_ros' / 'core'
SHORT = ['classical-ascent', '--set', 'reel_target_m=5000.0']
WALL = re.compile(r'"wall_s": [^,\n}]+')


def test_two_processes_write_identical_outputs(tmp_path):
    runs = []
    start = time.monotonic()
    for name, hash_seed in (('a', '1'), ('b', '12345')):
        cwd = tmp_path / f'cwd-{name}'
        cwd.mkdir()
        out = tmp_path / name
        env = {**os.environ, 'MPLBACKEND': 'Agg', 'PYTHONHASHSEED': hash_seed}
        runs.append((out, subprocess.Popen([*TOOL, 'simulate', *SHORT, '--out', str(out)],
                                           cwd=cwd, env=env, stdout=subprocess.PIPE,
                                           stderr=subprocess.PIPE, text=True)))
    for out, process in runs:                  # both run at once: half the wall time
        stdout, stderr = process.communicate(timeout=300)
        assert process.returncode == 0, stderr
        assert f'outputs in {out}' in stdout
    elapsed = time.monotonic() - start
    (a, _), (b, _) = runs
    text_a, text_b = ((d / 'summary.json').read_text() for d in (a, b))
    # bit-identical but for the wall time: as text, and as numbers (JSON floats round-trip)
    assert WALL.sub('"wall_s": X', text_a) == WALL.sub('"wall_s": X', text_b)
    sa, sb = json.loads(text_a), json.loads(text_b)
    for s in (sa, sb):             # the integration's own time: within the processes' lives
        assert 0.0 < s['solver'].pop('wall_s') < elapsed
    assert sa == sb
    assert sa['termination']['reason'] == 'completed' and sa['l1_m']['final'] == 5000.0
    assert 'seed' not in text_a                # nothing random: nothing to record
    csv_a, csv_b = ((d / 'timeseries.csv').read_bytes() for d in (a, b))
    assert csv_a == csv_b
    assert csv_a.count(b'\n') > 10


def test_two_runs_in_one_process_are_identical():
    sc = scenario.load('classical-descent', {'reel_start_m': 6000.0, 'reel_target_m': 1000.0,
                                             'telemetry_rate_hz': 0.01,
                                             'control_rate_hz': 0.01})
    first, second = simulate(sc), simulate(sc)
    for name in first.series:
        assert first.series[name].tobytes() == second.series[name].tobytes(), name
    first.summary['solver'].pop('wall_s')
    second.summary['solver'].pop('wall_s')
    assert first.summary == second.summary
    assert [(e.kind, e.t) for e in first.log.events] == \
        [(e.kind, e.t) for e in second.log.events]
    assert np.array_equal(np.array(first.log.y), np.array(second.log.y))


RANDOM_USE = re.compile(r'^\s*(import random\b|from random\b)|numpy\.random|np\.random|'
                        r'default_rng|\bsecrets\b|os\.urandom|\buuid\b|SeedSequence',
                        re.MULTILINE)


def test_core_draws_no_random_numbers():
    """The claim above: no module of the core imports or calls a random generator."""
    sources = sorted(CORE.rglob('*.py'))
    assert len(sources) > 5
    found = {str(p.relative_to(CORE)): RANDOM_USE.findall(p.read_text()) for p in sources}
    assert {k: v for k, v in found.items() if v} == {}
