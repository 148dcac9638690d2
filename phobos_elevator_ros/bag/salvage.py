"""Salvage a damaged or cut-short bag: a complete bag rebuilt from its intact chunks.

The storage side of `phobos-elevator recover` (`commands/recover.py` prints what it did).

A killed recorder leaves `<bag>/<bag>_0.mcap` without its summary, footer and metadata.yaml,
possibly ending inside a record; a damaged file has chunks whose bytes no longer match their CRC.
Each MCAP file (`layout.mcap_files`, closed or not) is read from its start by `layout.scan` with
`salvage`: every chunk whose CRC matches is kept, a damaged one is left out and counted with its
messages, and the reading goes on to the file's end. Schemas and channels live inside the chunks
(as the recorder writes them) and, in a closed file, in its summary too; a message whose channel
is known from neither (defined in a damaged chunk of a cut-short file) is left out and counted
(`orphaned`). The messages
are written, in file order, with the same bytes, log time, publish time and sequence, the same
schema texts and the same channel metadata (offered QoS profiles, type hash), into a new bag
written by `Rosbag2McapWriter` (metadata.yaml, `rosbag2` record, summary and indexes).
"""

from pathlib import Path
import shutil

import yaml

from .layout import mcap_files, scan
from .writer import RecordingError, Rosbag2McapWriter


def default_output(bag) -> Path:
    bag = Path(bag)
    return bag.parent / f'{bag.name}-recovered'


def recover_bag(bag, out=None) -> dict:
    """Write the messages recoverable from `bag`'s MCAP files into a new bag `out`.

    `out` defaults to `<bag>-recovered` and must be new or empty. Returns {'out', 'counts'
    {topic: n}, 'files': [(name, layout.FileScan)]}; raises RecordingError if there is nothing
    to recover; 'orphaned': the messages left out for want of their channel.
    """
    bag = Path(bag)
    out = Path(out) if out is not None else default_output(bag)
    scans = [(path.name, scan(path, keep=True, salvage=True))
             for path in mcap_files(bag, closed=False)]
    if not any(s.channels for _, s in scans):
        reasons = '; '.join(f'{n}: {s.defects[0].reason if s.defects else s.end or "no channel"}'
                            for n, s in scans)
        raise RecordingError(f'{bag}: nothing recoverable ({reasons})')
    created = not out.exists()
    writer = Rosbag2McapWriter(out)
    orphaned = 0
    try:
        for _, found in scans:
            for channel in found.channels.values():
                schema = found.schemas.get(channel.schema_id)
                if schema is None or channel.topic in writer.topics:
                    continue
                qos_text = channel.metadata.get('offered_qos_profiles', '')
                qos = yaml.safe_load(qos_text) if qos_text else []
                writer.add_topic(channel.topic, schema.name, qos or [],
                                 channel.metadata.get('topic_type_hash', ''),
                                 schema_data=schema.data)
            for message in found.messages:
                channel = found.channels.get(message.channel_id)
                if channel is None or channel.topic not in writer.topics:
                    orphaned += 1
                    continue
                writer.write(channel.topic, message.data, message.log_time,
                             message.publish_time, sequence=message.sequence)
        writer.close()
    except BaseException:
        writer.abort()
        if created:
            shutil.rmtree(out, ignore_errors=True)
        raise
    counts = {name: writer.message_count(name) for name in writer.topics}
    return {'out': out, 'counts': counts, 'files': scans, 'orphaned': orphaned}
