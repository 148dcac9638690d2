"""The bags' message types, from the rosbags type store of ROS 2 Jazzy.

The `ros2msg` schema text (the definition with its dependencies, as rosbag2 stores it), the RIHS01
type hash and CDR decoding. A type the store lacks (a user's own message recorded from the graph)
is added from its installed `.msg` file, parsed by rosbags, with the types it uses.
"""

from functools import cache
import os
from pathlib import Path
import sys

from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from rosbags.typesys.base import Nodetype

from ..core.errors import ElevatorError


class UnknownTypeError(ElevatorError):
    """A message type neither in the type store nor installed as a .msg file."""


@cache
def typestore():
    """Return the Jazzy type store, extended by `full_name` with what it lacks."""
    return get_typestore(Stores.ROS2_JAZZY)


def full_name(type_name: str) -> str:
    """'pkg/msg/Name' for 'pkg/Name' or 'pkg/msg/Name'; the type registered in the store."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts.insert(1, 'msg')
    if len(parts) != 3 or not all(parts):
        raise UnknownTypeError(f'type name not understood: {type_name!r}')
    name = '/'.join(parts)
    _register(name)
    return name


def _share_dir(package: str) -> Path:
    if os.environ.get('AMENT_PREFIX_PATH'):
        from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
        try:
            return Path(get_package_share_directory(package))
        except PackageNotFoundError:
            pass
    return Path(sys.prefix) / 'share' / package


def _register(name: str) -> None:
    store = typestore()
    if name in store.types:
        return
    pkg, ns, short = name.split('/')
    path = _share_dir(pkg) / ns / f'{short}.msg'
    try:
        text = path.read_text()
    except OSError:
        raise UnknownTypeError(f'{name}: not in the ROS 2 Jazzy type store and no {path}') \
            from None
    found = get_types_from_msg(text, name)
    store.register(found)
    for _, fields in found.values():
        for _, (kind, detail) in fields:
            ref = detail if kind == Nodetype.NAME else (
                detail[0][1] if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE)
                and detail[0][0] == Nodetype.NAME else None)
            if ref is not None:
                _register(ref)


def message_definition(type_name: str) -> str:
    """Return the `ros2msg` schema text of a type: its definition, then each dependency's."""
    return typestore().generate_msgdef(full_name(type_name), ros_version=2)[0]


def type_hash(type_name: str) -> str:
    """Return the RIHS01 type description hash of a type."""
    return typestore().hash_rihs01(full_name(type_name))
