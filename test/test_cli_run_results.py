"""Lumped runs stop as rigid ones do, and results say nothing false (issue 19, sections 2, 5).

Each case runs the CLI in a subprocess, shortened by --set.
"""

import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import time

from phobos_elevator_ros.commands.simulate import OUTPUT_NAMES
import pytest

TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']
ENV = {**os.environ, 'MPLBACKEND': 'Agg'}


def tool(*args, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([*TOOL, *args], capture_output=True, text=True, timeout=300, env=ENV,
                          cwd=cwd)


def test_ctrl_c_stops_a_lumped_run_with_130_and_one_line(tmp_path):
    # was: KeyboardInterrupt -> SystemError: CPUDispatcher(<function _run>) traceback, exit 1
    run = subprocess.Popen([*TOOL, 'simulate', 'hovering-ascent', '--set', 'tether_model=lumped',
                            '--set', 'tether_max_element_m=1000', '--allow-large', '--out', 'run'],
                           cwd=tmp_path,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    try:
        deadline = time.monotonic() + 120.0
        while not (tmp_path / 'run.partial').is_dir():    # the run has started
            assert run.poll() is None and time.monotonic() < deadline, run.communicate()
            time.sleep(0.05)
        time.sleep(3.0)                # in the compiled loop: this run takes minutes
        run.send_signal(signal.SIGINT)
        out, err = run.communicate(timeout=60)
    finally:
        run.kill()
    assert (run.returncode, err, out) == (130, 'phobos-elevator: interrupted by SIGINT\n', '')
    assert list(tmp_path.iterdir()) == []


STOPPED_IN_FINAL_APPROACH = ('hovering-retrieval-controlled', '--set', 'reel_start_m=3000',
                             '--set', 'end_speed_mps=1000', '--set', 'hold_time_s=0')


def test_a_run_stopped_before_the_target_reports_no_arrival(tmp_path):
    # was: swing_limit at t = 2802 s, yet "target at 4163 s" (the final quintic's planned end)
    done = tool('simulate', *STOPPED_IN_FINAL_APPROACH, '--out', str(tmp_path / 'run'))
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / 'run' / 'summary.json').read_text())
    assert summary['termination']['reason'] == 'swing_limit'
    assert summary['termination']['l2_m'] > 500.0          # far from l0 = 10 m
    assert summary['reel_control']['arrival_s'] is None
    assert 'reel law libration_damping: target not reached' in done.stdout
    done = tool('sweep', *STOPPED_IN_FINAL_APPROACH, '--vary', 'm2_kg=10:10:1', '--out',
                str(tmp_path / 'sweep'))
    assert done.returncode == 0, done.stderr
    head, row = (tmp_path / 'sweep' / 'sweep.csv').read_text().splitlines()
    fields = dict(zip(head.split(','), row.split(',')))
    assert (fields['termination_reason'], fields['arrival_s']) == ('swing_limit', '')


def test_a_run_at_the_target_reports_its_arrival(tmp_path):
    done = tool('simulate', 'hovering-retrieval-controlled', '--set', 'reel_start_m=3000',
                '--set', 'hold_time_s=0', '--out', str(tmp_path / 'run'))
    assert done.returncode == 0, done.stderr
    summary = json.loads((tmp_path / 'run' / 'summary.json').read_text())
    assert summary['termination']['reason'] == 'completed'
    assert summary['termination']['l2_m'] == pytest.approx(10.0, abs=1e-6)
    assert 0.0 < summary['reel_control']['arrival_s'] <= summary['termination']['t_s']


def written(folder: Path) -> set:
    return {p.name for p in folder.iterdir()}


def test_force_replaces_every_output_of_an_earlier_lumped_run(tmp_path):
    # was: a rigid run --force into a lumped run's folder kept tether_nodes.csv and its figures
    out = tmp_path / 'run'
    lumped = tool('simulate', 'classical-ascent', '--set', 'tether_model=lumped', '--set',
                  'reel_target_m=3000', '--out', str(out))
    assert lumped.returncode == 0, lumped.stderr
    assert {'tether_nodes.csv', 'tether_shape.png', 'tether_tension.png'} <= written(out)
    assert written(out) <= set(OUTPUT_NAMES)         # every file it writes is in its list
    (out / 'notes.txt').write_text('mine')
    rigid = tool('simulate', 'classical-ascent', '--set', 'reel_target_m=3000', '--out',
                 str(out), '--force')
    assert rigid.returncode == 0, rigid.stderr
    assert written(out) == {'summary.json', 'timeseries.csv', 'angles.png', 'tensions.png',
                            'lengths.png', 'notes.txt'}
    assert json.loads((out / 'summary.json').read_text())['parameters']['tether_model'] == 'rigid'
