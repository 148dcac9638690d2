"""`sweep --scheduler` on a Dask cluster that has no worker, or loses its only one (issue 19, 3).

The scheduler runs in this process (a LocalCluster of no worker, on 127.0.0.1); the worker, when
there is one, is a `dask worker --no-nanny` process that the test kills. The sweep must say that it
waits for a worker and give up after --worker-timeout: refused (no worker ever) or error rows for
the runs it lost.
"""

import csv
import os
import signal
import subprocess
import sys

from graph_helpers import TOOL, wait_for
import pytest

distributed = pytest.importorskip('distributed')

TIMEOUT_S = 2          # --worker-timeout of these sweeps
# runs of minutes each (a lumped tether): none ends before the worker is killed
LUMPED = ('sweep', 'hovering-ascent', '--set', 'tether_model=lumped', '--vary',
          'm2_kg=50:150:2', '--worker-timeout', str(TIMEOUT_S))


@pytest.fixture
def cluster():
    with distributed.LocalCluster(n_workers=0, host='127.0.0.1', scheduler_port=0,
                                  dashboard_address=None, processes=False,
                                  protocol='tcp') as local:
        with distributed.Client(local) as client:
            yield local.scheduler_address, client


def sweep(address, out, *extra):
    return subprocess.Popen([*TOOL, *LUMPED, '--scheduler', address, '--out', str(out), *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, 'MPLBACKEND': 'Agg'})


def waiting_line(address):
    return (f'phobos-elevator: no Dask worker at {address}: 2 runs wait for one, at most '
            f'{TIMEOUT_S} s (--worker-timeout)')


def test_a_cluster_without_workers_is_refused_after_the_timeout(cluster, tmp_path):
    address, _ = cluster
    out = tmp_path / 'sweep'
    proc = sweep(address, out)
    try:
        stdout, stderr = proc.communicate(timeout=120)     # before: no output, forever
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert stderr.splitlines() == [
        waiting_line(address),
        f"phobos-elevator: error: --scheduler = '{address}': no Dask worker joined in "
        f'{TIMEOUT_S} s (--worker-timeout)'], stderr[-3000:]
    assert proc.returncode == 2 and stdout == ''
    assert not out.exists() and not (tmp_path / 'sweep.partial').exists()


def test_the_runs_of_a_lost_only_worker_are_error_rows(cluster, tmp_path):
    address, client = cluster
    worker = subprocess.Popen(
        [sys.executable, '-m', 'dask', 'worker', address, '--no-nanny', '--nthreads', '1',
         '--host', '127.0.0.1', '--no-dashboard', '--local-directory', str(tmp_path / 'w')],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=tmp_path)
    out = tmp_path / 'sweep'
    proc = None
    try:
        client.wait_for_workers(1, timeout=120)
        proc = sweep(address, out)
        wait_for(lambda: any(client.processing().values()) or proc.poll() is not None, 120,
                 'a run on the worker')
        assert proc.poll() is None, proc.communicate()
        worker.send_signal(signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        for process in (worker, proc):
            if process is not None and process.poll() is None:
                process.kill()
                process.communicate()
    assert proc.returncode == 0, stderr[-3000:]
    assert stderr.splitlines() == [waiting_line(address)], stderr[-3000:]
    with (out / 'sweep.csv').open(newline='') as handle:
        rows = list(csv.DictReader(handle))
    assert [row['m2_kg'] for row in rows] == ['50.0', '150.0']
    assert [row['error'] for row in rows] == [
        f'lost: no Dask worker at {address} for {TIMEOUT_S} s'] * 2
    assert '2 runs, 2 failed' in stdout
