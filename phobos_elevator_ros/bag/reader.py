"""Read a rosbag2 MCAP bag: messages decoded by rosbags with the Jazzy typestore.

rosbags' AnyReader opens the bag (metadata.yaml, types from the bag's schemas, the Jazzy
typestore for the rest) and decodes; the records are iterated with the mcap library, because
AnyReader yields only the log time and the MCAP message also holds the publish time.

Both readers first check that the bag was closed (`check_closed`): a bag whose recorder was
killed has no metadata.yaml and an MCAP file without its footer; it is refused with one line
pointing to `phobos-elevator recover BAG`.
"""

from pathlib import Path, PurePath
from typing import Dict, Iterable, Iterator, Optional, Tuple

from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
import yaml

from .types import typestore
from ..core.errors import ConfigurationError

MCAP_MAGIC = b'\x89MCAP0\r\n'      # the first and the last 8 bytes of a complete MCAP file


def check_closed(bag_dir) -> list:
    """Return the bag's storage files in order, as metadata.yaml lists them.

    ConfigurationError('BAG', ...) for a folder that is not a bag, or a bag that was not closed
    (its recorder killed).
    """
    bag_dir = Path(bag_dir)

    def refuse(reason):
        raise ConfigurationError('BAG', str(bag_dir), reason)

    recover = f': `phobos-elevator recover {bag_dir}` rebuilds a closed bag from it'
    if not bag_dir.is_dir():
        refuse('no such folder' if not bag_dir.exists() else 'is not a folder')
    if not (bag_dir / 'metadata.yaml').is_file():
        if any(bag_dir.glob('*.mcap')):
            refuse('has no metadata.yaml, the bag was not closed (its recorder killed?)'
                   + recover)
        refuse('is not a bag (no metadata.yaml)')
    try:
        info = yaml.safe_load((bag_dir / 'metadata.yaml').read_text())
        names = info['rosbag2_bagfile_information']['relative_file_paths']
    except (OSError, UnicodeDecodeError, yaml.YAMLError, TypeError, KeyError):
        refuse('metadata.yaml is not rosbag2 metadata')
    files = [bag_dir / PurePath(name).name for name in names]
    for path in files:
        try:
            with open(path, 'rb') as stream:
                size = stream.seek(0, 2)
                stream.seek(max(0, size - len(MCAP_MAGIC)))
                complete = size >= 2 * len(MCAP_MAGIC) and stream.read() == MCAP_MAGIC
        except OSError as error:
            refuse(f'{path.name}: {error.strerror}')
        if not complete:
            refuse(f'{path.name} has no MCAP footer, the bag was not closed (its recorder '
                   'killed?)' + recover)
    return files


def read_messages(bag_dir, topics: Optional[Iterable[str]] = None
                  ) -> Iterator[Tuple[str, str, int, int, object]]:
    """Yield (topic, type_name, log_time_ns, publish_time_ns, msg) in log-time order per file."""
    bag_dir = Path(bag_dir)
    files = check_closed(bag_dir)
    wanted = None if topics is None else set(topics)
    with AnyReader([bag_dir], default_typestore=typestore()) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        for path in files:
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
    check_closed(bag_dir)
    counts: Dict[str, int] = {}
    with AnyReader([Path(bag_dir)], default_typestore=typestore()) as reader:
        for connection in reader.connections:
            counts[connection.topic] = counts.get(connection.topic, 0) + connection.msgcount
    return counts
