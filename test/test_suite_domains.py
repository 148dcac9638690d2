"""The suite's own isolation: each pytest-xdist worker's graph tests in a ROS domain of its own."""

import os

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
