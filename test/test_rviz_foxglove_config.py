"""config/elevator.rviz and config/elevator.foxglove.json against the topic contract.

Every topic either file names is in `interfaces.TOPICS` and in docs/topics.md, with the message
type its display or panel reads; every frame is one of the contract's frames; every message
field a plot reads exists in its type (the rosbags type store of Jazzy), an array index within
the documented joints; every marker namespace is one of docs/topics.md's marker table. A renamed
topic, field or namespace breaks this test, not a user's screen.
"""

import json
from pathlib import Path
import re

from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.bag.types import typestore
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
RVIZ = ROOT / 'config' / 'elevator.rviz'
FOXGLOVE = ROOT / 'config' / 'elevator.foxglove.json'
FRAMES = {ifc.PHOBOS_FIXED, ifc.MARS_INERTIAL, ifc.PROBE_FRAME, *ifc.MASS_FRAMES}
# the type each display or panel reads
RVIZ_TYPES = {'rviz_default_plugins/MarkerArray': 'visualization_msgs/msg/MarkerArray',
              'rviz_default_plugins/PoseArray': 'geometry_msgs/msg/PoseArray'}
FOXGLOVE_TYPES = {'3D': ('visualization_msgs/msg/MarkerArray', 'geometry_msgs/msg/PoseArray'),
                  'DiagnosticSummary': ('diagnostic_msgs/msg/DiagnosticArray',),
                  'RawMessages': None}
# a plot's message path: /topic.field[index]
PLOT_PATH = re.compile(r'^(?P<topic>/[\w/]+)\.(?P<field>\w+)\[(?P<index>\d+)\]$')


def documented():
    """({topic: type} of docs/topics.md's topic table, {marker namespaces of its table})."""
    text = (ROOT / 'docs' / 'topics.md').read_text()
    topics = {m['topic']: f'{m["pkg"]}/msg/{m["name"]}' for m in re.finditer(
        r'^\| `(?P<topic>/[^`]+)` \| (?P<pkg>\w+)/(?P<name>\w+) \|', text, re.M)}
    namespaces = set(re.findall(r'^\| `(\w+)` [\d, ]+\|', text, re.M))
    return topics, namespaces


def check_topic(topic: str, types) -> None:
    """Assert the topic is in the contract and the docs, with one of `types` (None: any)."""
    doc_topics, _ = documented()
    assert topic in ifc.TOPICS, f'{topic} is not in interfaces.TOPICS'
    assert doc_topics.get(topic) == ifc.TOPICS[topic].type, f'{topic} in docs/topics.md'
    if types is not None:
        assert ifc.TOPICS[topic].type in types, (topic, ifc.TOPICS[topic].type, types)


def test_the_docs_table_is_read():
    # the parser of docs/topics.md finds the tables this test relies on
    topics, namespaces = documented()
    assert ifc.MARKERS in topics and len(topics) >= 10
    assert {'tether', 'masses', 'phobos'} <= namespaces


def test_rviz_config_names_only_the_contract_s_topics_frames_and_namespaces():
    config = yaml.safe_load(RVIZ.read_text())['Visualization Manager']
    assert config['Global Options']['Fixed Frame'] == ifc.PHOBOS_FIXED
    assert config['Views']['Current']['Target Frame'] in FRAMES
    displays = config['Displays']
    topics = []
    for display in displays:
        topic = display['Topic']['Value']
        check_topic(topic, (RVIZ_TYPES[display['Class']],))
        qos = ifc.TOPICS[topic].qos
        # a display's QoS must match the publisher's offer
        assert display['Topic']['Reliability Policy'] == ('Reliable' if qos.reliable
                                                          else 'Best Effort')
        assert display['Topic']['Durability Policy'] == ('Transient Local' if
                                                         qos.transient_local else 'Volatile')
        topics.append(topic)
    assert ifc.MARKERS in topics
    marker_display = next(d for d in displays if d['Topic']['Value'] == ifc.MARKERS)
    assert marker_display['Enabled'] is True
    _, namespaces = documented()
    assert set(marker_display['Namespaces']) == namespaces


def test_foxglove_layout_names_only_the_contract_s_topics_fields_and_frames():
    layout = json.loads(FOXGLOVE.read_text())
    panels = layout['configById']
    kinds = {key.split('!')[0] for key in panels}
    assert kinds == {'3D', 'Plot', 'DiagnosticSummary', 'RawMessages'}
    plotted = set()
    for key, config in panels.items():
        kind = key.split('!')[0]
        if kind == '3D':
            assert config['followTf'] == ifc.PHOBOS_FIXED
            assert config['topics'][ifc.MARKERS]['visible'] is True
            for topic in config['topics']:
                check_topic(topic, FOXGLOVE_TYPES[kind])
        elif kind == 'Plot':
            for path in config['paths']:
                match = PLOT_PATH.match(path['value'])
                assert match, path['value']
                check_topic(match['topic'], ('sensor_msgs/msg/JointState',))
                fields = dict(typestore().fielddefs[ifc.TOPICS[match['topic']].type][1])
                assert match['field'] in fields, path['value']
                joint = ifc.JOINTS[int(match['index'])]     # an index within the joints
                assert path['label'].startswith(joint.split('_')[0]), (path, joint)
                assert path['timestampMethod'] == 'headerStamp'     # sim time
                plotted.add((match['field'], joint))
        else:
            check_topic(config.get('topicToRender') or config['topicPath'],
                        FOXGLOVE_TYPES[kind])
    # both tether angles and both tensions (effort of the length joints)
    assert plotted == {('position', ifc.TETHER1_ANGLE), ('position', ifc.TETHER2_ANGLE),
                       ('effort', ifc.TETHER1_LENGTH), ('effort', ifc.TETHER2_LENGTH)}
    # every panel of configById is placed in the layout, and only those
    placed = re.findall(r'"(\w+![\w-]+)"', json.dumps(layout['layout']))
    assert sorted(placed) == sorted(panels)


@pytest.mark.parametrize('path', [RVIZ, FOXGLOVE], ids=lambda p: p.name)
def test_config_files_are_installed_beside_the_scenarios(path):
    # setup.py installs config/* to share/phobos_elevator_ros/config (colcon, make install)
    import runpy
    import sys
    sys.path.insert(0, str(ROOT / 'tools'))
    try:
        dist = runpy.run_path(str(ROOT / 'tools' / 'ament_install.py'))['read_setup']()
    finally:
        sys.path.remove(str(ROOT / 'tools'))
    folders = dict(dist.data_files)
    assert f'config/{path.name}' in folders['share/phobos_elevator_ros/config']
