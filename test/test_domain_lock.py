"""The per-domain lock (nodes/domain_lock).

One holder per domain and user on this host, the holder named to whoever is refused, released
however the holder ends.
"""

import os
import subprocess
import sys

from phobos_elevator_ros.nodes import domain_lock
from phobos_elevator_ros.nodes.readiness import GraphConflictError
import pytest

HOLD = ('import sys, time; from phobos_elevator_ros.nodes import domain_lock; '
        'domain_lock.hold_for_process(); print("held", flush=True); time.sleep(600)')


@pytest.fixture
def domain(monkeypatch, tmp_path):
    monkeypatch.setenv('TMPDIR', str(tmp_path))        # tempfile reads it once: reset below
    monkeypatch.setattr(domain_lock.tempfile, 'tempdir', None)
    monkeypatch.setenv('ROS_DOMAIN_ID', '57')
    yield tmp_path


def test_a_second_holder_is_refused_with_the_first_ones_pid(domain):
    with domain_lock.held():
        with pytest.raises(GraphConflictError) as refused:
            domain_lock.acquire()          # a second open file: flock refuses it as well
    assert f'process {os.getpid()} on this host' in str(refused.value)
    assert str(refused.value).startswith("ROS_DOMAIN_ID = '57': another elevator graph")
    with domain_lock.held():               # released at the end of the block
        pass


def test_another_domain_or_another_temporary_folder_is_not_refused(domain, monkeypatch):
    with domain_lock.held():
        monkeypatch.setenv('ROS_DOMAIN_ID', '58')
        with domain_lock.held():
            pass


def test_a_killed_holder_releases_the_lock(domain):
    holder = subprocess.Popen([sys.executable, '-c', HOLD], stdout=subprocess.PIPE, text=True,
                              env={**os.environ})
    try:
        assert holder.stdout.readline().strip() == 'held'
        with pytest.raises(GraphConflictError, match=f'process {holder.pid} on this host'):
            domain_lock.acquire()
    finally:
        holder.kill()
        holder.wait(30)
    with domain_lock.held():
        pass


def test_a_domain_that_is_not_a_number_is_left_to_rclpy(domain, monkeypatch):
    monkeypatch.setenv('ROS_DOMAIN_ID', 'x1')
    assert domain_lock.acquire() is None
    monkeypatch.setenv('ROS_DOMAIN_ID', '')            # unset or empty: domain 0
    with domain_lock.held():
        assert domain_lock.lock_path('0').is_file()
