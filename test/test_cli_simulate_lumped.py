"""`phobos-elevator simulate --set tether_model=lumped`: the lumped tether's parameters, its
outputs beside the rigid ones, and its refusals of bad values."""

import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.errors import ConfigurationError
from phobos_elevator_ros.core.lumped_simulation import NODE_COLUMNS
from phobos_elevator_ros.core.simulation import COLUMNS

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


# the feedback laws (issue 13's scenarios) measure the rigid model's two angles: rigid only
PRESCRIBED = [n for n in scenario.builtin_names() if scenario.load(n).reel_law == 'three_phase']


@pytest.mark.parametrize('name', PRESCRIBED)
def test_every_built_in_scenario_takes_the_lumped_tether(name):
    s = scenario.load(name, {'tether_model': 'lumped'})
    assert s.tether_model == 'lumped' and s.tether_axial_stiffness_N > 0.0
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


def test_launch_refuses_the_lumped_tether_in_one_line(tmp_path):
    done = subprocess.run(
        [*TOOL, 'launch', 'classical-ascent', '--set', 'tether_model=lumped',
         '--bag', str(tmp_path / 'bag')], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines()[-1].endswith(
        "tether_model = 'lumped': the ROS graph (launch, the nodes) runs the rigid model only; "
        'simulate and sweep run the lumped tether')
    assert not (tmp_path / 'bag').exists()
