"""Bounded inputs and outputs (issue 10, item 6).

Each limit provoked for real, in a process whose address space is capped (RLIMIT_AS) so that a
regression fails instead of swapping. Each refusal is one line, exit status 2, and nothing written.
"""

import csv
import os
from pathlib import Path
import resource
import subprocess
import sys
import time

import numpy as np
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.outputs import estimate
import pytest

TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']
ADDRESS_SPACE = 2 * 1024 ** 3


def _cap_memory():
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def refused(cwd: Path, *args) -> str:
    """Run the tool capped at 2 GiB; assert one line, exit 2, nothing new in `cwd`."""
    before = sorted(p.name for p in cwd.iterdir())
    done = subprocess.run([*TOOL, *args], capture_output=True, text=True, timeout=120, cwd=cwd,
                          env={**os.environ, 'MPLBACKEND': 'Agg'}, preexec_fn=_cap_memory)
    assert 'Traceback' not in done.stderr, done.stderr[-3000:]
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr[-3000:]
    assert done.returncode == 2, (done.returncode, done.stderr[-3000:])
    assert done.stdout == ''
    assert sorted(p.name for p in cwd.iterdir()) == before       # no runs/, no --out
    return lines[0]


def scenario_file(folder: Path, name: str, text_chars: int) -> Path:
    path = folder / name
    path.write_text('/**:\n  ros__parameters:\n    configuration: classical\n'
                    f'    scenario: {"x" * text_chars}\n')
    return path


def test_a_scenario_file_over_1_mib_is_refused_before_it_is_read(tmp_path):
    big = scenario_file(tmp_path, 'big.yaml', 50 * 1024 * 1024)    # the 50 MB string
    size = big.stat().st_size
    expected = (f"phobos-elevator: error: scenario file = '{big}': is {size} bytes; allowed at "
                'most 1048576 (1 MiB)')
    assert refused(tmp_path, 'simulate', str(big)) == expected
    assert refused(tmp_path, 'sweep', str(big), '--vary', 'm1_kg=5:50:2') == expected
    assert refused(tmp_path, 'launch', str(big), '--bag', 'bag') == expected


def test_a_text_parameter_over_256_characters_is_refused(tmp_path):
    long_name = scenario_file(tmp_path, 'long.yaml', 300)
    expected = (f"phobos-elevator: error: scenario = '{'x' * 239}...: a text of 300 "
                'characters; allowed at most 256')     # a long value is not repeated whole
    assert refused(tmp_path, 'simulate', str(long_name)) == expected
    assert refused(tmp_path, 'simulate', 'classical-ascent', '--set', 'scenario=' + 'x' * 300) \
        == expected
    assert refused(tmp_path, 'simulate', 'classical-ascent', '--set',
                   'probe_model=' + 'y' * 5000).endswith('a text of 5000 characters; allowed at '
                                                         'most 256')


def test_a_sweep_of_more_than_100000_runs_is_refused_before_any_list_is_built(tmp_path):
    assert refused(tmp_path, 'sweep', 'classical-ascent', '--vary', 'm1_kg=5:50:100000000') == (
        "phobos-elevator: error: --vary = 'm1_kg=5:50:100000000': count must be a whole number "
        'in [1, 100000] (a sweep runs at most that many combinations)')
    assert refused(tmp_path, 'sweep', 'classical-ascent', '--vary', 'm1_kg=5:50:100000',
                   '--vary', 'm2_kg=50:500:100000', '--vary', 'reel_speed_mps=0.1:1:100000') == (
        "phobos-elevator: error: --vary = 'm1_kg 100000 x m2_kg 100000 x reel_speed_mps 100000':"
        ' 1000000000000000 combinations; a sweep runs at most 100000')


def test_a_simulate_run_too_large_for_its_outputs_is_refused(tmp_path):
    # classical-ascent at 40 Hz: 8.0e6 samples, below the sample cap (1e7) but about 2.4 GB of
    # CSV and 6 GB of memory (the capped process could not even hold them)
    line = refused(tmp_path, 'simulate', 'classical-ascent', '--set', 'telemetry_rate_hz=40',
                   '--set', 'control_rate_hz=40')
    assert line.startswith('phobos-elevator: error: telemetry_rate_hz = 40.0: 8e+06 samples take '
                           'about 2.4 GB of files (timeseries.csv 2.4 GB) and 6.4 GB of memory, '
                           'above the limit of 2 GiB; lower telemetry_rate_hz or shorten the run')
    assert line.endswith('or pass --allow-large')


LUMPED = ('hovering-ascent', '--set', 'tether_model=lumped')


@pytest.mark.parametrize('command', ['simulate', 'launch'])
def test_a_lumped_run_is_refused_for_its_nodes_and_the_node_table(tmp_path, command):
    # issue 19: 1 m elements on 1000 km were allowed (1.8 GB, then MemoryError); 30 km elements
    # at 0.2 Hz too (the estimate left out tether_nodes.csv; 11.5 GB, then MemoryError)
    where = ['--bag', 'bag'] if command == 'launch' else ['--out', 'out']
    line = refused(tmp_path, command, *LUMPED, '--set', 'tether_max_element_m=1', '--set',
                   'l1_m=1e6', *where)
    assert line.startswith('phobos-elevator: error: telemetry_rate_hz, tether_max_element_m = '
                           '(0.0016666666666666668, 1.0): 5.01e+03 samples of up to 3999992 '
                           'nodes take about ')
    assert 'tether_nodes.csv 2.7e+03 GB) and 4e+03 GB of memory, above the limit of 2 GiB' in line
    line = refused(tmp_path, command, *LUMPED, '--set', 'tether_max_element_m=30000', '--set',
                   'telemetry_rate_hz=0.2', '--set', 'control_rate_hz=0.2', *where)
    assert line.startswith('phobos-elevator: error: telemetry_rate_hz, tether_max_element_m = '
                           '(0.2, 30000.0): 6e+05 samples of up to 104 nodes take about 8.5 GB '
                           'of files (timeseries.csv 0.18 GB, tether_nodes.csv 8.3 GB) and 13 GB '
                           'of memory')
    assert line.endswith('raise tether_max_element_m, or pass --allow-large')


def test_a_long_probe_flight_is_refused_for_its_memory(tmp_path):
    line = refused(tmp_path, 'simulate', 'probe-release', '--set', 'probe_max_time_s=1e9')
    assert line.startswith('phobos-elevator: error: probe_max_time_s = 1000000000.0: ')
    assert line.endswith('lower probe_max_time_s, or pass --allow-large')


def capped_sweep(cwd: Path, *args) -> list[dict]:
    """Run a sweep capped at 2 GiB; assert exit 0 and no traceback; return sweep.csv's rows."""
    done = subprocess.run([*TOOL, 'sweep', *args, '--out', 'out'], capture_output=True,
                          text=True, timeout=120, cwd=cwd, env={**os.environ, 'MPLBACKEND': 'Agg'},
                          preexec_fn=_cap_memory)
    assert done.returncode == 0 and 'Traceback' not in done.stderr, done.stderr[-3000:]
    with (cwd / 'out' / 'sweep.csv').open(newline='') as handle:
        return list(csv.DictReader(handle))


def test_a_sweep_refuses_a_run_above_its_share_of_the_limit(tmp_path):
    # issue 19: the sweep ran a case simulate refuses (3.2 GB estimated), at 1.9 GB per worker
    rows = capped_sweep(tmp_path, 'classical-ascent', '--vary', 'telemetry_rate_hz=20:20:1')
    assert rows[0]['error'] == (
        'telemetry_rate_hz = 20.0: 4e+06 samples take about 3.2 GB of memory, above the limit of '
        '2 GiB per run (2 GiB over 1 worker at once); lower telemetry_rate_hz or shorten the run, '
        'or pass --allow-large')
    # 1.3 GB fits the limit alone, not twice at once: workers x per-run
    (tmp_path / 'two').mkdir()
    rows = capped_sweep(tmp_path / 'two', 'classical-ascent', '--vary',
                        'telemetry_rate_hz=8:8:2', '--workers', '2')
    assert [r['error'].split(';')[0] for r in rows] == [
        'telemetry_rate_hz = 8.0: 1.6e+06 samples take about 1.3 GB of memory, above the limit of '
        '1 GiB per run (2 GiB over 2 workers at once)'] * 2


def test_a_memory_error_is_one_line_and_leaves_nothing(tmp_path):
    # issue 19: --allow-large past what the process can hold: a MemoryError traceback and an
    # empty run.partial were left
    done = subprocess.run([*TOOL, 'simulate', *LUMPED, '--set', 'tether_max_element_m=1', '--set',
                           'l1_m=1e6', '--allow-large', '--out', 'run'], capture_output=True,
                          text=True, timeout=120, cwd=tmp_path,
                          env={**os.environ, 'MPLBACKEND': 'Agg'}, preexec_fn=_cap_memory)
    assert (done.returncode, done.stderr) == (1, 'phobos-elevator: error: out of memory '
                                                 '(MemoryError): the run stopped, nothing was '
                                                 'kept\n')
    assert list(tmp_path.iterdir()) == []


def test_the_size_estimate_bounds_a_real_run(tmp_path):
    overrides = {'telemetry_rate_hz': 0.1, 'control_rate_hz': 0.1}
    done = subprocess.run([*TOOL, 'simulate', 'classical-ascent', '--set', 'telemetry_rate_hz=0.1',
                           '--set', 'control_rate_hz=0.1', '--out', str(tmp_path / 'run')],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, 'MPLBACKEND': 'Agg'})
    assert done.returncode == 0, done.stderr
    est = estimate(scenario.load('classical-ascent', overrides))
    csv_file = tmp_path / 'run' / 'timeseries.csv'
    rows = csv_file.read_text().count('\n') - 1
    assert rows <= est.samples <= rows + 6
    assert 0.5 * est.files['timeseries.csv'] < csv_file.stat().st_size \
        <= est.files['timeseries.csv']


def test_the_size_estimate_bounds_a_lumped_run(tmp_path):
    overrides = {'tether_model': 'lumped', 'reel_target_m': 5e3, 'tether_max_element_m': 2e3}
    done = subprocess.run([*TOOL, 'simulate', 'hovering-ascent', '--out', str(tmp_path / 'run')]
                          + [f'--set={k}={v}' for k, v in overrides.items()],
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, 'MPLBACKEND': 'Agg'})
    assert done.returncode == 0, done.stderr
    est = estimate(scenario.load('hovering-ascent', overrides))
    nodes = np.genfromtxt(tmp_path / 'run' / 'tether_nodes.csv', delimiter=',', names=True)
    per_sample = np.unique(nodes['t_s'], return_counts=True)[1]
    assert per_sample.max() <= est.nodes <= 2 * per_sample.max()
    size = (tmp_path / 'run' / 'tether_nodes.csv').stat().st_size
    assert 0.1 * est.files['tether_nodes.csv'] < size <= est.files['tether_nodes.csv']


@pytest.mark.parametrize('count', ['1e8', '0', '-3', '9' * 5000])
def test_a_malformed_count_is_refused(tmp_path, count):
    line = refused(tmp_path, 'sweep', 'classical-ascent', '--vary', f'm1_kg=5:50:{count}')
    assert line.startswith("phobos-elevator: error: --vary = 'm1_kg=5:50:")
    assert 'count must be a whole number' in line


@pytest.mark.parametrize('workers', ['100000', '0'])
def test_a_number_of_workers_out_of_range_is_refused(tmp_path, workers):
    assert refused(tmp_path, 'sweep', 'classical-ascent', '--vary', 'm1_kg=5:50:100000',
                   '--workers', workers) == (
        f"phobos-elevator: error: --workers: '{workers}' is not a whole number in [1, 256]")


def _laughs() -> str:
    """Return a billion laughs: 9 levels of 9 aliases, 9**9 strings expanded (issue 19, 4)."""
    lines = ['laughs:', '  a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]']
    lines += [f'  a{i}: &a{i} [' + ', '.join([f'*a{i - 1}'] * 9) + ']' for i in range(1, 9)]
    return '\n'.join(lines + ['/**:', '  ros__parameters:', '    scenario: *a8']) + '\n'


@pytest.mark.parametrize('text, reason', [
    (_laughs(), 'refused: YAML line 3 has an alias (*a0); ROS 2 parameter files have none'),
    ('/**:\n  ros__parameters:\n    scenario: ' + '[' * 250_000 + ']' * 250_000 + '\n',
     'refused: YAML line 3 has collections nested more than 32 deep'),
    ('/**:\n  ros__parameters:\n    m1_kg: 1' + '0' * 5000 + '\n',
     'refused: YAML line 3 has an integer of more than 4300 digits'),
], ids=['billion-laughs', 'nested-250000-deep', 'integer-of-5001-digits'])
def test_a_scenario_file_that_expands_or_nests_without_bound_is_refused(tmp_path, text, reason):
    path = tmp_path / 'bomb.yaml'
    path.write_text(text)
    assert path.stat().st_size < 1024 * 1024           # below the file size limit
    started = time.monotonic()
    assert refused(tmp_path, 'simulate', str(path)) == (
        f"phobos-elevator: error: scenario file = '{path}': {reason}")
    assert time.monotonic() - started < 60               # before: 50 s and 3 GB, or a traceback
