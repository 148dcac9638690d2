"""`phobos-elevator simulate` and `scenarios` as a user runs them: real processes."""

import json
import os
from pathlib import Path
import subprocess
import sys

import numpy as np
import pytest

TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']


def run_tool(*args, cwd=None):
    return subprocess.run([*TOOL, *args], capture_output=True, text=True, timeout=300, cwd=cwd,
                          env={**os.environ, 'MPLBACKEND': 'Agg'})


def test_simulate_writes_summary_series_and_figures(tmp_path):
    out = tmp_path / 'run'
    done = run_tool('simulate', 'classical-ascent', '--set', 'reel_target_m=5000.0',
                    '--set', 'telemetry_rate_hz=0.1', '--set', 'control_rate_hz=0.1',
                    '--out', str(out))
    assert done.returncode == 0, done.stderr
    assert 'completed' in done.stdout
    summary = json.loads((out / 'summary.json').read_text())
    for key in ('scenario', 'configuration', 't_end_s', 'theta1_rad', 'theta2_rad',
                'tension1_N', 'tension2_N', 'l1_m', 'l2_m', 'slack_events',
                'l1_point_above_anchor_m', 'adiabatic', 'probe', 'termination', 'solver'):
        assert key in summary
    assert summary['l1_m'] == {'initial': 10.0, 'final': 5000.0}
    assert summary['termination']['reason'] == 'completed'
    assert summary['solver']['rhs_evals'] > 0
    table = np.genfromtxt(out / 'timeseries.csv', delimiter=',', names=True)
    assert table['t_s'][-1] == pytest.approx(summary['t_end_s'])
    assert table['l1_m'][-1] == pytest.approx(5000.0)
    assert np.all(np.diff(table['t_s']) > 0)
    assert table['tension1_N'].max() <= summary['tension1_N']['max'] + 1e-12
    for name in ('angles.png', 'tensions.png', 'lengths.png'):
        assert (out / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert not (tmp_path / 'run.partial').exists()
    again = run_tool('simulate', 'classical-ascent', '--out', str(out))
    assert again.returncode == 2
    assert 'exists and is not empty' in again.stderr


def test_probe_release_reports_the_outcome(tmp_path):
    out = tmp_path / 'probe'
    done = run_tool('simulate', 'probe-release', '--set', 'reel_target_m=1.45e6',
                    '--set', 'release_length_m=1.45e6',
                    '--set', 'telemetry_rate_hz=0.0002777777777777778',
                    '--set', 'control_rate_hz=0.0002777777777777778',
                    '--out', str(out))
    assert done.returncode == 0, done.stderr
    probe = json.loads((out / 'summary.json').read_text())['probe']
    assert probe['outcome'] == 'mars_impact'          # above the 1441.9 km threshold
    assert 1400.0 < probe['shortest_release_to_surface_km'] < 1450.0
    assert (out / 'probe_family.png').is_file()
    flight = np.genfromtxt(out / 'probe_trajectory.csv', delimiter=',', names=True)
    assert flight['t_s'][0] == 0.0
    assert flight['t_s'][-1] == pytest.approx(probe['time_of_flight_s'], rel=1e-9)
    # the flight ends on the surface: Mars-centred radius = the equatorial radius
    assert np.hypot(flight['x_mars_inertial_m'][-1], flight['y_mars_inertial_m'][-1]) == \
        pytest.approx(3396.2e3, rel=1e-6)


@pytest.mark.parametrize('args, parameter', [
    (('--set', 'm1_kg=-1'), 'm1_kg'),
    (('--set', 'reel_speed_mps=0'), 'reel_speed_mps'),
    (('--set', 'theta1_rad=.nan'), 'theta1_rad'),
    (('--set', 'colour=red'), 'colour'),
    (('--set', 'ramp_time_s=1e9'), 'ramp_time_s'),
])
def test_bad_input_is_one_line_and_exit_2_with_nothing_written(tmp_path, args, parameter):
    out = tmp_path / 'never'
    done = run_tool('simulate', 'classical-ascent', *args, '--out', str(out))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and parameter in lines[0]
    assert 'Traceback' not in done.stderr
    assert not out.exists() and not Path(str(out) + '.partial').exists()


def test_scenarios_lists_the_builtins():
    done = run_tool('scenarios')
    assert done.returncode == 0
    names = [line.split()[0] for line in done.stdout.splitlines()]
    assert names == ['classical-ascent', 'classical-ascent-shaped', 'classical-descent',
                     'hovering-ascent', 'hovering-ascent-taut', 'hovering-descent',
                     'hovering-retrieval-controlled', 'probe-landing', 'probe-release']
