"""Replay a rosbag2 MCAP bag over ROS 2 with its recorded timing, as `ros2 bag play` does.

The bag is opened by `layout.open_bag` (a folder with metadata.yaml, or one .mcap file), which
reads it whole and checks every chunk against its CRC before anything is published. The
messages are read as raw CDR bytes with the mcap library (in log-time order, file after
file as metadata.yaml lists them) and published unchanged: rclpy 7.1's ``Publisher.publish()``
takes ``bytes`` and hands them to ``publish_raw`` -- no decode/encode round trip.

- One publisher per topic, of the message class named by the bag (``pkg/msg/Type`` imported
  from ``pkg.msg``), with the QoS the bag recorded in the channel's ``offered_qos_profiles``
  (history, depth, reliability, durability; several differing offers fall back to best effort
  / volatile, as rosbag2's player does). A transient-local topic gets a transient-local
  publisher, so late subscribers still receive its last sample(s).
- Timing: message i is published at wall time ``start + (log_time_i - bag_start) / rate``
  (``time.monotonic``, slept in steps of at most 5 ms), ``bag_start`` being the earliest log
  time of the bag (of every topic, also with ``topics``), so a filtered replay keeps its place
  on the bag's timeline, as ``ros2 bag play --topics`` does.
- ``clock=True``: ``/clock`` (rosgraph_msgs/Clock) is published at ``clock_rate`` Hz of wall
  time (40 Hz, the ``ros2 bag play --clock`` default) with the bag time of the replay position,
  ``bag_start + elapsed_wall * rate``, with rclcpp's ClockQoS (best effort, keep last 1) as
  rosbag2's player uses; it matches best-effort subscribers such as rclpy's time source.
  Recorded ``/clock`` messages are then skipped (one clock source only); without ``clock``
  they are replayed like any other topic.
- Start: with ``wait_for_subscribers`` N > 0, playback starts once N nodes have a reader on
  a replayed topic (ROS graph information) and every publisher has matched each discovered
  reader its QoS can reach (``nodes.readiness.missing_readers``; discovery and matching arrive
  separately), so that readers started before the replay receive its first message. After
  ``wait_timeout`` seconds of wall time without that, ReplayTimeoutError says what was
  missing. With N = 0 playback starts at once, as ``ros2 bag play`` does: a reader that
  discovers the replay later misses what was sent before (a transient-local topic's last
  samples excepted). At the end, reliable publishers get up to 1 s to have their samples
  acknowledged.
"""

from functools import partial
import sys
import time
from typing import Dict, Iterable, Iterator, Optional, Tuple

import yaml

from ..bag.layout import Bag, open_bag
from ..core.errors import ConfigurationError, ElevatorError

CLOCK_TOPIC = '/clock'
_STEP_S = 0.005           # longest single sleep while waiting for the next message or readers
_ACK_TIMEOUT_S = 1.0      # at the end: time given to reliable publishers to be acknowledged


class ReplayTimeoutError(ElevatorError):
    """The readers a replay was told to wait for did not come in time (exit status 1)."""


def _enum_from(enum_cls, value, default):
    if value is None or value == '':
        return default
    if isinstance(value, int):
        return enum_cls(value)
    return enum_cls.get_from_short_key(str(value).lower())


def qos_from_offers(offers_yaml):
    """Return the publisher QoSProfile for a channel's ``offered_qos_profiles`` (YAML or list)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    offers = yaml.safe_load(offers_yaml) if isinstance(offers_yaml, str) else offers_yaml
    offers = [o for o in (offers or []) if isinstance(o, dict)]
    if not offers:
        return QoSProfile(depth=10)        # rosbag2's default: reliable, volatile, keep last 10
    reliabilities = {_enum_from(ReliabilityPolicy, o.get('reliability'),
                                ReliabilityPolicy.RELIABLE) for o in offers}
    durabilities = {_enum_from(DurabilityPolicy, o.get('durability'),
                               DurabilityPolicy.VOLATILE) for o in offers}
    first = offers[0]
    history = _enum_from(HistoryPolicy, first.get('history'), HistoryPolicy.KEEP_LAST)
    if history not in (HistoryPolicy.KEEP_LAST, HistoryPolicy.KEEP_ALL):
        history = HistoryPolicy.KEEP_LAST
    depth = int(first.get('depth') or 0)
    if history == HistoryPolicy.KEEP_LAST and depth <= 0:
        depth = 10
    return QoSProfile(
        history=history, depth=depth,
        reliability=(reliabilities.pop() if len(reliabilities) == 1
                     else ReliabilityPolicy.BEST_EFFORT),
        durability=(durabilities.pop() if len(durabilities) == 1
                    else DurabilityPolicy.VOLATILE))


def clock_qos():
    """Rclcpp's ClockQoS (as rosbag2's player publishes /clock): best effort, keep last 1."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                      reliability=ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.VOLATILE)


def iter_raw_messages(bag: Bag, topics: Optional[Iterable[str]] = None
                      ) -> Iterator[Tuple[str, int, bytes]]:
    """Yield (topic, log_time_ns, raw CDR bytes) in log-time order, file after file."""
    for channel, message in bag.messages(topics):
        yield channel.topic, message.log_time, bytes(message.data)


def _validate(name, value, minimum):
    value = float(value)
    if not value > minimum:            # NaN too
        raise ConfigurationError(name, value, f'must be > {minimum}')
    return value


def waiting_for(node, publishers, wanted: int) -> Optional[str]:
    """Return None when playback may start, else what is still missing.

    Playback may start once `wanted` nodes besides `node` read one of the publishers' topics
    (ROS graph information) and each publisher has matched every discovered reader its QoS
    can reach.
    """
    from .readiness import missing_readers
    own = (node.get_namespace(), node.get_name())
    readers = {(info.node_namespace, info.node_name) for publisher in publishers
               for info in node.get_subscriptions_info_by_topic(publisher.topic_name)}
    found = len(readers - {own})
    if found < wanted:
        return f'{found} of {wanted} nodes read the replayed topics'
    for publisher in publishers:
        missing = missing_readers(node, publisher)
        if missing is not None:
            return missing
    return None


class _Player:
    """The publishing loop; spins `executor` (if any) while it waits."""

    def __init__(self, node, executor, publishers, rate, clock_pub, clock_rate, bag_start):
        self.node = node
        self.executor = executor
        self.publishers = publishers
        self.rate = rate
        self.clock_pub = clock_pub
        self.clock_period = 1.0 / clock_rate if clock_pub is not None else None
        self.bag_start = bag_start
        self.counts: Dict[str, int] = {}
        self.start = None
        self.next_tick = None

    def _ok(self) -> bool:
        return self.node.context.ok()

    def _clock_tick(self, now):
        from builtin_interfaces.msg import Time
        from rosgraph_msgs.msg import Clock
        if now < self.next_tick:
            return
        bag_ns = self.bag_start + int(round((now - self.start) * self.rate * 1e9))
        self.clock_pub.publish(Clock(clock=Time(sec=bag_ns // 1_000_000_000,
                                                nanosec=bag_ns % 1_000_000_000)))
        self.counts[CLOCK_TOPIC] = self.counts.get(CLOCK_TOPIC, 0) + 1
        # the next tick on the 1/clock_rate grid; late ticks are dropped, not bunched
        missed = int((now - self.next_tick) / self.clock_period)
        self.next_tick += (missed + 1) * self.clock_period

    def wait_until(self, target) -> bool:
        """Wait (publishing /clock, spinning) until wall time target; False if shut down."""
        while self._ok():
            now = time.monotonic()
            if self.clock_pub is not None:
                self._clock_tick(now)
            remaining = target - now
            if remaining <= 0:
                return True
            step = min(remaining, _STEP_S)
            if self.clock_pub is not None:
                step = min(step, max(self.next_tick - now, 0.0))
            if self.executor is not None:
                self.executor.spin_once(timeout_sec=0.0)
                step = min(step, max(target - time.monotonic(), 0.0))
            if step > 0:
                time.sleep(step)
        return False

    def wait_for_readers(self, wanted: int, timeout: float) -> bool:
        """Wait (spinning) until `waiting_for` is None.

        Return False if shut down first; raise ReplayTimeoutError after `timeout` seconds of
        wall time.
        """
        publishers = list(self.publishers.values())
        if self.clock_pub is not None:
            publishers.append(self.clock_pub)
        deadline = time.monotonic() + timeout
        while self._ok():
            missing = waiting_for(self.node, publishers, wanted)
            if missing is None:
                return True
            if time.monotonic() >= deadline:
                raise ReplayTimeoutError(
                    f'--wait-for-subscribers {wanted}: not there after --wait-timeout '
                    f'{timeout:g} s ({missing}); start the readers before the replay')
            if self.executor is not None:
                self.executor.spin_once(timeout_sec=_STEP_S)
            else:
                time.sleep(_STEP_S)
        return False

    def play(self, messages) -> bool:
        """Publish messages (topic, log_time, bytes) on the timeline; False if shut down."""
        self.start = time.monotonic()
        self.next_tick = self.start
        for topic, log_time, data in messages:
            publisher = self.publishers.get(topic)
            if publisher is None:
                continue
            if not self.wait_until(self.start + (log_time - self.bag_start) / self.rate / 1e9):
                return False
            publisher.publish(data)
            self.counts[topic] = self.counts.get(topic, 0) + 1
        return self._ok()


def replay(bag_dir, rate: float = 1.0, clock: bool = False, clock_rate: float = 40.0,
           topics: Optional[Iterable[str]] = None, wait_for_subscribers: int = 0,
           wait_timeout: float = 60.0, node=None, loop: bool = False) -> Dict[str, int]:
    """Replay bag_dir over ROS 2; return {topic: number of messages published}.

    `node`: an rclpy node to create the publishers on (the caller spins it, if at all, and
    owns its context); without one, a node ``phobos_elevator_replay`` is created in a private
    context, spun while waiting and shut down at the end. Ctrl-C (KeyboardInterrupt, an
    external shutdown of the context) ends the replay early; the counts so far are returned.
    `wait_for_subscribers`, `wait_timeout`: the start, as the module's docstring says.
    `loop`: start again at the end, until interrupted. Raises ConfigurationError for a path
    that is not a bag, unknown topics and out-of-range values, ReplayTimeoutError when the
    readers waited for do not come.
    """
    rate = _validate('--rate', rate, 0.0)
    clock_rate = _validate('--clock-rate', clock_rate, 0.0)
    wait_timeout = _validate('--wait-timeout', wait_timeout, 0.0)
    if not isinstance(wait_for_subscribers, int) or wait_for_subscribers < 0:
        raise ConfigurationError('--wait-for-subscribers', wait_for_subscribers,
                                 'must be a whole number >= 0')
    bag = open_bag(bag_dir, lone_file=True)      # read whole and checked before any publish
    channels, bag_start = bag.topics(), bag.start_ns
    if topics is not None:
        topics = list(dict.fromkeys(topics))
        unknown = [t for t in topics if t not in channels]
        if unknown:
            raise ConfigurationError('--topics', unknown,
                                     f'not in the bag (topics: {", ".join(sorted(channels))})')
        selected = topics
    else:
        selected = list(channels)
    if clock:
        selected = [t for t in selected if t != CLOCK_TOPIC]
    bag_start = 0 if bag_start is None else bag_start         # a bag without messages

    import rclpy
    import rclpy.context
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

    from .qos import message_class

    own = node is None
    context = executor = None
    if own:
        context = rclpy.context.Context()
        rclpy.init(context=context)
    player = None
    try:
        if own:
            node = rclpy.create_node('phobos_elevator_replay', context=context)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
        publishers = {}
        for topic in selected:
            type_name = channels[topic]['type']
            try:
                msg_cls = message_class(type_name)
            except (ImportError, AttributeError, ValueError):
                print(f'phobos-elevator replay: skipping {topic}: message type {type_name} '
                      'not installed', file=sys.stderr)
                continue
            publishers[topic] = node.create_publisher(msg_cls, topic,
                                                      qos_from_offers(channels[topic]['qos']))
        clock_pub = None
        if clock:
            from rosgraph_msgs.msg import Clock
            clock_pub = node.create_publisher(Clock, CLOCK_TOPIC, clock_qos())
        player = _Player(node, executor, publishers, rate, clock_pub, clock_rate, bag_start)
        try:
            started = wait_for_subscribers == 0 or \
                player.wait_for_readers(wait_for_subscribers, wait_timeout)
            messages = partial(iter_raw_messages, bag, topics=sorted(publishers))
            while started and player.play(messages()) and loop:
                pass
            from rclpy.duration import Duration
            deadline = time.monotonic() + _ACK_TIMEOUT_S
            for publisher in publishers.values():
                if not node.context.ok():
                    break
                left = max(deadline - time.monotonic(), 0.0)
                publisher.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9)))
        except (KeyboardInterrupt, ExternalShutdownException):
            pass
        except Exception:
            if node.context.ok():
                raise          # a real error; a publish after Ctrl-C's shutdown is not
    finally:
        if own:
            if executor is not None:
                executor.shutdown(timeout_sec=0.0)
            if node is not None:
                node.destroy_node()
            if context.ok():
                rclpy.shutdown(context=context)
    return dict(player.counts) if player is not None else {}
