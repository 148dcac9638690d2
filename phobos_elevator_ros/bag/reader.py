"""Read a rosbag2 MCAP bag: messages decoded by rosbags with the Jazzy typestore.

rosbags' AnyReader opens the bag (metadata.yaml, types from the bag's schemas, the Jazzy
typestore for the rest) and decodes; the records are iterated with the mcap library, because
AnyReader yields only the log time and the MCAP message also holds the publish time.
"""

from pathlib import Path, PurePath
from typing import Dict, Iterable, Iterator, Optional, Tuple

import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore


def _typestore():
    return get_typestore(Stores.ROS2_JAZZY)


def _mcap_files(bag_dir: Path):
    """The bag's storage files in order, as metadata.yaml lists them."""
    info = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    return [bag_dir / PurePath(name).name for name in info['relative_file_paths']]


def read_messages(bag_dir, topics: Optional[Iterable[str]] = None
                  ) -> Iterator[Tuple[str, str, int, int, object]]:
    """Yield (topic, type_name, log_time_ns, publish_time_ns, msg) in log-time order per file."""
    bag_dir = Path(bag_dir)
    wanted = None if topics is None else set(topics)
    with AnyReader([bag_dir], default_typestore=_typestore()) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for path in _mcap_files(bag_dir):
            with open(path, 'rb') as stream:
                mcap = make_reader(stream)
                for _schema, channel, message in mcap.iter_messages(
                        topics=None if wanted is None else sorted(wanted)):
                    type_name = types.get(channel.topic)
                    if type_name is None:
                        continue
                    yield (channel.topic, type_name, message.log_time, message.publish_time,
                           reader.deserialize(message.data, type_name))


def topic_counts(bag_dir) -> Dict[str, int]:
    """Return {topic: message count} of the bag (from its metadata)."""
    counts: Dict[str, int] = {}
    with AnyReader([Path(bag_dir)], default_typestore=_typestore()) as reader:
        for connection in reader.connections:
            counts[connection.topic] = counts.get(connection.topic, 0) + connection.msgcount
    return counts
