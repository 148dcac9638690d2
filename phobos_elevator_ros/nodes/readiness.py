"""When a publisher of the graph may send, and whether another elevator graph shares the domain.

A message sent on a reliable, volatile topic reaches only the readers its writer has already
matched; ROS's graph (discovery) information and DDS's matching arrive separately. So a graph
publisher sends its first message only when (a) every node it must reach (the recorder, and for
the joint states the graph's own readers) has a reader on the topic in the graph information,
(b) the wanted number of further readers (a user's tools) is there, and (c) the publisher has
matched every discovered reader whose QoS can match it: a reader that cannot (say, a
transient-local reader of a volatile topic) is not waited for.
"""

import os
import time

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from .. import interfaces as ifc
from ..core.errors import ConfigurationError

HOLD_RETRY_S = 0.01
DISCOVERY_WINDOW_S = 2.0    # wall time a graph's start watches the domain for another graph
# the same for a lone elevator_dynamics: a fresh process has been seen to need more than 2 s
# to discover a running graph
LONE_DISCOVERY_WINDOW_S = 5.0
# With localhost discovery, rmw_fastrtps gives each participant 127.0.0.1 as initial peer, on
# the ports of 32 participant ids; measured here, a running graph showed up 0.05 to 3.9 s after
# a watcher started (participants announce themselves again every 3 s), and under load it has
# been seen not at all for 25 s. So the watch goes on until the nodes seen have not changed for
# one period and a margin (at most MAX); a graph of this host is refused by the domain's lock
# (domain_lock) before any of this, without discovery.
DISCOVERY_SETTLE_S = 3.5
MAX_DISCOVERY_WINDOW_S = 15.0


def _can_match(offered, requested) -> bool:
    """Whether a reader asking `requested` can match a writer offering `offered`.

    By the two policies the graph sets (a reliable reader needs a reliable writer, a
    transient-local one a transient-local writer); the graph leaves deadline and liveliness at
    their defaults.
    """
    if requested.reliability == ReliabilityPolicy.RELIABLE and \
            offered.reliability != ReliabilityPolicy.RELIABLE:
        return False
    return not (requested.durability == DurabilityPolicy.TRANSIENT_LOCAL and
                offered.durability != DurabilityPolicy.TRANSIENT_LOCAL)


def missing_readers(node, publisher, required=(), extra: int = 0) -> str | None:
    """None when `publisher` may send (see the module's docstring), else what it waits for."""
    topic = publisher.topic_name
    compatible = [i for i in node.get_subscriptions_info_by_topic(topic)
                  if _can_match(publisher.qos_profile, i.qos_profile)]
    names = [i.node_name for i in compatible]
    absent = [name for name in required if name not in names]
    if absent:
        return f'{topic}: no reader from {", ".join(absent)} yet'
    others = sum(name not in required for name in names)
    if others < extra:
        return f'{topic}: {others} of {extra} more readers (your tools or controller)'
    matched = publisher.get_subscription_count()
    if matched < len(compatible):
        return f'{topic}: {matched} of {len(compatible)} discovered readers matched'
    return None


class GraphConflictError(ConfigurationError):
    """Another elevator graph already runs on this ROS domain."""


def launcher_name() -> str:
    """Return a node name for what starts a graph.

    The prefix, its start (ms since the epoch) and pid, so that of two started together the later
    one knows to give way.
    """
    return f'{ifc.LAUNCHER_PREFIX}{time.time_ns() // 1_000_000}_{os.getpid()}'


def _rank(name: str) -> tuple[int, int]:
    started, _, pid = name[len(ifc.LAUNCHER_PREFIX):].partition('_')
    return int(started), int(pid)


def earlier_launcher(node) -> str | None:
    """Return a launcher on the domain that started before `node` (named by launcher_name)."""
    me = _rank(node.get_name())
    for name, _ in node.get_node_names_and_namespaces():
        if name.startswith(ifc.LAUNCHER_PREFIX) and name != node.get_name():
            try:
                if _rank(name) < me:
                    return f'{name} started first'
            except ValueError:
                continue
    return None


def check_domain_free(node, window_s: float, stop=()) -> None:
    """Watch the domain's graph from `node`; raise GraphConflictError if another graph shows.

    `node` is named by launcher_name and not yet spinning elsewhere. The watch lasts at least
    `window_s` of wall time and until the nodes it sees have not changed for DISCOVERY_SETTLE_S
    (at most MAX_DISCOVERY_WINDOW_S), the time discovery takes to show what already runs; an
    earlier launcher counts as another graph.
    """
    from .runner import make_executor
    executor = make_executor(context=node.context)
    executor.add_node(node)
    try:
        start = time.monotonic()
        changed, seen = start, set()
        while not stop:
            now = time.monotonic()
            if now - start >= MAX_DISCOVERY_WINDOW_S or (
                    now - start >= window_s and now - changed >= DISCOVERY_SETTLE_S) or (
                    now - start >= window_s and not seen):
                break
            executor.spin_once(timeout_sec=0.05)
            found = graph_conflict(node, own=0) or earlier_launcher(node)
            if found is not None:
                raise GraphConflictError(
                    'ROS_DOMAIN_ID', os.environ.get('ROS_DOMAIN_ID', '0'),
                    f'another elevator graph is on this domain ({found}): run each graph in '
                    'its own ROS_DOMAIN_ID (README: "Several graphs at once")')
            names = set(node.get_node_names_and_namespaces()) - {(node.get_name(), '/')}
            if names != seen:
                changed, seen = time.monotonic(), names
    finally:
        executor.remove_node(node)
        executor.shutdown()


def graph_conflict(node, own: int = 1) -> str | None:
    """Return what shows another elevator graph on this domain, if anything.

    More /clock or joint-state publishers, or phobos_elevator_dynamics nodes, than the `own`
    graph has: 1 for a node of a graph, 0 for a watcher before its graph starts.
    """
    for topic in (ifc.CLOCK, ifc.JOINT_STATES):
        count = node.count_publishers(topic)
        if count > own:
            return f'{topic} has {count} publisher{"s" if count > 1 else ""}'
    names = [name for name, _ in node.get_node_names_and_namespaces()]
    if names.count(ifc.DYNAMICS_NODE) > own:
        return f'{names.count(ifc.DYNAMICS_NODE)} {ifc.DYNAMICS_NODE} node(s)'
    return None


def graph_readers(node) -> list[str]:
    """Return the nodes a graph publisher must reach before it sends.

    The dynamics node and, in a recorded graph, the recorder (parameter `recorder_node`, declared
    here).
    """
    recorder = node.declare_parameter('recorder_node', '').value
    return [ifc.DYNAMICS_NODE] + ([recorder] if recorder else [])


class HeldPublisher:
    """A publisher whose messages wait, in order.

    Until `missing_readers` is None (checked on each publish and every HOLD_RETRY_S of wall time),
    then go out as they come. After `give_up_s` of waiting it logs what was missing and sends
    anyway.
    """

    def __init__(self, node, msg_type, topic: str, qos, required=(), give_up_s: float = 60.0):
        self.node = node
        self.publisher = node.create_publisher(msg_type, topic, qos)
        self.required = tuple(required)
        self.pending = []
        self.ready = False
        self._give_up_s = give_up_s
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._since = None
        self._timer = node.create_timer(HOLD_RETRY_S, self._flush, clock=self._wall)
        self._timer.cancel()

    def publish(self, msg) -> None:
        if self.ready:
            self.publisher.publish(msg)
            return
        self.pending.append(msg)
        if self._since is None:
            self._since = self._wall.now()
            self._timer.reset()
        self._flush()

    def _flush(self) -> None:
        missing = missing_readers(self.node, self.publisher, self.required)
        if missing is not None:
            waited = (self._wall.now() - self._since).nanoseconds / 1e9
            if waited < self._give_up_s:
                return
            self.node.get_logger().warning(f'sending after {waited:.0f} s although {missing}: '
                                           'the bag may miss these messages')
        self.ready = True
        self._timer.cancel()
        for msg in self.pending:
            self.publisher.publish(msg)
        self.pending.clear()
