"""The recorder node: records every topic of the graph into a rosbag2 MCAP bag.

Like `ros2 bag record -s mcap --all`: a discovery timer on the steady (wall) clock, every 0.1 s,
subscribes to each new topic that has a publisher, with raw (serialized) subscriptions whose QoS
is adapted to the publishers' offers as rosbag2 does (reliable if all publishers offer reliable,
else best effort; transient local if all offer transient local, else volatile; keep last 1000).
Topics given to the constructor are subscribed at once, so their first messages are not lost to
discovery. Not recorded: /rosout and /parameter_events, and hidden topics (a name part starting
with `_`, as rosbag2 by default), which includes action and service-event topics.

Every message is stamped log_time = the node's clock at reception (sim time with
use_sim_time: 0 until the first /clock arrives) and publish_time = the middleware's source
timestamp from the message info (the publisher's wall clock, as rosbag2's send_timestamp).
"""

import functools
import importlib
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

from phobos_elevator_ros import interfaces
from phobos_elevator_ros.bag.writer import Rosbag2McapWriter

EXCLUDED_TOPICS = frozenset({'/rosout', '/parameter_events'})
DISCOVERY_PERIOD_S = 0.1
FLUSH_PERIOD_S = 2.0
DEPTH = 1000


def message_class(type_name: str):
    """The Python class of `pkg/msg/Type`."""
    pkg, ns, name = type_name.split('/')
    return getattr(importlib.import_module(f'{pkg}.{ns}'), name)


def type_name_of(msg_type) -> str:
    """`pkg/msg/Type` of a generated message class."""
    pkg, ns = msg_type.__module__.split('.')[:2]
    return f'{pkg}/{ns}/{msg_type.__name__}'


def adapted_qos(offers) -> QoSProfile:
    """A subscription QoS compatible with every offered profile (rosbag2's rule)."""
    offers = list(offers)
    reliable = bool(offers) and all(
        q.reliability == ReliabilityPolicy.RELIABLE for q in offers)
    latched = bool(offers) and all(
        q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


def _hidden(topic: str) -> bool:
    return any(part.startswith('_') for part in topic.split('/'))


class BagRecorder(Node):
    """Records the graph into the bag at parameter `bag_path` (a new or empty directory).

    topics: {name: message class, or (message class, subscription QoSProfile)} subscribed at
    start; without a QoS the subscription is reliable, volatile, keep last 1000 (adapted to the
    publishers if some already exist; downgraded to best effort if a best-effort publisher
    appears).
    """

    def __init__(self, topics=None, bag_path: str = '', **node_kwargs):
        super().__init__('recorder', **node_kwargs)
        path = self.declare_parameter('bag_path', bag_path).value
        if not path:
            path = time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        self.bag = Rosbag2McapWriter(path)
        self._subscriptions_by_topic = {}   # topic -> (subscription, type name, qos, n_pubs)
        self._failed = set()
        self._stopped = False
        self._ticks = 0
        for topic, spec in (topics or {}).items():
            msg_type, qos = spec if isinstance(spec, tuple) else (spec, None)
            if qos is None:
                offers = [i.qos_profile for i in self.get_publishers_info_by_topic(topic)]
                qos = adapted_qos(offers) if offers else QoSProfile(
                    history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
                    reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE)
            self._subscribe(topic, type_name_of(msg_type), msg_type, qos)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(DISCOVERY_PERIOD_S, self._discover, clock=self._steady)
        self.get_logger().info(f'recording to {self.bag.path}')
        self._discover()

    def _subscribe(self, topic, type_name, msg_type, qos):
        callback = functools.partial(self._on_message, topic, type_name)
        sub = self.create_subscription(msg_type, topic, callback, qos, raw=True)
        self._subscriptions_by_topic[topic] = (sub, type_name, qos, self.count_publishers(topic))

    def _ensure_channel(self, topic, type_name):
        """Create the bag channel with the offered QoS and type hash of the publishers."""
        if topic in self.bag.topics:
            return
        infos = self.get_publishers_info_by_topic(topic)
        hashes = [str(i.topic_type_hash) for i in infos if i.topic_type_hash.version > 0]
        self.bag.add_topic(topic, type_name, [i.qos_profile for i in infos],
                           hashes[0] if hashes else '')

    def _on_message(self, topic, type_name, raw, info):
        if self._stopped:
            return
        self._ensure_channel(topic, type_name)
        log_time = self.get_clock().now().nanoseconds
        publish_time = info.get('source_timestamp', log_time) if isinstance(info, dict) \
            else log_time
        self.bag.write(topic, raw, log_time, publish_time)

    def _discover(self):
        if self._stopped:
            return
        self._ticks += 1
        if self._ticks % round(FLUSH_PERIOD_S / DISCOVERY_PERIOD_S) == 0:
            self.bag.flush()
        for topic, types in self.get_topic_names_and_types():
            if topic in EXCLUDED_TOPICS or _hidden(topic) or topic in self._failed:
                continue
            known = self._subscriptions_by_topic.get(topic)
            if known is not None:
                self._check_publishers(topic, *known)
                continue
            if self.count_publishers(topic) == 0:
                continue   # wait for a publisher: its offer decides the QoS (transient local)
            if len(types) > 1:
                self.get_logger().warning(
                    f'{topic} has several types {types}; recording {types[0]}')
            try:
                msg_type = message_class(types[0])
            except (ImportError, AttributeError, ValueError) as error:
                self.get_logger().error(f'not recording {topic}: type {types[0]}: {error}')
                self._failed.add(topic)
                continue
            infos = self.get_publishers_info_by_topic(topic)
            self._subscribe(topic, types[0], msg_type, adapted_qos(i.qos_profile for i in infos))
            self._ensure_channel(topic, types[0])
            self.get_logger().info(f'recording {topic} ({types[0]})')

    def _check_publishers(self, topic, sub, type_name, qos, n_publishers):
        """On a change of publishers: create the channel; fall back to best effort if needed."""
        count = self.count_publishers(topic)
        if count == n_publishers:
            return
        self._subscriptions_by_topic[topic] = (sub, type_name, qos, count)
        if count == 0:
            return
        self._ensure_channel(topic, type_name)
        offers = [i.qos_profile for i in self.get_publishers_info_by_topic(topic)]
        if qos.reliability == ReliabilityPolicy.RELIABLE and any(
                q.reliability == ReliabilityPolicy.BEST_EFFORT for q in offers):
            self.get_logger().warning(f'{topic}: a publisher offers best effort; '
                                   'resubscribing best effort')
            self.destroy_subscription(sub)
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
                             reliability=ReliabilityPolicy.BEST_EFFORT,
                             durability=DurabilityPolicy.VOLATILE)
            self._subscribe(topic, type_name, sub.msg_type, qos)

    def stop(self) -> None:
        """Stop recording and close the bag (idempotent)."""
        if not self._stopped:
            self._stopped = True
            self.bag.close()
            self.get_logger().info(
                f'bag closed: {self.bag.path} ({self.bag.message_count()} messages)')

    def destroy_node(self):
        self.stop()
        return super().destroy_node()


def main(args=None, topics=None):
    """Entry point: record until SIGINT/SIGTERM, then close the bag. /clock is known at start."""
    from rosgraph_msgs.msg import Clock as ClockMsg
    rclpy.init(args=args)
    node = None
    try:
        node = BagRecorder({interfaces.CLOCK: ClockMsg} if topics is None else topics)
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == '__main__':
    main()
