"""`phobos-elevator replay BAG`: republish a recorded bag with its timing (as `ros2 bag play`).

The logic lives in :func:`phobos_elevator_ros.nodes.player.replay`; see there for timing, QoS
and the /clock rules (with ``--clock`` the recorded /clock messages are skipped and /clock is
published at ``--clock-rate`` Hz from the bag's timeline, best effort keep-last-1) and the
start (``--wait-for-subscribers N``: once N nodes read the replayed topics and every publisher
has matched the readers it can reach; at most ``--wait-timeout`` seconds, then exit status 1).
"""

from pathlib import Path
import sys

from . import bounded, MAX_READERS

MAX_RATE = 1000.0          # playback rate factor, /clock rate (Hz)
MAX_WAIT_S = 86400.0       # --wait-timeout


def handle(args) -> int:
    from ..nodes.player import replay
    try:
        counts = replay(args.bag, rate=args.rate, clock=args.clock, clock_rate=args.clock_rate,
                        topics=args.topics, wait_for_subscribers=args.wait_for_subscribers,
                        wait_timeout=args.wait_timeout, loop=args.loop)
    except KeyboardInterrupt:        # before playback started (rclpy start-up)
        return 0
    total = sum(counts.values())
    print(f'published {total} messages: ' +
          ', '.join(f'{topic} {n}' for topic, n in sorted(counts.items())))
    sys.stdout.flush()
    return 0


def register(parser) -> None:
    parser.description = (
        'Republish the messages of a rosbag2 MCAP bag with their recorded timing and QoS. With '
        '--clock, /clock is published from the bag timeline and the recorded /clock messages are '
        'skipped. Without --wait-for-subscribers playback starts at once: a reader that has not '
        'discovered the replay by then misses the first messages.')
    parser.add_argument('bag', type=Path, metavar='BAG',
                        help='bag directory (with metadata.yaml) or .mcap file')
    parser.add_argument('--rate', type=bounded(float, 0.0, MAX_RATE, True), default=1.0,
                        metavar='R', help='playback rate factor in (0, 1000] (default 1.0)')
    parser.add_argument('--clock', action='store_true',
                        help='publish /clock from the bag time (recorded /clock is skipped)')
    parser.add_argument('--clock-rate', type=bounded(float, 0.0, MAX_RATE, True), default=40.0,
                        metavar='HZ', help='/clock publish rate in Hz of wall time, in (0, 1000] '
                                           '(default 40)')
    parser.add_argument('--topics', nargs='+', metavar='T', default=None,
                        help='replay only these topics')
    parser.add_argument('--wait-for-subscribers', type=bounded(int, 0, MAX_READERS), default=0,
                        metavar='N',
                        help='start playback only once N nodes (your tools, started first) '
                             'read the replayed topics and every publisher has matched each '
                             'reader it can reach, so they get the first message; default 0: '
                             'start at once, as ros2 bag play')
    parser.add_argument('--wait-timeout', type=bounded(float, 0.0, MAX_WAIT_S, True),
                        default=60.0, metavar='S',
                        help='wall seconds to wait for those readers before giving up with '
                             'exit status 1, in (0, 86400] (default 60)')
    parser.add_argument('--loop', action='store_true', help='replay again at the end, until '
                        'interrupted')
    parser.set_defaults(func=handle)
