"""Rebuild a complete bag from an MCAP file cut short (a recorder killed, a disk full).

A killed recorder leaves `<bag>/<bag>_0.mcap` without its summary, footer and metadata.yaml,
possibly ending inside a record. The file is read from its start with the mcap library's
sequential `StreamReader` (no seeking, no summary needed), one chunk at a time: each chunk is
kept only if it is whole and its CRC matches; the first incomplete or corrupt record ends the
reading. Schemas and channels live inside the chunks (as the recorder writes them), so every
message kept has its schema and channel. The messages are written, in file order, with the same
bytes, log time, publish time and sequence, the same schema texts and the same channel metadata
(offered QoS profiles, type hash), into a new bag written by `Rosbag2McapWriter` (metadata.yaml,
`rosbag2` record, summary and indexes).
"""

from dataclasses import dataclass, field
from pathlib import Path
import shutil
import struct

from mcap.exceptions import McapError
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Schema
from mcap.stream_reader import breakup_chunk, StreamReader
import yaml

from .writer import RecordingError, Rosbag2McapWriter

# what reading a cut file raises at its cut: short reads (EndOfFile, struct.error), a CRC
# mismatch (ValueError), garbage lengths (McapError), a chunk that does not decode
_CUT = (McapError, struct.error, ValueError, EOFError, IndexError, KeyError)


@dataclass
class Scan:
    """What a sequential read of an MCAP file found."""

    schemas: dict = field(default_factory=dict)     # id -> Schema
    channels: dict = field(default_factory=dict)    # id -> Channel
    messages: list = field(default_factory=list)    # Message records, in file order
    chunks: int = 0
    complete: bool = False                          # the file had its data end / footer
    stopped_by: str = ''                            # why the reading stopped early


def scan_mcap(path) -> Scan:
    """Read every whole chunk (and loose record) of an MCAP file, up to its first defect."""
    scan = Scan()
    with open(path, 'rb') as stream:
        reader = StreamReader(stream, emit_chunks=True, validate_crcs=True)
        records = reader.records
        while True:
            try:
                record = next(records)
                inner = breakup_chunk(record, validate_crc=True) \
                    if isinstance(record, Chunk) else [record]
            except StopIteration:
                break
            except _CUT as error:
                scan.stopped_by = f'{type(error).__name__}: {error}'.rstrip(': ')
                break
            if isinstance(record, Chunk):
                scan.chunks += 1
            for item in inner:
                if isinstance(item, Schema):
                    scan.schemas[item.id] = item
                elif isinstance(item, Channel):
                    scan.channels[item.id] = item
                elif isinstance(item, Message):
                    scan.messages.append(item)
                elif isinstance(item, (DataEnd, Footer)):
                    scan.complete = True
    return scan


def _mcap_files(bag: Path):
    files = sorted(bag.glob('*.mcap'))
    if not files:
        raise RecordingError(f'{bag}: no .mcap file')
    return files


def default_output(bag) -> Path:
    bag = Path(bag)
    return bag.parent / f'{bag.name}-recovered'


def recover_bag(bag, out=None) -> dict:
    """Write the messages recoverable from `bag`'s MCAP files into a new bag `out`.

    `out` defaults to `<bag>-recovered` and must be new or empty. Returns {'out', 'counts'
    {topic: n}, 'files': [(name, Scan)]}; raises RecordingError if there is nothing to recover.
    """
    bag = Path(bag)
    if not bag.is_dir():
        raise RecordingError(f'{bag}: not a bag folder')
    out = Path(out) if out is not None else default_output(bag)
    scans = [(path.name, scan_mcap(path)) for path in _mcap_files(bag)]
    if not any(s.channels for _, s in scans):
        reasons = '; '.join(f'{n}: {s.stopped_by or "no channel"}' for n, s in scans)
        raise RecordingError(f'{bag}: nothing recoverable ({reasons})')
    created = not out.exists()
    writer = Rosbag2McapWriter(out)
    try:
        for _, scan in scans:
            for channel in scan.channels.values():
                schema = scan.schemas.get(channel.schema_id)
                if schema is None or channel.topic in writer.topics:
                    continue
                qos_text = channel.metadata.get('offered_qos_profiles', '')
                qos = yaml.safe_load(qos_text) if qos_text else []
                writer.add_topic(channel.topic, schema.name, qos or [],
                                 channel.metadata.get('topic_type_hash', ''),
                                 schema_data=schema.data)
            for message in scan.messages:
                channel = scan.channels.get(message.channel_id)
                if channel is None or channel.topic not in writer.topics:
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
    return {'out': out, 'counts': counts, 'files': scans}
