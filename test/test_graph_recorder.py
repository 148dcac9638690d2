"""The recorder node over real DDS: a subprocess records topics published by this process."""

import signal

from graph_helpers import recorder_process, UserTool
from phobos_elevator_ros import interfaces
from phobos_elevator_ros.nodes import conversions as conv
from phobos_elevator_ros.nodes.qos import qos_profile
from rclpy.duration import Duration
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
import yaml

LATCHED_TOPIC = '/phobos_test/latched_status'
N_JOINT_STATES = 20
SIM_START_S = 1000
PRIMING = [-1.0] * 4           # positions of the joint states sent until the recorder has matched
TIMEOUT_S = 30.0


def test_recorder_records_known_and_late_topics(tmp_path):
    bag = tmp_path / 'graph_bag'
    primed_clock, sent_clock, sent_joints = [], [], []
    sim_ns = [SIM_START_S * 1_000_000_000]

    def tick_clock(sent):
        sim_ns[0] += 10_000_000
        clock_pub.publish(Clock(clock=conv.to_time(sim_ns[0])))
        sent.append(sim_ns[0])

    def joint_state(position):
        msg = JointState(name=list(interfaces.JOINTS), position=position)
        msg.header.stamp = conv.to_time(SIM_START_S * 1_000_000_000)
        return msg

    def prime():
        tick_clock(primed_clock)
        joint_pub.publish(joint_state(PRIMING))

    with recorder_process(bag, 'use_sim_time:=true') as recorder, \
            UserTool('phobos_test_graph_publisher') as tool:
        clock_pub = tool.node.create_publisher(Clock, interfaces.CLOCK,
                                               qos_profile(interfaces.CLOCK_QOS))
        joint_pub = tool.node.create_publisher(JointState, interfaces.JOINT_STATES,
                                               qos_profile(interfaces.RELIABLE))
        # the recorder's subscriptions of both topics (known at its start) have matched these
        # publishers, and its clock reads sim time, once it has written a /clock message and
        # a joint state at a log time from SIM_START_S on
        tool.wait_until_recorded(
            bag / 'graph_bag_0.mcap', prime,
            {interfaces.CLOCK: lambda t, data: True,
             interfaces.JOINT_STATES: lambda t, data: t >= SIM_START_S * 1_000_000_000},
            recorder, TIMEOUT_S)
        # ten /clock messages, well within what the recorder's reader keeps (CLOCK_QOS),
        # so none is lost however late it takes them
        for i in range(N_JOINT_STATES):
            msg = joint_state([0.01 * i, 0.0, 5.0, 6.0])
            msg.header.stamp.nanosec = i
            joint_pub.publish(msg)
            sent_joints.append(list(msg.position))
            if i % 4 == 3:
                tick_clock(sent_clock)
        # a latched topic appears later: published once before the recorder can know it
        latched_pub = tool.node.create_publisher(String, LATCHED_TOPIC,
                                                 qos_profile(interfaces.LATCHED))
        latched_pub.publish(String(data='release armed'))
        tool.wait(lambda: latched_pub.get_subscription_count() >= 1, TIMEOUT_S,
                  'the recorder to discover the latched topic')
        # every message delivered to the recorder's reader before it is stopped
        for pub in (clock_pub, joint_pub, latched_pub):
            assert pub.wait_for_all_acked(Duration(seconds=TIMEOUT_S)), pub.topic_name
        recorder.send_signal(signal.SIGINT)
        returncode = recorder.wait(timeout=TIMEOUT_S)
    output = recorder.log.read_text()
    assert returncode == 0, output

    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    metas = {t['topic_metadata']['name']: t['topic_metadata']
             for t in info['topics_with_message_count']}
    assert '/rosout' not in metas and '/parameter_events' not in metas
    latched_qos = metas[LATCHED_TOPIC]['offered_qos_profiles']
    assert [q['durability'] for q in latched_qos] == ['transient_local'], latched_qos
    assert latched_qos[0]['reliability'] == 'reliable'
    assert metas[interfaces.JOINT_STATES]['type_description_hash'].startswith('RIHS01_')

    received = {interfaces.CLOCK: [], interfaces.JOINT_STATES: [], LATCHED_TOPIC: []}
    joint_log_times = []
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, timestamp, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            if connection.topic == interfaces.CLOCK:
                received[connection.topic].append(msg.clock.sec * 1_000_000_000 +
                                                  msg.clock.nanosec)
            elif connection.topic == interfaces.JOINT_STATES:
                assert list(msg.name) == list(interfaces.JOINTS)
                received[connection.topic].append(list(msg.position))
                joint_log_times.append(timestamp)
            elif connection.topic == LATCHED_TOPIC:
                received[connection.topic].append(msg.data)
    assert received[LATCHED_TOPIC] == ['release armed'], output
    # all that was sent after priming, after some of the priming messages
    joints = received[interfaces.JOINT_STATES]
    n = len(joints) - len(sent_joints)
    assert joints[:n] == [PRIMING] * n and joints[n:] == sent_joints
    clock = sorted(received[interfaces.CLOCK])
    n_clock = len(clock) - len(sent_clock)
    assert clock[n_clock:] == sent_clock and set(clock[:n_clock]) <= set(primed_clock)
    # log time is the recorder's sim time
    assert all(SIM_START_S * 10**9 <= t <= sent_clock[-1] for t in joint_log_times[n:])
