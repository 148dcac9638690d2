"""The topic contract (`interfaces`) in rclpy's terms: QoS profiles and message classes."""

import functools
import importlib

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from .. import interfaces as ifc


@functools.cache
def qos_profile(qos: ifc.Qos) -> QoSProfile:
    """Return the rclpy QoSProfile of a contract `interfaces.Qos` (one per distinct value)."""
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=qos.depth,
        reliability=ReliabilityPolicy.RELIABLE if qos.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if qos.transient_local
                    else DurabilityPolicy.VOLATILE))


@functools.cache
def message_class(type_name: str):
    """Return the Python message class of `pkg/msg/Type` (or `pkg/Type`, as `ros2 topic` accepts).

    Raises ValueError for a name of another shape, ImportError or AttributeError for a type
    that is not installed.
    """
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f'type name not understood: {type_name!r} (allowed: pkg/msg/Type)')
    return getattr(importlib.import_module(f'{parts[0]}.{parts[1]}'), parts[2])


def type_name_of(msg_type) -> str:
    """`pkg/msg/Type` of a generated message class."""
    pkg, ns = msg_type.__module__.split('.')[:2]
    return f'{pkg}/{ns}/{msg_type.__name__}'


def known_topics() -> dict:
    """Return every topic of the contract (`interfaces.TOPICS`).

    As {name: (message class, QoSProfile)}, as the recorder subscribes to them from its start.
    """
    return {name: (message_class(t.type), qos_profile(t.qos)) for name, t in ifc.TOPICS.items()}
