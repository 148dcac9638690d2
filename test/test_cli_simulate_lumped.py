"""`phobos-elevator simulate` and `sweep` with `--set tether_model=lumped`.

Every built-in scenario (shortened; in full in `make bench`), the lumped tether's outputs beside
the rigid ones and their consistency, and its refusals of bad values.
"""

import csv
import json
import math
import os
import subprocess
import sys

import numpy as np
from phobos_elevator_ros import cli
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.errors import ConfigurationError
from phobos_elevator_ros.core.lumped.simulation import NODE_COLUMNS
from phobos_elevator_ros.core.rigid.simulation import COLUMNS
import pytest

TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']


def test_simulate_lumped_writes_the_rigid_columns_the_nodes_and_the_tether_figures(tmp_path):
    out = tmp_path / 'run'
    done = subprocess.run(
        [*TOOL, 'simulate', 'hovering-ascent', '--set', 'tether_model=lumped',
         '--set', 'reel_target_m=60000', '--set', 'tether_max_element_m=20000',
         '--set', 'theta2_out_of_plane_rad=0.05', '--out', str(out)],
        capture_output=True, text=True, timeout=300, env={**os.environ, 'MPLBACKEND': 'Agg'})
    assert done.returncode == 0, done.stderr
    summary = json.loads((out / 'summary.json').read_text())
    lumped = summary['lumped']
    table = np.genfromtxt(out / 'timeseries.csv', delimiter=',', names=True)
    assert table.dtype.names == COLUMNS
    nodes = np.genfromtxt(out / 'tether_nodes.csv', delimiter=',', names=True)
    assert nodes.dtype.names == NODE_COLUMNS
    last = nodes[nodes['t_s'] == table['t_s'][-1]]
    assert len(last) == lumped['nodes_final'] > 3            # split on the way out
    assert last['arc_m'][-1] == pytest.approx(10e3 + 60e3)
    # the series' top tensions are those of the node table's top elements
    assert table['tension1_N'][-1] == pytest.approx(last['tension_above_N'][0])
    assert lumped['largest_element_tension']['tension_N'] >= nodes['tension_above_N'].max()
    assert lumped['largest_out_of_plane_rad']['segment2'] >= 0.05 - 1e-12   # its start
    assert lumped['slack_intervals'][0]['segment'] == 2
    for name in ('tether_shape.png', 'tether_tension.png'):
        assert (out / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def shortened(name: str) -> dict:
    """--set values that cut a built-in scenario to a CI-sized run.

    A feedback law stops after 2 h (time_limit), a prescribed law reels 10 km (a release at its
    end, and 2 h of the probe's flight); the full runs are in `make bench`, row 7.
    """
    s = scenario.load(name)
    if s.reel_law != 'three_phase':
        return {'max_duration_s': 7200.0}
    target = s.reel_start_m + math.copysign(10e3, s.reel_target_m - s.reel_start_m)
    values = {'reel_target_m': target}
    if s.release_length_m > 0.0:
        values.update(release_length_m=target, probe_max_time_s=7200.0)
    return values


def check_lumped_outputs(out, s):
    """summary.json's lumped block and tether_nodes.csv agree with each other.

    With timeseries.csv and with the scenario.
    """
    summary = json.loads((out / 'summary.json').read_text())
    lumped = summary['lumped']
    series = np.genfromtxt(out / 'timeseries.csv', delimiter=',', names=True)
    nodes = np.genfromtxt(out / 'tether_nodes.csv', delimiter=',', names=True)
    assert nodes.dtype.names == NODE_COLUMNS
    assert lumped['tether'] == {'linear_density_kg_per_m': s.tether_linear_density_kg_per_m,
                                'axial_stiffness_N': s.tether_axial_stiffness_N,
                                'damping_ratio': s.tether_damping_ratio,
                                'max_element_m': s.tether_max_element_m}
    assert np.array_equal(np.unique(nodes['t_s']), series['t_s'])
    for row in series:
        at = nodes[nodes['t_s'] == row['t_s']]
        i1 = int(np.argmin(np.abs(at['arc_m'] - row['l1_m'])))
        # m1 and m2 at their unstretched arcs, the series' tensions on the top elements
        assert at['arc_m'][i1] == pytest.approx(row['l1_m'], rel=1e-9)
        assert at['arc_m'][-1] == pytest.approx(row['l1_m'] + row['l2_m'], rel=1e-9)
        assert at['tension_above_N'][0] == pytest.approx(row['tension1_N'], rel=1e-9, abs=1e-12)
        assert at['tension_above_N'][i1 + 1] == pytest.approx(row['tension2_N'], rel=1e-9,
                                                              abs=1e-12)
        assert math.atan2(-at['dy_m'][i1], -at['dx_m'][i1]) == pytest.approx(row['theta1_rad'])
    last = nodes[nodes['t_s'] == series['t_s'][-1]]
    assert len(last) == lumped['nodes_final']
    # the tether on the nodes: all of it but the half of the first element the anchor holds
    assert lumped['tether_mass_kg'] == pytest.approx(
        s.tether_linear_density_kg_per_m * (last['arc_m'][-1] - 0.5 * last['arc_m'][0]),
        rel=1e-9)
    largest = lumped['largest_element_tension']
    assert largest['tension_N'] >= nodes['tension_above_N'].max()
    assert largest['tension_N'] >= max(summary['tension1_N']['max'],
                                       summary['tension2_N']['max'])
    assert 0.0 <= largest['arc_from_anchor_m'] <= nodes['arc_m'].max()
    assert 0.0 <= lumped['smallest_element_tension_N'] <= nodes['tension_above_N'].min()
    for interval in lumped['slack_intervals']:
        assert interval['segment'] in (1, 2)
        assert 0.0 <= interval['start_s'] < interval['end_s'] <= summary['t_end_s']
    assert summary['slack_events'] == len(lumped['slack_intervals'])
    # started in the orbit plane, the chain stays in it exactly
    assert lumped['largest_out_of_plane_rad'] == {'segment1': 0.0, 'segment2': 0.0}
    assert not nodes['dz_m'].any()
    return summary


@pytest.mark.parametrize('name', scenario.builtin_names())
def test_every_built_in_scenario_simulates_with_the_lumped_tether(name, tmp_path, capsys):
    out = tmp_path / 'run'
    values = {'tether_model': 'lumped', **shortened(name)}
    args = [item for k, v in values.items() for item in ('--set', f'{k}={v!r}')]
    assert cli.main(['simulate', name, *args, '--out', str(out)]) == 0
    assert 'outputs in' in capsys.readouterr().out
    s = scenario.load(name, values)
    summary = check_lumped_outputs(out, s)
    reason = summary['termination']['reason']
    if s.reel_law != 'three_phase':
        assert reason == 'time_limit'
        assert summary['reel_control']['control_periods'] == round(7200.0 * s.control_rate_hz)
    else:
        assert reason == ('released' if s.release_length_m else 'completed')
        assert (summary['probe'] is not None) == (s.release_length_m > 0.0)
    assert scenario.load(name).tether_model == 'rigid'


@pytest.mark.parametrize('name, value', [
    ('tether_model', 'elastic'), ('tether_axial_stiffness_N', 0.0),
    ('tether_linear_density_kg_per_m', -1e-6), ('tether_damping_ratio', -0.1),
    ('tether_max_element_m', 0.5), ('theta1_out_of_plane_rad', 2.0),
    ('theta2_out_of_plane_rad', 'up'), ('tether_breaking_load_N', 0.0)])
def test_bad_lumped_values_are_refused_naming_the_parameter(name, value):
    with pytest.raises(ConfigurationError) as info:
        scenario.load('hovering-ascent', {name: value})
    assert str(info.value).startswith(f'{name} = ')
    assert '\n' not in str(info.value)


def test_sweep_varies_a_lumped_tether_parameter(tmp_path):
    out = tmp_path / 'sweep'
    done = subprocess.run(
        [*TOOL, 'sweep', 'hovering-ascent', '--vary', 'tether_axial_stiffness_N=500:2000:2',
         '--set', 'tether_model=lumped', '--set', 'reel_target_m=20000', '--workers', '1',
         '--out', str(out)],
        capture_output=True, text=True, timeout=300, env={**os.environ, 'MPLBACKEND': 'Agg'})
    assert done.returncode == 0, done.stderr
    with (out / 'sweep.csv').open(newline='') as handle:
        rows = list(csv.DictReader(handle))
    assert [float(r['tether_axial_stiffness_N']) for r in rows] == [500.0, 2000.0]
    assert all(r['error'] == '' and r['termination_reason'] == 'completed' for r in rows)
    # a stiffer tether snaps harder out of the starting slack
    assert float(rows[1]['tension2_N_max']) > float(rows[0]['tension2_N_max'])


def test_sweep_runs_a_feedback_law_on_the_lumped_tether(tmp_path, capsys):
    out = tmp_path / 'sweep'
    assert cli.main(['sweep', 'hovering-retrieval-controlled', '--vary', 'damping_gain=0:2:2',
                     '--set', 'tether_model=lumped', '--set', 'max_duration_s=7200',
                     '--workers', '1', '--out', str(out)]) == 0
    capsys.readouterr()
    with (out / 'sweep.csv').open(newline='') as handle:
        rows = list(csv.DictReader(handle))
    assert [float(r['damping_gain']) for r in rows] == [0.0, 2.0]
    assert all(r['error'] == '' and r['termination_reason'] == 'time_limit' for r in rows)
    assert all(float(r['max_abs_swing_rad']) > 0.1 - 1e-9 for r in rows)   # the 0.1 rad start
    # the feedback changed what the reel did, and the tensions with it
    assert rows[0]['tension2_N_max'] != rows[1]['tension2_N_max']
