"""When a publisher of the graph may send, and whether another elevator graph shares the domain.

A message sent on a reliable, volatile topic reaches only the readers its writer has already
matched; ROS's graph (discovery) information and DDS's matching arrive separately. So a graph
publisher sends its first message only when (a) every node it must reach (the recorder, and for
the joint states the graph's own readers) has a reader on the topic in the graph information,
(b) the wanted number of further readers (a user's tools) is there, and (c) the publisher has
matched every discovered reader whose QoS can match it: a reader that cannot (say, a
transient-local reader of a volatile topic) is not waited for.
"""

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from .. import interfaces as ifc

HOLD_RETRY_S = 0.01


def _can_match(offered, requested) -> bool:
    """Whether a reader asking `requested` can match a writer offering `offered`, by the two
    policies the graph sets (a reliable reader needs a reliable writer, a transient-local one
    a transient-local writer); the graph leaves deadline and liveliness at their defaults."""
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


def graph_conflict(node) -> str | None:
    """What shows another elevator graph on this domain (a second /clock or joint-state
    publisher, a second elevator_dynamics node), as seen by `node`, part of one graph."""
    for topic in (ifc.CLOCK, ifc.JOINT_STATES):
        count = node.count_publishers(topic)
        if count > 1:
            return f'{topic} has {count} publishers'
    names = [name for name, _ in node.get_node_names_and_namespaces()]
    if names.count(ifc.DYNAMICS_NODE) > 1:
        return f'{names.count(ifc.DYNAMICS_NODE)} {ifc.DYNAMICS_NODE} nodes'
    return None


def graph_readers(node) -> list[str]:
    """The nodes a graph publisher must reach before it sends: the dynamics node and, in a
    recorded graph, the recorder (parameter `recorder_node`, declared here)."""
    recorder = node.declare_parameter('recorder_node', '').value
    return [ifc.DYNAMICS_NODE] + ([recorder] if recorder else [])


class HeldPublisher:
    """A publisher whose messages wait, in order, until `missing_readers` is None (checked on
    each publish and every HOLD_RETRY_S of wall time), then go out as they come. After
    `give_up_s` of waiting it logs what was missing and sends anyway."""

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
