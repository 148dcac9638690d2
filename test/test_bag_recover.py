"""A recorder killed with SIGKILL.

`phobos-elevator recover` rebuilds a complete bag from the chunks it had flushed (every
FLUSH_PERIOD_S), with the same bytes, order, schemas and QoS.
"""

import itertools
import signal
import subprocess
import time

from builtin_interfaces.msg import Time
from graph_helpers import flushed_messages, recorder_process, TOOL, UserTool, wait_for
from mcap.reader import make_reader
from mcap.records import Channel, Schema
from mcap.stream_reader import StreamReader
from phobos_elevator_ros import interfaces
from phobos_elevator_ros.nodes.qos import qos_profile
from rclpy.serialization import deserialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores
from sensor_msgs.msg import JointState
import yaml

RATE_HZ = 100.0
N_FLUSHED = 200                # messages the file must hold before the kill
PRIMING = ['priming']          # joint names of the messages sent until the recorder has matched


def _channels_and_schemas(path):
    """Channel metadata and schema text per topic, read sequentially (works on a cut file)."""
    schemas, found = {}, {}
    with open(path, 'rb') as stream:
        try:
            for record in StreamReader(stream, validate_crcs=True).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    found[record.topic] = (record.metadata, schemas[record.schema_id].name,
                                           schemas[record.schema_id].data)
        except Exception:          # the cut
            pass
    return found


def _stream(messages):
    """Return the decoded joint states but those sent while priming."""
    return [msg for msg in messages if list(msg.name) != PRIMING]


def test_a_killed_recorder_s_bag_is_recovered(tmp_path):
    bag = tmp_path / 'killed'
    mcap_file = bag / 'killed_0.mcap'
    sent = []

    def publish_next():
        i = len(sent)
        msg = JointState(name=list(interfaces.JOINTS),
                         position=[0.001 * i, -0.002 * i, 5.0 + i, 6.0],
                         velocity=[float(i)] * 4, effort=[0.0, 0.0, 1.5, 2.5])
        msg.header.stamp = Time(sec=1000 + i // 100, nanosec=(i % 100) * 10_000_000)
        pub.publish(msg)
        sent.append(msg)
        # paces the stream (a second of it fills the recorder's 100-message queue, should it
        # stall); the kill waits on the file, not on time
        time.sleep(1.0 / RATE_HZ)

    def on_disk():
        data = flushed_messages(mcap_file, [interfaces.JOINT_STATES])[interfaces.JOINT_STATES]
        return len(_stream(deserialize_message(d, JointState) for _, d in data))

    def flushed_enough():
        assert recorder.poll() is None, recorder.log.read_text()[-3000:]
        for _ in range(20):
            publish_next()
        return on_disk() >= N_FLUSHED

    with recorder_process(bag) as recorder, UserTool('phobos_test_recover_publisher') as tool:
        pub = tool.node.create_publisher(JointState, interfaces.JOINT_STATES,
                                         qos_profile(interfaces.RELIABLE))
        tool.wait_until_recorded(
            mcap_file, lambda: pub.publish(JointState(name=PRIMING)),
            {interfaces.JOINT_STATES: lambda t, data: True}, recorder)
        wait_for(flushed_enough, 60.0, f'{N_FLUSHED} messages flushed to {mcap_file}', 0.0)
        flushed = on_disk()
        for _ in range(50):           # and an open chunk at the kill
            publish_next()
        recorder.send_signal(signal.SIGKILL)
        assert recorder.wait(timeout=10) == -signal.SIGKILL

    # the killed bag: no metadata.yaml, no summary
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

    # every message flushed before the kill is there, in order, the same message, after those
    # sent while priming (compared decoded: rclpy's serialize_message leaves the CDR padding
    # bytes uninitialised)
    recovered = [deserialize_message(data, JointState) for data in recovered]
    stream = _stream(recovered)
    assert recovered[len(recovered) - len(stream):] == stream     # priming only before it
    assert len(stream) >= flushed >= N_FLUSHED
    assert stream == sent[:len(stream)], (len(stream), flushed, len(sent))
    print(f'published {len(sent)}, recovered {len(stream)}, flushed before the kill {flushed}')

    # the same schemas, channels and QoS metadata
    again = _channels_and_schemas(out / 'killed-recovered_0.mcap')
    for topic in counts:
        assert again[topic] == original[topic], topic


def test_a_write_failing_on_a_full_disk_stops_the_recorder_and_leaves_a_recoverable_bag(
        tmp_path):
    """The disk fills faster than the recorder checks (min_free_bytes 0).

    The write fails with ENOSPC; the recorder logs it, cuts the file back to its last whole chunk,
    exits 1.
    """
    disk = tmp_path / 'disk'
    disk.mkdir()
    mounted = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=1m', 'tmpfs', str(disk)],
                             capture_output=True, text=True)
    if mounted.returncode:
        import pytest
        pytest.skip(f'cannot mount a tmpfs here: {mounted.stderr.strip()}')
    bag = disk / 'full'
    log = tmp_path / 'recorder.log'          # not on the small disk
    try:
        with recorder_process(bag, 'min_free_bytes:=0', log=log) as recorder, \
                UserTool('phobos_test_disk_filler') as tool:
            pub = tool.node.create_publisher(JointState, interfaces.JOINT_STATES,
                                             qos_profile(interfaces.RELIABLE))
            # matched here only: messages lost before the recorder's side matches are not
            # missed below (no gap is asked from the first one recorded on)
            tool.wait(lambda: pub.get_subscription_count() >= 1, 20.0, 'the recorder')

            count = itertools.count()

            def filling():
                pub.publish(JointState(name=['big'], position=[float(next(count))] * 10_000))
                time.sleep(0.01)        # paces the 80 kB messages; the pass waits on the exit
                return recorder.poll() is not None
            wait_for(filling, 20.0, 'the recorder to stop on the full disk', 0.0)
        output = recorder.log.read_text()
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
        subprocess.run(['umount', '-l', str(disk)], check=False)
