"""The bags' type information from the rosbags type store (bag/types.py).

Hashes equal to the installed ROS type descriptions, rosbag2's schema layout, a user's own type
added from its .msg file.
"""

import json
from pathlib import Path
import sys

from phobos_elevator_ros.bag import types
import pytest

GRAPH_TYPES = ['rosgraph_msgs/msg/Clock', 'sensor_msgs/msg/JointState',
               'geometry_msgs/msg/PoseArray', 'visualization_msgs/msg/MarkerArray',
               'diagnostic_msgs/msg/DiagnosticArray', 'diagnostic_msgs/msg/DiagnosticStatus',
               'trajectory_msgs/msg/JointTrajectory', 'std_msgs/msg/Bool',
               'std_msgs/msg/Header', 'std_msgs/msg/String', 'nav_msgs/msg/Odometry',
               'nav_msgs/msg/Path']


@pytest.mark.parametrize('name', GRAPH_TYPES)
def test_hashes_are_those_of_the_installed_type_descriptions(name):
    pkg, ns, short = name.split('/')
    description = json.loads((Path(sys.prefix) / 'share' / pkg / ns / f'{short}.json')
                             .read_text())
    installed = next(h['hash_string'] for h in description['type_hashes']
                     if h['type_name'] == name)
    assert types.type_hash(name) == installed
    assert types.type_hash(f'{pkg}/{short}') == installed       # the short form too


def test_schema_text_has_rosbag2_s_layout():
    text = types.message_definition('visualization_msgs/msg/MarkerArray')
    blocks = text.split('\n' + '=' * 80 + '\n')
    assert blocks[0].strip() == 'visualization_msgs/Marker[] markers'
    headers = [b.splitlines()[0] for b in blocks[1:]]
    assert headers[0] == 'MSG: visualization_msgs/Marker'
    assert 'MSG: std_msgs/ColorRGBA' in headers and 'MSG: builtin_interfaces/Time' in headers
    assert len(headers) == len(set(headers))                    # each dependency once
    assert 'int32 LINE_STRIP=4' in blocks[1]                    # constants kept


def test_a_users_own_type_comes_from_its_installed_msg_file(tmp_path, monkeypatch):
    share = tmp_path / 'share'
    for pkg, short, text in (('my_probe_msgs', 'Beacon', 'my_probe_msgs/Ping[] pings\n'
                                                         'float64 power_w\n'),
                             ('my_probe_msgs', 'Ping', 'builtin_interfaces/Time stamp\n'
                                                       'uint32 id\n')):
        (share / pkg / 'msg').mkdir(parents=True, exist_ok=True)
        (share / pkg / 'msg' / f'{short}.msg').write_text(text)
    monkeypatch.setattr(types, '_share_dir', lambda pkg: share / pkg)
    text = types.message_definition('my_probe_msgs/msg/Beacon')
    assert 'my_probe_msgs/Ping[] pings' in text and 'MSG: my_probe_msgs/Ping' in text
    assert types.type_hash('my_probe_msgs/msg/Beacon').startswith('RIHS01_')


def test_an_unknown_type_is_refused_by_name():
    with pytest.raises(types.UnknownTypeError, match='no_such_pkg/msg/Thing'):
        types.type_hash('no_such_pkg/Thing')
    with pytest.raises(types.UnknownTypeError, match='not understood'):
        types.full_name('JointState')
