"""The recorder node: records every topic of the graph into a rosbag2 MCAP bag.

Like `ros2 bag record -s mcap --all`: a discovery timer on the steady (wall) clock, every 0.1 s,
subscribes to each new topic that has a publisher, with raw (serialized) subscriptions whose QoS
is adapted to the publishers' offers as rosbag2 does (reliable if all publishers offer reliable,
else best effort; transient local if all offer transient local, else volatile; keep last 1000).
Topics given to the constructor are subscribed at once, so their first messages are not lost to
discovery. Not recorded: /rosout and /parameter_events, and hidden topics (a name part starting
with `_`, as rosbag2 by default), which includes action and service-event topics.

Every message is stamped log_time = publish_time = the node's clock at reception (sim time with
use_sim_time: 0 until the first /clock arrives), as rosbag2 did before it read send_timestamp
from the message info: the EventsExecutor the graph spins on cannot deliver message infos.

The open chunk is closed and flushed to the file every FLUSH_PERIOD_S of wall time (by the
discovery timer and by the writes themselves), so a recorder killed by SIGKILL loses at most the
last FLUSH_PERIOD_S of messages: `phobos-elevator recover BAG` rebuilds a bag from the rest.
If the bag's file system gets below `min_free_bytes` free (default one chunk and 256 KiB) or a
write fails, the recorder logs an error, stops recording and closes what it has (`failure` holds
the reason; as a process it then exits with status 1).

As a process (`main`) it stops on SIGINT or SIGTERM: it takes the messages already delivered,
closes the bag, logs it, then shuts down.
"""

import functools
import signal
import sys
import time

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
import rclpy.signals

from .qos import known_topics, message_class, type_name_of
from .runner import BAD_INPUT, make_executor, refused
from .. import interfaces
from ..bag.writer import CHUNK_SIZE, RecordingError, Rosbag2McapWriter

EXCLUDED_TOPICS = frozenset({'/rosout', '/parameter_events'})
DISCOVERY_PERIOD_S = 0.1
FLUSH_PERIOD_S = 2.0
DEPTH = 1000
MIN_FREE_BYTES = CHUNK_SIZE + 256 * 1024


def adapted_qos(offers) -> QoSProfile:
    """Return a subscription QoS compatible with every offered profile (rosbag2's rule)."""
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
        super().__init__(interfaces.RECORDER_NODE, **node_kwargs)
        path = self.declare_parameter('bag_path', bag_path).value
        min_free = self.declare_parameter('min_free_bytes', MIN_FREE_BYTES).value
        if not path:
            path = time.strftime('rosbag2_%Y_%m_%d-%H_%M_%S')
        self.bag = Rosbag2McapWriter(path, flush_period_s=FLUSH_PERIOD_S,
                                     min_free_bytes=min_free)
        self._subscriptions_by_topic = {}   # topic -> (subscription, type name, qos, n_pubs)
        self._live = {}                     # topic -> key of the subscription that records it
        self._retired = []                  # subscriptions replaced by one of matching QoS
        self._failed = set()
        self._stopped = False
        self.failure = None                 # why recording stopped early, or None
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
        key = len(self._retired) + len(self._subscriptions_by_topic) + 1
        callback = functools.partial(self._on_message, topic, type_name, key)
        sub = self.create_subscription(msg_type, topic, callback, qos, raw=True)
        # -1 publishers: the next discovery pass checks the offers of those already there
        self._subscriptions_by_topic[topic] = (sub, type_name, qos, -1)
        self._live[topic] = key

    def _ensure_channel(self, topic, type_name):
        """Create the bag channel with the offered QoS and type hash of the publishers."""
        if self.bag.has_topic(topic):
            return
        infos = self.get_publishers_info_by_topic(topic)
        hashes = [str(i.topic_type_hash) for i in infos if i.topic_type_hash.version > 0]
        self.bag.add_topic(topic, type_name, [i.qos_profile for i in infos],
                           hashes[0] if hashes else '')

    def _on_message(self, topic, type_name, key, raw, info=None):
        if self._stopped or self._live.get(topic) != key:
            return                  # stopped, or a retired subscription of the topic
        log_time = self.get_clock().now().nanoseconds
        publish_time = info.get('source_timestamp', log_time) if isinstance(info, dict) \
            else log_time
        try:
            self._ensure_channel(topic, type_name)
            self.bag.write(topic, raw, log_time, publish_time)
        except (RecordingError, OSError) as error:
            self._fail(error)

    def _fail(self, error):
        """Stop recording after a write failed or the disk is nearly full; keep what is in."""
        self.failure = f'{type(error).__name__}: {error}'
        self.get_logger().error(f'recording stopped: {self.failure}')
        try:
            self.stop()
        except (RecordingError, OSError) as close_error:
            self.get_logger().error(f'bag {self.bag.path} could not be closed: {close_error}; '
                                    f'run `phobos-elevator recover {self.bag.path}`')

    def _discover(self):
        if self._stopped:
            return
        self._ticks += 1
        if self._ticks % round(FLUSH_PERIOD_S / DISCOVERY_PERIOD_S) == 0:
            try:
                self.bag.flush()
            except (RecordingError, OSError) as error:
                self._fail(error)
                return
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
        weaker = []
        if qos.reliability == ReliabilityPolicy.RELIABLE and any(
                q.reliability == ReliabilityPolicy.BEST_EFFORT for q in offers):
            weaker.append('best effort')
        if qos.durability == DurabilityPolicy.TRANSIENT_LOCAL and any(
                q.durability == DurabilityPolicy.VOLATILE for q in offers):
            weaker.append('volatile')       # a user's plain `ros2 topic pub` of a latched topic
        if weaker:
            self.get_logger().warning(f'{topic}: a publisher offers {" and ".join(weaker)}; '
                                      'resubscribing to match it')
            # the old subscription is retired, not destroyed: the executor may still hold an
            # event of it (destroying it then raises InvalidHandle in the spin)
            self._retired.append(sub)
            qos = adapted_qos(offers)
            self._subscribe(topic, type_name, sub.msg_type, qos)

    def stop(self) -> None:
        """Stop recording and close the bag (idempotent)."""
        if not self._stopped:
            self._stopped = True
            broken = self.bag.broken
            self.bag.close()
            text = (f'bag closed: {self.bag.path} ({self.bag.message_count()} messages)'
                    if broken is None else
                    f'bag {self.bag.path} cut back to its last whole chunk after: {broken}; '
                    f'run `phobos-elevator recover {self.bag.path}`')
            if self.context.ok():
                self.get_logger().info(text)
            else:                 # rosout is gone with the context
                print(f'[{interfaces.RECORDER_NODE}] {text}', file=sys.stderr)

    def destroy_node(self):
        self.stop()
        return super().destroy_node()


def main(args=None, topics=None):
    """Record until SIGINT/SIGTERM, then close the bag (the entry point).

    The graph's own topics
    (`interfaces.TOPICS`) are subscribed at start, so that a short-lived stream (a probe's
    flight can take 0.1 s of wall time) is not lost to discovery; any other is discovered.

    rclpy's own signal handlers are not installed (they would shut the context down under a
    running callback); the first SIGINT/SIGTERM ends the spin loop, the messages already
    delivered are taken, the bag closed and logged, then rclpy shut down. Exit status 0, 1 if
    recording failed, 2 if the recorder could not start (one line: a bag_path that is not a new
    or empty directory, a bad parameter).
    """
    stop = []
    previous = {sig: signal.signal(sig, lambda signum, frame: stop.append(signum))
                for sig in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(args=args, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = None
    executor = make_executor()
    try:
        try:
            node = BagRecorder(known_topics() if topics is None else topics)
        except BAD_INPUT as exc:
            return refused(BagRecorder.__name__, exc)
        executor.add_node(node)
        while not stop and node.failure is None and rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
        _drain(executor, node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.stop()
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown()
        if rclpy.ok():
            rclpy.shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 1 if node is not None and node.failure else 0


def _drain(executor, node, quiet_s=0.2, max_s=2.0):
    """Take the messages already delivered: spin until nothing came for quiet_s."""
    now = time.monotonic()
    end, last_change, last = now + max_s, now, node.bag.message_count()
    while (node.failure is None and not node._stopped and now < end and
           now - last_change < quiet_s):
        executor.spin_once(timeout_sec=0.02)
        now = time.monotonic()
        if node.bag.message_count() != last:
            last, last_change = node.bag.message_count(), now


if __name__ == '__main__':
    sys.exit(main())
