"""Rosbag2McapWriter writes what `ros2 bag record -s mcap` writes; read back by three readers."""

from pathlib import Path

from builtin_interfaces.msg import Time
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from phobos_elevator_ros import interfaces
from phobos_elevator_ros.bag import read_messages, RecordingError, Rosbag2McapWriter, topic_counts
from phobos_elevator_ros.bag.types import message_definition
from phobos_elevator_ros.core.errors import ElevatorError
from phobos_elevator_ros.nodes.qos import qos_profile
import pytest
from rclpy.serialization import serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
import yaml

N = 5


def _joint_state(i):
    msg = JointState(name=list(interfaces.JOINTS), position=[0.1 * i, -0.2 * i, 100.0 + i, 7.5],
                     velocity=[1.0, 2.0, 3.0, float(i)], effort=[0.0, 0.0, 12.5 * i, 3.0])
    msg.header.stamp = Time(sec=i, nanosec=500)
    msg.header.frame_id = interfaces.PHOBOS_FIXED
    return msg


def _clock(i):
    return Clock(clock=Time(sec=i, nanosec=250_000_000))


def _write(bag, compression='none'):
    with Rosbag2McapWriter(bag, compression=compression) as writer:
        writer.add_topic(interfaces.JOINT_STATES, 'sensor_msgs/msg/JointState',
                         [qos_profile(interfaces.RELIABLE)])
        writer.add_topic(interfaces.CLOCK, 'rosgraph_msgs/msg/Clock',
                         [{'history': 'keep_last', 'depth': 10, 'reliability': 'reliable',
                           'durability': 'volatile'}])
        for i in range(N):
            writer.write(interfaces.CLOCK, serialize_message(_clock(i)),
                         i * 1_000_000_000, 10 + i)
            writer.write(interfaces.JOINT_STATES, serialize_message(_joint_state(i)),
                         i * 1_000_000_000 + 1, 20 + i)
    return writer


@pytest.fixture(params=['none', 'zstd'])
def bag(tmp_path, request):
    path = tmp_path / 'run_bag'
    _write(path, request.param)
    return path


def test_files_and_metadata_yaml(bag):
    assert sorted(p.name for p in bag.iterdir()) == ['metadata.yaml', 'run_bag_0.mcap']
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert list(info) == ['version', 'storage_identifier', 'duration', 'starting_time',
                          'message_count', 'topics_with_message_count', 'compression_format',
                          'compression_mode', 'relative_file_paths', 'files', 'custom_data',
                          'ros_distro']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['ros_distro'] == 'jazzy'
    assert info['message_count'] == 2 * N
    assert info['starting_time'] == {'nanoseconds_since_epoch': 0}
    assert info['duration'] == {'nanoseconds': (N - 1) * 1_000_000_000 + 1}
    assert info['compression_format'] == '' and info['compression_mode'] == ''
    assert info['relative_file_paths'] == ['run_bag_0.mcap']
    assert info['files'][0]['path'] == 'run_bag_0.mcap'
    assert info['files'][0]['message_count'] == 2 * N
    topics = {t['topic_metadata']['name']: t for t in info['topics_with_message_count']}
    assert set(topics) == {interfaces.JOINT_STATES, interfaces.CLOCK}
    joint = topics[interfaces.JOINT_STATES]
    assert joint['message_count'] == N
    meta = joint['topic_metadata']
    assert meta['type'] == 'sensor_msgs/msg/JointState'
    assert meta['serialization_format'] == 'cdr'
    assert meta['type_description_hash'].startswith('RIHS01_')
    assert len(meta['type_description_hash']) == len('RIHS01_') + 64
    qos = meta['offered_qos_profiles']
    assert isinstance(qos, list) and isinstance(qos[0], dict)
    assert qos[0]['history'] == 'keep_last' and qos[0]['depth'] == 1000
    assert qos[0]['reliability'] == 'reliable' and qos[0]['durability'] == 'volatile'
    # system_default
    assert qos[0]['liveliness'] == qos_profile(interfaces.RELIABLE).liveliness.short_key
    assert set(qos[0]['deadline']) == {'sec', 'nsec'}
    # the type store's hash, that of the installed type description (test_bag_types)
    assert topics[interfaces.CLOCK]['topic_metadata']['type_description_hash'] == \
        'RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564'


def test_mcap_records(bag):
    with open(bag / 'run_bag_0.mcap', 'rb') as stream:
        reader = make_reader(stream, validate_crcs=True)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        assert summary.statistics.message_count == 2 * N
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == {'sensor_msgs/msg/JointState', 'rosgraph_msgs/msg/Clock'}
        assert all(s.encoding == 'ros2msg' for s in schemas.values())
        text = schemas['sensor_msgs/msg/JointState'].data.decode()
        assert '=' * 80 + '\nMSG: std_msgs/Header\n' in text
        assert '=' * 80 + '\nMSG: builtin_interfaces/Time\n' in text
        assert 'MSG: builtin_interfaces/Time\n' in schemas['rosgraph_msgs/msg/Clock'].data.decode()
        for channel in summary.channels.values():
            assert channel.message_encoding == 'cdr'
            assert set(channel.metadata) == {'offered_qos_profiles', 'topic_type_hash'}
            assert isinstance(yaml.safe_load(channel.metadata['offered_qos_profiles']), list)
            assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        records = list(reader.iter_metadata())
        assert [r.name for r in records] == ['rosbag2']
        serialized = yaml.safe_load(records[0].metadata['serialized_metadata'])
        assert serialized['version'] == 9 and serialized['message_count'] == 2 * N
        messages = list(reader.iter_messages())
    assert len(messages) == 2 * N
    for _schema, channel, message in messages:
        i = message.log_time // 1_000_000_000
        offset = 20 if channel.topic == interfaces.JOINT_STATES else 10
        assert message.publish_time == offset + i
        assert message.sequence == i + 1


def _check_joint_state(msg, i):
    expected = _joint_state(i)
    assert list(msg.name) == expected.name
    assert list(msg.position) == list(expected.position)
    assert list(msg.velocity) == list(expected.velocity)
    assert list(msg.effort) == list(expected.effort)
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (i, 500)
    assert msg.header.frame_id == interfaces.PHOBOS_FIXED


def _check(topic, msg, i):
    if topic == interfaces.JOINT_STATES:
        _check_joint_state(msg, i)
    else:
        assert (msg.clock.sec, msg.clock.nanosec) == (i, 250_000_000)


def test_rosbags_anyreader(bag):
    seen = []
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == {
            interfaces.JOINT_STATES: N, interfaces.CLOCK: N}
        qos = {c.topic: c.ext.offered_qos_profiles for c in reader.connections}
        assert qos[interfaces.JOINT_STATES][0].depth == 1000
        for connection, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            _check(connection.topic, msg, timestamp // 1_000_000_000)
            seen.append(connection.topic)
    assert sorted(seen) == sorted([interfaces.JOINT_STATES, interfaces.CLOCK] * N)


def test_mcap_ros2_reader(bag):
    seen = []
    for item in read_ros2_messages(str(bag / 'run_bag_0.mcap')):
        _check(item.channel.topic, item.ros_msg, item.log_time_ns // 1_000_000_000)
        seen.append(item.channel.topic)
    assert len(seen) == 2 * N


def test_package_reader(bag):
    assert topic_counts(bag) == {interfaces.JOINT_STATES: N, interfaces.CLOCK: N}
    rows = list(read_messages(bag, topics=[interfaces.JOINT_STATES]))
    assert len(rows) == N
    for i, (topic, type_name, log_time, publish_time, msg) in enumerate(rows):
        assert (topic, type_name) == (interfaces.JOINT_STATES, 'sensor_msgs/msg/JointState')
        assert (log_time, publish_time) == (i * 1_000_000_000 + 1, 20 + i)
        _check_joint_state(msg, i)
    assert len(list(read_messages(bag))) == 2 * N


def test_definition_text_matches_rosbag2_layout():
    text = message_definition('sensor_msgs/msg/JointState')
    blocks = text.split('\n' + '=' * 80 + '\n')
    assert [b.splitlines()[0] for b in blocks[1:]] == ['MSG: std_msgs/Header',
                                                       'MSG: builtin_interfaces/Time']
    assert 'float64[] position' in blocks[0]


def test_refuses_non_empty_directory(tmp_path):
    (tmp_path / 'old').mkdir()
    (tmp_path / 'old' / 'metadata.yaml').write_text('x')
    with pytest.raises(RecordingError) as error:
        Rosbag2McapWriter(tmp_path / 'old')
    assert isinstance(error.value, ElevatorError)
    (tmp_path / 'empty').mkdir()
    Rosbag2McapWriter(tmp_path / 'empty').close()   # an empty directory is fine


def test_close_twice_and_chunks(tmp_path):
    path = Path(tmp_path) / 'many'
    writer = Rosbag2McapWriter(path, chunk_size=4096)
    writer.add_topic('/big', 'std_msgs/msg/String', [qos_profile(interfaces.LATCHED)])
    from std_msgs.msg import String
    for i in range(200):
        writer.write('/big', serialize_message(String(data='x' * 100 + str(i))), i, i)
    # finished chunks are already in the file before close
    assert (path / 'many_0.mcap').stat().st_size > 4096 * 3
    writer.close()
    writer.close()
    with pytest.raises(RecordingError):
        writer.write('/big', b'', 0, 0)
    info = yaml.safe_load((path / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    qos = info['topics_with_message_count'][0]['topic_metadata']['offered_qos_profiles']
    assert qos[0]['durability'] == 'transient_local' and qos[0]['depth'] == 1
    assert topic_counts(path) == {'/big': 200}
    assert [m.data for *_, m in read_messages(path)][-1] == 'x' * 100 + '199'
