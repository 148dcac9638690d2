"""`phobos-elevator sweep` as a user runs it: real processes, local and on a loopback Dask cluster.

The runs are short: a fast reel (10 m/s, 5000 s ramps) reaches the release lengths in ~1.5 d of
sim time, ~0.5 s of wall time each.
"""

import csv
import json
import os
from pathlib import Path
import subprocess
import sys
import time

from graph_helpers import TOOL, wait_for
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.run import simulate
import pytest

FAST_REEL = ('--set', 'reel_target_m=1.5e6', '--set', 'reel_speed_mps=10.0',
             '--set', 'ramp_time_s=5000.0')
FAST_OVERRIDES = {'reel_target_m': 1.5e6, 'reel_speed_mps': 10.0, 'ramp_time_s': 5000.0}
RELEASE_SWEEP = ('sweep', 'probe-release', '--vary', 'release_length_m=1.3e6:1.5e6:3',
                 *FAST_REEL)
PNG = b'\x89PNG\r\n\x1a\n'


def run_tool(*args, timeout=120):
    return subprocess.run([*TOOL, *args], capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, 'MPLBACKEND': 'Agg'})


def read_rows(out: Path) -> list[dict]:
    with (out / 'sweep.csv').open(newline='') as handle:
        return list(csv.DictReader(handle))


def as_text(value) -> str:
    """Return a summary value as sweep.csv writes it (floats round-trip exactly; None is empty)."""
    if value is None:
        return ''
    return repr(value) if isinstance(value, float) else str(value)


@pytest.fixture(scope='module')
def local_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp('sweep') / 'local'
    start = time.monotonic()
    done = run_tool(*RELEASE_SWEEP, '--workers', '2', '--out', str(out))
    return done, out, time.monotonic() - start


def test_local_sweep_rows_follow_the_physics(local_sweep):
    done, out, sweep_wall_s = local_sweep
    assert done.returncode == 0, done.stderr
    assert '3 runs, 0 failed' in done.stdout
    rows = read_rows(out)
    assert [float(r['release_length_m']) for r in rows] == [1.3e6, 1.4e6, 1.5e6]
    assert list(rows[0])[:3] == ['release_length_m', 'termination_reason', 't_end_s']
    assert list(rows[0])[-2:] == ['wall_s', 'error']
    assert all(r['error'] == '' and r['termination_reason'] == 'released' for r in rows)
    # The shortest rest release reaching the surface is ~1441.9 km (station at l1 = 10 km).
    assert rows[0]['probe_outcome'] in ('orbit', 'entry_interface')
    assert rows[2]['probe_outcome'] == 'mars_impact'
    assert float(rows[2]['periapsis_altitude_km']) < 0.0 < float(rows[0]['periapsis_altitude_km'])
    assert (out / 'sweep.png').read_bytes()[:8] == PNG
    assert not out.with_name(out.name + '.partial').exists()

    # One row against the core run in-process with the same parameters, field by field.
    row = rows[1]
    summary = simulate(scenario.load(
        'probe-release', {**FAST_OVERRIDES, 'release_length_m': float(row['release_length_m'])})
    ).summary
    probe = summary['probe']
    assert 1400.0 < probe['shortest_release_to_surface_km'] < 1450.0
    expected = {
        'termination_reason': summary['termination']['reason'],
        't_end_s': summary['t_end_s'],
        'tension1_N_max': summary['tension1_N']['max'],
        'tension2_N_max': summary['tension2_N']['max'],
        'theta1_rad_min': summary['theta1_rad']['min'],
        'theta1_rad_max': summary['theta1_rad']['max'],
        'theta2_rad_min': summary['theta2_rad']['min'],
        'theta2_rad_max': summary['theta2_rad']['max'],
        'slack_events': summary['slack_events'],
        'probe_outcome': probe['outcome'],
        'periapsis_altitude_km': probe['periapsis_altitude_km'],
        'time_of_flight_s': probe['time_of_flight_s'],
    }
    for name, value in expected.items():
        assert row[name] == as_text(value), name
    # one run's own wall time: some work, and less than the whole sweep's (3 runs, start-up)
    assert 1e-4 < float(row['wall_s']) < sweep_wall_s


def test_a_refused_combination_is_a_row_not_a_failed_sweep(tmp_path):
    # release_length_m = 2.0e6 lies beyond reel_target_m = 1.5e6: refused by the scenario's
    # validation, like `--set release_length_m=2.0e6` would be. The sweep still exits 0.
    out = tmp_path / 'fail'
    done = run_tool('sweep', 'probe-release', '--vary', 'release_length_m=1.0e6:2.0e6:2',
                    *FAST_REEL, '--workers', '2', '--out', str(out))
    assert done.returncode == 0, done.stderr
    assert '2 runs, 1 failed' in done.stdout
    good, bad = read_rows(out)
    assert float(good['release_length_m']) == 1.0e6 and good['error'] == ''
    assert good['probe_outcome'] == 'orbit'
    assert float(bad['release_length_m']) == 2.0e6
    assert bad['error'].startswith('release_length_m = 2000000.0')
    assert bad['termination_reason'] == '' and bad['probe_outcome'] == ''
    assert (out / 'sweep.png').read_bytes()[:8] == PNG


@pytest.mark.parametrize('spec, words', [
    ('foo=1:2:3', 'unknown parameter foo'),
    ('m1_kg=1:2:0', 'count must be'),
    ('m1_kg=a:2:3', 'must be numbers'),
    ('m1_kg=1:2', 'must look like'),
    ('scenario=1:2:3', 'is not numeric'),
])
def test_bad_vary_specs_exit_2_with_one_line(tmp_path, spec, words):
    done = run_tool('sweep', 'probe-release', '--vary', spec, '--out', str(tmp_path / 'x'))
    assert done.returncode == 2
    assert done.stdout == ''
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('phobos-elevator: error: --vary')
    assert words in lines[0]
    assert not (tmp_path / 'x').exists()


def test_dask_cluster_gives_the_local_rows(local_sweep, tmp_path):
    pytest.importorskip('distributed')
    local_done, local_out, _ = local_sweep
    assert local_done.returncode == 0, local_done.stderr
    dask = [sys.executable, '-m', 'dask']
    info = tmp_path / 'scheduler.json'
    logs = {name: (tmp_path / f'{name}.log').open('w') for name in ('scheduler', 'worker')}
    procs = []
    try:
        procs.append(subprocess.Popen(
            [*dask, 'scheduler', '--host', '127.0.0.1', '--port', '0', '--no-dashboard',
             '--scheduler-file', str(info)], stdout=logs['scheduler'], stderr=subprocess.STDOUT,
            cwd=tmp_path))
        wait_for(lambda: info.exists() and info.stat().st_size > 0, 60, 'the scheduler file')
        address = json.loads(info.read_text())['address']
        assert address.startswith('tcp://127.0.0.1:')
        procs.append(subprocess.Popen(
            [*dask, 'worker', '--scheduler-file', str(info), '--host', '127.0.0.1',
             '--nworkers', '1', '--nthreads', '1', '--no-dashboard',
             '--local-directory', str(tmp_path / 'worker')],
            stdout=logs['worker'], stderr=subprocess.STDOUT, cwd=tmp_path))
        from distributed import Client
        with Client(address, timeout=30) as client:
            client.wait_for_workers(1, timeout=60)
        out = tmp_path / 'dask'
        done = run_tool(*RELEASE_SWEEP, '--scheduler', address, '--out', str(out))
        assert done.returncode == 0, done.stderr
        assert address in done.stdout
        remote, local = read_rows(out), read_rows(local_out)
        assert len(remote) == 3
        for remote_row, local_row in zip(remote, local):
            remote_row.pop('wall_s')
            local_row.pop('wall_s')
            assert remote_row == local_row
        assert (out / 'sweep.png').read_bytes()[:8] == PNG
    finally:
        for proc in reversed(procs):    # the worker first, then the scheduler
            proc.terminate()
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)
        for handle in logs.values():
            handle.close()
