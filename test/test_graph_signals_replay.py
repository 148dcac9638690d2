"""SIGTERM to `replay --loop` is answered as SIGINT is (issue 19, 3): the counts so far, exit 0.

The bag and the listener are test_graph_replay's; the replay waits for the listener's reader.
"""

import signal
import subprocess

from graph_helpers import TOOL
from phobos_elevator_ros import interfaces
from test_graph_replay import bag, listener, N_JOINTS, TIMEOUT_S  # noqa: F401 - fixtures


def test_sigterm_ends_a_looping_replay_as_sigint_does(bag, listener):  # noqa: F811
    path, joints = bag
    listener.subscribe()
    received = listener.received[interfaces.JOINT_STATES]
    proc = subprocess.Popen([*TOOL, 'replay', str(path), '--wait-for-subscribers', '1', '--rate',
                             '8', '--loop', '--topics', interfaces.JOINT_STATES],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        listener.wait(lambda: len(received) >= N_JOINTS + 10 or proc.poll() is not None,
                      TIMEOUT_S, 'the loop to start again')
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signal.SIGTERM)
        listener.wait(lambda: proc.poll() is not None, TIMEOUT_S, 'the replay to end')
    finally:
        if proc.poll() is None:
            proc.kill()
        output = proc.communicate(timeout=TIMEOUT_S)[0]
    assert proc.returncode == 0, output
    assert 'Traceback' not in output
    assert 'published ' in output and 'interrupted' not in output, output
    assert [p for _, p in received][:N_JOINTS + 10] == joints + joints[:10]
