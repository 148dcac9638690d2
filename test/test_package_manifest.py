"""package.xml declares exactly what the package's code imports.

The ROS packages by name, the Python libraries by their rosdep keys, and (in one comment) the
pip-only ones.
"""

import ast
from pathlib import Path
import re
import sys
import xml.etree.ElementTree as ET

ROOT = Path(__file__).resolve().parent.parent
ROSDEP = {'yaml': 'python3-yaml'}            # import name -> rosdep key, where they differ
PIP_ONLY = {'mcap', 'rosbags', 'distributed'}    # no rosdep key
NOT_DEPENDENCIES = {'phobos_elevator_ros'} | set(sys.stdlib_module_names)


def imported_top_levels() -> set:
    names = set()
    for path in (ROOT / 'phobos_elevator_ros').rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names.update(a.name.split('.')[0] for a in node.names)
            elif isinstance(node, ast.ImportFrom) and node.level == 0:
                names.add(node.module.split('.')[0])
    return names - NOT_DEPENDENCIES


def test_package_xml_lists_exactly_the_imports():
    root = ET.parse(ROOT / 'package.xml').getroot()
    declared = {e.text for e in root.iter('exec_depend')}
    text = (ROOT / 'package.xml').read_text()
    comment = re.search(r'pip-only[^)]*\):\s*([a-z_ ]+?)\s*-->', text)
    pip_only = set(comment.group(1).split()) if comment else set()
    wanted = set()
    for name in imported_top_levels():
        if name in PIP_ONLY:
            continue
        if name.endswith('_msgs') or name in ('rclpy', 'rcl_interfaces', 'ament_index_python',
                                              'std_srvs', 'builtin_interfaces', 'launch',
                                              'launch_ros'):
            wanted.add(name)
        else:
            wanted.add(ROSDEP.get(name, f'python3-{name}'))
    assert declared == wanted
    assert pip_only == PIP_ONLY & imported_top_levels() == PIP_ONLY
