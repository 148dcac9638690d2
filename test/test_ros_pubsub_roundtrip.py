"""rclpy publish/subscribe round trips, in one process and across two."""

import os
import subprocess
import sys
import textwrap
import uuid

from graph_helpers import UserTool
from std_msgs.msg import String

TIMEOUT_S = 30.0


def _unique_topic():
    return '/phobos_test_' + uuid.uuid4().hex[:12]


def _receive(tool, topic, publish=None):
    """Spin until a String arrives on topic (calling publish() meanwhile); return its data."""
    received = tool.received(String, topic, 10)

    def arrived():
        if publish is not None:
            publish()
        return bool(received)
    tool.wait(arrived, TIMEOUT_S, f'a message on {topic}')
    return received[0].data


def test_roundtrip_in_process():
    topic = _unique_topic()
    payload = 'phobos in-process ' + uuid.uuid4().hex

    with UserTool('phobos_test_inproc') as tool:
        pub = tool.node.create_publisher(String, topic, 10)
        assert _receive(tool, topic, lambda: pub.publish(String(data=payload))) == payload


PUBLISHER_SCRIPT = textwrap.dedent("""
    import sys, time
    import rclpy, rclpy.context
    from std_msgs.msg import String
    topic, payload = sys.argv[1], sys.argv[2]
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('phobos_test_publisher', context=ctx)
    pub = node.create_publisher(String, topic, 10)
    deadline = time.monotonic() + 20.0
    try:
        while time.monotonic() < deadline:
            pub.publish(String(data=payload))
            # paces the repeats (a match on this side does not say the subscriber's side has
            # matched); the pass waits on the subscriber receiving one
            time.sleep(0.05)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=ctx)
""")


def test_roundtrip_across_processes():
    topic = _unique_topic()
    payload = 'phobos cross-process ' + uuid.uuid4().hex
    proc = subprocess.Popen(
        [sys.executable, '-c', PUBLISHER_SCRIPT, topic, payload],
        env=dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        with UserTool('phobos_test_subscriber') as tool:
            assert _receive(tool, topic) == payload
    finally:
        proc.terminate()
        try:
            out, _ = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
        # shown with a failure
        print(f'publisher process (ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID")}, '
              f'returncode={proc.returncode}); its output:\n{out[-4000:]}')
