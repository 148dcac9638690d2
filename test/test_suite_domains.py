"""The suite's own isolation: each pytest-xdist worker's graph tests in a ROS domain of its own."""

import os
from pathlib import Path
import shutil
import subprocess
import sys

from conftest import worker_domain
import pytest


def test_each_worker_takes_the_next_domain_and_wraps_within_the_safe_range(monkeypatch):
    monkeypatch.setenv('PHOBOS_TEST_DOMAIN', '100')
    seen = []
    for worker in ('gw0', 'gw1', 'gw2', 'gw3'):
        monkeypatch.setenv('PYTEST_XDIST_WORKER', worker)
        seen.append(worker_domain())
    assert seen == ['100', '3', '7', '11']      # blocks of 4: 100, 101, 1, 2 are gw0's
    monkeypatch.setenv('PYTEST_XDIST_WORKER', 'gw1')
    assert [worker_domain(k) for k in range(4)] == ['3', '4', '5', '6']
    with pytest.raises(ValueError):
        worker_domain(4)                        # that is the next worker's
    monkeypatch.delenv('PYTEST_XDIST_WORKER')
    assert worker_domain() == '100'            # a run without workers: the domain given


def test_this_process_runs_in_its_workers_domain():
    assert os.environ['ROS_DOMAIN_ID'] == worker_domain()
    assert 1 <= int(os.environ['ROS_DOMAIN_ID']) <= 101


def test_each_test_file_runs_on_one_worker_under_make_test_s_runner(tmp_path):
    # the suite's groups (conftest: a file's tests, or the readers of the recorded run) go to
    # one worker each, so that a module's fixtures (a live graph, a recorded run) are made
    # once; pytest-xdist 3.8.0 under pytest 9 ignored the groups and split every file
    shutil.copy(Path(__file__).with_name('conftest.py'), tmp_path)
    for name in ('test_unit_a.py', 'test_unit_b.py'):
        (tmp_path / name).write_text(
            'import os\n\n\n'
            + ''.join(f'def test_{k}(tmp_path_factory):\n'
                      f'    with open({str(tmp_path / "seen")!r}, "a") as seen:\n'
                      f'        seen.write(f"{name} {{os.environ[\'PYTEST_XDIST_WORKER\']}}\\n")'
                      '\n\n\n' for k in range(6)))
    done = subprocess.run([sys.executable, '-m', 'pytest', '-q', '-p', 'no:cacheprovider',
                           '-n', '2', '--dist', 'loadgroup', '--no-loadscope-reorder',
                           str(tmp_path)], capture_output=True, text=True, timeout=300,
                          cwd=tmp_path)
    assert done.returncode == 0, done.stdout[-3000:]
    workers = {}
    for line in (tmp_path / 'seen').read_text().splitlines():
        name, worker = line.split()
        workers.setdefault(name, []).append(worker)
    assert sorted(workers) == ['test_unit_a.py', 'test_unit_b.py']
    assert all(len(ran) == 6 and len(set(ran)) == 1 for ran in workers.values()), workers
