"""Read a rosbag2 MCAP bag: messages decoded by rosbags with the bag's own message definitions.

The bag is opened by `layout.open_bag`: closed (metadata.yaml, every MCAP file with its footer;
a bag whose recorder was killed is refused with one line pointing to `phobos-elevator recover
BAG`) and read whole first, every chunk checked against its CRC. The types come from the bag's
`ros2msg` schemas, checked against the channels' RIHS01 type hashes, as rosbags' AnyReader
does; the records are iterated with the mcap library, because the MCAP message also holds the
publish time.
"""

from pathlib import Path
from typing import Dict, Iterable, Iterator, Optional, Tuple

from rosbags.typesys import get_types_from_msg, get_typestore, Stores

from .layout import Bag, DamagedBagError, open_bag
from ..core.errors import ConfigurationError


def bag_typestore(bag: Bag):
    """Return a type store of the bag's schemas (rosbags), each checked against its type hash."""
    store = get_typestore(Stores.EMPTY)
    topics = bag.topics()
    try:
        for info in topics.values():
            store.register(get_types_from_msg(info['schema'].decode(), info['type']))
        for topic, info in topics.items():
            if info['hash'] and store.hash_rihs01(info['type']) != info['hash']:
                raise ValueError(f'the schema of {topic} does not give its type hash')
    except Exception as error:      # rosbags' parser raises its own kinds on a bad definition
        raise ConfigurationError('BAG', str(bag.path), f'message definitions not understood '
                                 f'({error.__class__.__name__}: {error})') from None
    return store


def read_messages(bag_dir, topics: Optional[Iterable[str]] = None, *, bag: Bag = None
                  ) -> Iterator[Tuple[str, str, int, int, object]]:
    """Yield (topic, type_name, log_time_ns, publish_time_ns, msg) in log-time order per file.

    `bag`: the bag already opened (`layout.open_bag(bag_dir)`), else it is opened here.
    """
    bag = open_bag(Path(bag_dir)) if bag is None else bag
    store = bag_typestore(bag)
    types = {topic: info['type'] for topic, info in bag.topics().items()}
    for channel, message in bag.messages(topics):
        type_name = types.get(channel.topic)
        if type_name is None:
            continue
        try:         # checked bytes decode; this catches a chunk written without a CRC
            msg = store.deserialize_cdr(message.data, type_name)
        except Exception as error:     # rosbags' decoders raise many kinds on bad bytes
            raise DamagedBagError('BAG', str(bag.path), f'a {type_name} message on '
                                  f'{channel.topic} (log time {message.log_time} ns) does not '
                                  f'decode ({error.__class__.__name__})') from None
        yield channel.topic, type_name, message.log_time, message.publish_time, msg


def topic_counts(bag_dir) -> Dict[str, int]:
    """Return {topic: message count} of the bag, counted in its chunks."""
    return open_bag(Path(bag_dir)).counts()
