"""The topic contract: plain data without rclpy (`interfaces`) and its rclpy form (`nodes.qos`)."""

from pathlib import Path
import re

from package_helpers import run_without_rclpy
from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.nodes.qos import known_topics, message_class, qos_profile, type_name_of
import pytest
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

DOC = Path(__file__).resolve().parents[1] / 'docs' / 'topics.md'


def test_the_contract_imports_where_rclpy_is_absent():
    code = ('from phobos_elevator_ros import interfaces\n'
            'msgs = sorted(m for m in sys.modules if m.endswith("_msgs"))\n'
            'print(len(interfaces.TOPICS), msgs)\n')
    out = run_without_rclpy(code, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == [str(len(ifc.TOPICS)), '[]']


def test_a_qos_becomes_the_rclpy_profile_it_describes_once_per_value():
    latched = qos_profile(ifc.Qos(depth=1, transient_local=True))
    assert latched == QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                                 reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
    assert latched is qos_profile(ifc.LATCHED)
    best_effort = qos_profile(ifc.Qos(depth=5, reliable=False))
    assert (best_effort.depth, best_effort.reliability, best_effort.durability) == (
        5, ReliabilityPolicy.BEST_EFFORT, DurabilityPolicy.VOLATILE)
    assert qos_profile(ifc.RELIABLE).depth == 1000


def test_every_topic_of_the_contract_has_its_message_class_and_profile():
    known = known_topics()
    assert set(known) == set(ifc.TOPICS)
    for name, (msg_type, profile) in known.items():
        assert type_name_of(msg_type) == ifc.TOPICS[name].type, name
        assert profile is qos_profile(ifc.TOPICS[name].qos), name


def test_message_class_takes_both_spellings_and_refuses_other_shapes():
    assert message_class('std_msgs/String') is message_class('std_msgs/msg/String')
    with pytest.raises(ValueError, match='pkg/msg/Type'):
        message_class('std_msgs/msg/deep/String')
    with pytest.raises(ImportError):
        message_class('no_such_msgs/msg/Thing')
    with pytest.raises(AttributeError):
        message_class('std_msgs/msg/NoSuchType')


def test_the_documented_table_states_each_topic_s_type_and_qos():
    rows = re.findall(r'^\| `(/[^`]+)` \| ([\w/]+) \| ([^|]+) \|', DOC.read_text(), re.M)
    documented = {topic: (kind, qos.strip()) for topic, kind, qos in rows}
    assert set(documented) == set(ifc.TOPICS)
    for topic, (kind, qos) in documented.items():
        contract = ifc.TOPICS[topic]
        reliability = 'reliable' if contract.qos.reliable else 'best effort'
        history = ('transient local' if contract.qos.transient_local
                   else f'keep last {contract.qos.depth}')
        assert (kind, qos) == (contract.type.replace('/msg/', '/'),
                               f'{reliability}, {history}'), topic
