"""The recorder node over real DDS: a subprocess records topics published by this process."""

import os
import signal
import subprocess
import sys
import time

import rclpy
import rclpy.context
import yaml
from builtin_interfaces.msg import Time
from rclpy.executors import SingleThreadedExecutor
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from phobos_elevator_ros import interfaces

LATCHED_TOPIC = '/phobos_test/latched_status'
N_JOINT_STATES = 20
SIM_START_S = 1000
TIMEOUT_S = 10.0


def _wait(executor, condition, timeout=TIMEOUT_S, tick=None):
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline:
            return False
        if tick is not None:
            tick()
        executor.spin_once(timeout_sec=0.01)
    return True


def test_recorder_records_known_and_late_topics(tmp_path):
    bag = tmp_path / 'graph_bag'
    log = open(tmp_path / 'recorder.log', 'w')
    recorder = subprocess.Popen(
        [sys.executable, '-m', 'phobos_elevator_ros.nodes.recorder', '--ros-args',
         '-p', f'bag_path:={bag}', '-p', 'use_sim_time:=true'],
        stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ))
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node('phobos_test_graph_publisher', context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(node)
    sent_clock, sent_joints = [], []
    sim_ns = [SIM_START_S * 1_000_000_000]

    def tick_clock():
        sim_ns[0] += 10_000_000
        msg = Clock(clock=Time(sec=sim_ns[0] // 1_000_000_000, nanosec=sim_ns[0] % 1_000_000_000))
        clock_pub.publish(msg)
        sent_clock.append(sim_ns[0])
        time.sleep(0.005)

    try:
        clock_pub = node.create_publisher(Clock, interfaces.CLOCK, interfaces.CLOCK_QOS)
        joint_pub = node.create_publisher(JointState, interfaces.JOINT_STATES,
                                          interfaces.RELIABLE)
        # the recorder's time source and its recording subscription on /clock; JointState found
        # by discovery (publisher present from the start)
        assert _wait(executor, lambda: clock_pub.get_subscription_count() >= 2 and
                     joint_pub.get_subscription_count() >= 1), 'recorder did not subscribe'
        time.sleep(0.5)     # matched here does not yet mean matched on the recorder's side
        for _ in range(20):          # let the recorder's clock reach sim time
            tick_clock()
        for i in range(N_JOINT_STATES):
            msg = JointState(name=list(interfaces.JOINTS), position=[0.01 * i, 0.0, 5.0, 6.0])
            msg.header.stamp = Time(sec=SIM_START_S, nanosec=i)
            joint_pub.publish(msg)
            sent_joints.append(list(msg.position))
            tick_clock()
        # a latched topic appears later: published once before the recorder can know it
        latched_pub = node.create_publisher(String, LATCHED_TOPIC, interfaces.LATCHED)
        latched_pub.publish(String(data='release armed'))
        assert _wait(executor, lambda: latched_pub.get_subscription_count() >= 1,
                     tick=tick_clock), 'recorder did not discover the latched topic'
        for _ in range(30):          # delivery of the latched sample and the last messages
            tick_clock()
            executor.spin_once(timeout_sec=0.0)
    finally:
        recorder.send_signal(signal.SIGINT)
        try:
            returncode = recorder.wait(timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired:
            recorder.kill()
            returncode = recorder.wait(timeout=TIMEOUT_S)
        log.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
    output = (tmp_path / 'recorder.log').read_text()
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
    assert received[interfaces.JOINT_STATES] == sent_joints
    assert sorted(received[interfaces.CLOCK]) == sent_clock
    # log time is the recorder's sim time
    assert all(SIM_START_S * 10**9 <= t <= sent_clock[-1] for t in joint_log_times)
