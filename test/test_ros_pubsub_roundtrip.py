"""rclpy publish/subscribe round trips, in one process and across two."""

import os
import subprocess
import sys
import textwrap
import time
import uuid

import rclpy
import rclpy.context
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import String

TIMEOUT_S = 10.0


def _unique_topic():
    return '/phobos_test_' + uuid.uuid4().hex[:12]


def _receive(node, executor, topic, publish=None):
    """Spin until a String arrives on topic (calling publish() meanwhile); return its data."""
    received = []
    node.create_subscription(String, topic, lambda msg: received.append(msg.data), 10)
    deadline = time.monotonic() + TIMEOUT_S
    while not received and time.monotonic() < deadline:
        if publish is not None:
            publish()
        executor.spin_once(timeout_sec=0.1)
    return received[0] if received else None


def _with_node(name, body):
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    try:
        node = rclpy.create_node(name, context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        try:
            return body(node, executor)
        finally:
            executor.shutdown()
            node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


def test_roundtrip_in_process():
    topic = _unique_topic()
    payload = 'phobos in-process ' + uuid.uuid4().hex

    def body(node, executor):
        pub = node.create_publisher(String, topic, 10)
        return _receive(node, executor, topic, lambda: pub.publish(String(data=payload)))

    assert _with_node('phobos_test_inproc', body) == payload


PUBLISHER_SCRIPT = textwrap.dedent('''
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
            time.sleep(0.05)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=ctx)
''')


def test_roundtrip_across_processes():
    topic = _unique_topic()
    payload = 'phobos cross-process ' + uuid.uuid4().hex
    proc = subprocess.Popen(
        [sys.executable, '-c', PUBLISHER_SCRIPT, topic, payload],
        env=dict(os.environ), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        got = _with_node('phobos_test_subscriber',
                         lambda node, executor: _receive(node, executor, topic))
    finally:
        proc.terminate()
        try:
            out, _ = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
    assert got == payload, (
        f'no message from publisher process (ROS_DOMAIN_ID={os.environ.get("ROS_DOMAIN_ID")}, '
        f'returncode={proc.returncode}); its output:\n{out[-4000:]}')
