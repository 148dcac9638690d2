"""A recorder killed with SIGKILL: `phobos-elevator recover` rebuilds a complete bag from the
chunks it had flushed (every FLUSH_PERIOD_S), with the same bytes, order, schemas and QoS."""

import os
import signal
import subprocess
import sys
import time

import rclpy
import rclpy.context
import yaml
from builtin_interfaces.msg import Time
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader
from mcap.records import Channel, Schema
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState

from graph_helpers import TOOL
from phobos_elevator_ros import interfaces
from phobos_elevator_ros.nodes.recorder import FLUSH_PERIOD_S

PUBLISH_S = 6.0
RATE_HZ = 100.0
MARGIN_S = FLUSH_PERIOD_S + 1.0        # what a kill may lose: the open chunk, plus delivery


def _channels_and_schemas(path):
    """Channel metadata and schema text per topic, read sequentially (works on a cut file)."""
    schemas, found = {}, {}
    with open(path, 'rb') as stream:
        try:
            for record in StreamReader(stream).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    found[record.topic] = (record.metadata, schemas[record.schema_id].name,
                                           schemas[record.schema_id].data)
        except Exception:          # the cut
            pass
    return found


def test_a_killed_recorder_s_bag_is_recovered(tmp_path):
    bag = tmp_path / 'killed'
    log = open(tmp_path / 'recorder.log', 'w')
    recorder = subprocess.Popen(
        [sys.executable, '-m', 'phobos_elevator_ros.nodes.recorder', '--ros-args',
         '-p', f'bag_path:={bag}'], stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ))
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('phobos_test_recover_publisher', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    sent = []                      # (wall time of publishing, serialized bytes)
    try:
        pub = node.create_publisher(JointState, interfaces.JOINT_STATES, interfaces.RELIABLE)
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 1:
            assert time.monotonic() < deadline and recorder.poll() is None, 'no recorder'
            executor.spin_once(timeout_sec=0.05)
        time.sleep(0.5)            # the recorder has created its channel from our offer
        start = time.monotonic()
        i = 0
        while time.monotonic() - start < PUBLISH_S:
            msg = JointState(name=list(interfaces.JOINTS),
                             position=[0.001 * i, -0.002 * i, 5.0 + i, 6.0],
                             velocity=[float(i)] * 4, effort=[0.0, 0.0, 1.5, 2.5])
            msg.header.stamp = Time(sec=1000 + i // 100, nanosec=(i % 100) * 10_000_000)
            pub.publish(msg)
            sent.append((time.monotonic(), bytes(serialize_message(msg))))
            i += 1
            time.sleep(1.0 / RATE_HZ)
        recorder.send_signal(signal.SIGKILL)
        killed_at = time.monotonic()
        assert recorder.wait(timeout=10) == -signal.SIGKILL
    finally:
        if recorder.poll() is None:
            recorder.kill()
            recorder.wait()
        log.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)

    # the killed bag: no metadata.yaml, no summary
    mcap_file = bag / 'killed_0.mcap'
    assert mcap_file.is_file() and not (bag / 'metadata.yaml').exists()
    with open(mcap_file, 'rb') as stream:
        try:
            summary = make_reader(stream).get_summary()
        except Exception:          # no footer at all
            summary = None
    assert summary is None
    original = _channels_and_schemas(mcap_file)
    assert interfaces.JOINT_STATES in original

    done = subprocess.run([*TOOL, 'recover', str(bag)], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr[-3000:]
    out = tmp_path / 'killed-recovered'
    assert f'into {out}' in done.stdout
    assert sorted(p.name for p in out.iterdir()) == ['killed-recovered_0.mcap', 'metadata.yaml']

    # a complete bag: MCAP summary, metadata.yaml agreeing with the messages rosbags reads
    with open(out / 'killed-recovered_0.mcap', 'rb') as stream:
        assert make_reader(stream).get_summary() is not None
    recovered = []
    with AnyReader([out], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            if connection.topic == interfaces.JOINT_STATES:
                recovered.append(bytes(raw))
    info = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counts = {t['topic_metadata']['name']: t['message_count']
              for t in info['topics_with_message_count']}
    assert counts[interfaces.JOINT_STATES] == len(recovered)
    assert f'{interfaces.JOINT_STATES}: {len(recovered)}' in done.stdout

    # every message published MARGIN_S before the kill is there, in order, the same message
    # (compared decoded: rclpy's serialize_message leaves the CDR padding bytes uninitialised)
    recovered = [deserialize_message(data, JointState) for data in recovered]
    sent = [(t, deserialize_message(data, JointState)) for t, data in sent]
    must = [msg for t, msg in sent if t < killed_at - MARGIN_S]
    assert len(must) > 200
    assert recovered[:len(must)] == must, (len(recovered), len(must), len(sent))
    assert recovered == [msg for _, msg in sent[:len(recovered)]]
    print(f'published {len(sent)}, recovered {len(recovered)}, required {len(must)}')

    # the same schemas, channels and QoS metadata
    again = _channels_and_schemas(out / 'killed-recovered_0.mcap')
    for topic in counts:
        assert again[topic] == original[topic], topic


def test_a_write_failing_on_a_full_disk_stops_the_recorder_and_leaves_a_recoverable_bag(
        tmp_path):
    """The disk fills faster than the recorder checks (min_free_bytes 0): the write fails with
    ENOSPC; the recorder logs it, cuts the file back to its last whole chunk, exits 1."""
    disk = tmp_path / 'disk'
    disk.mkdir()
    mounted = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=1m', 'tmpfs', str(disk)],
                             capture_output=True, text=True)
    if mounted.returncode:
        import pytest
        pytest.skip(f'cannot mount a tmpfs here: {mounted.stderr.strip()}')
    bag = disk / 'full'
    ctx = rclpy.context.Context()
    try:
        recorder = subprocess.Popen(
            [sys.executable, '-m', 'phobos_elevator_ros.nodes.recorder', '--ros-args',
             '-p', f'bag_path:={bag}', '-p', 'min_free_bytes:=0'],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=dict(os.environ))
        rclpy.init(context=ctx)
        node = rclpy.create_node('phobos_test_disk_filler', context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        pub = node.create_publisher(JointState, interfaces.JOINT_STATES, interfaces.RELIABLE)
        deadline = time.monotonic() + 20.0
        while pub.get_subscription_count() < 1:
            assert time.monotonic() < deadline and recorder.poll() is None, 'no recorder'
            executor.spin_once(timeout_sec=0.05)
        time.sleep(0.5)
        deadline = time.monotonic() + 20.0
        i = 0
        while recorder.poll() is None and time.monotonic() < deadline:
            msg = JointState(name=['big'], position=[float(i)] * 10_000)   # 80 kB each
            pub.publish(msg)
            i += 1
            time.sleep(0.01)
        output = recorder.communicate(timeout=10)[0]
        executor.shutdown()
        node.destroy_node()
        assert recorder.returncode == 1, output
        assert 'recording stopped: OSError' in output and 'No space left' in output, output
        assert 'cut back to its last whole chunk' in output, output
        size = (bag / 'full_0.mcap').stat().st_size
        assert 0 < size < 1024 * 1024

        done = subprocess.run([*TOOL, 'recover', str(bag), '--out', str(tmp_path / 'saved')],
                              capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr[-3000:]
        with AnyReader([tmp_path / 'saved'],
                       default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            values = [reader.deserialize(raw, c.msgtype).position[0]
                      for c, _, raw in reader.messages()]
        assert len(values) >= 5, values
        assert values == [values[0] + k for k in range(len(values))], values   # order, no gap
    finally:
        if rclpy.ok(context=ctx):
            rclpy.shutdown(context=ctx)
        subprocess.run(['umount', '-l', str(disk)], check=False)
