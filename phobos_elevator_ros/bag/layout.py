"""Which MCAP files make up a bag and whether they are intact: the one place that opens them.

A closed rosbag2 bag is a folder with `metadata.yaml`, whose `relative_file_paths` name its MCAP
files, each ending in its footer and the closing magic (`mcap_files`). Before anything of a bag
is used, `open_bag` reads every file whole (`scan`), as mcap's `validate_crcs` asks (MCAP spec,
"Chunk": `uncompressed_crc` is the CRC-32 of the chunk's records; "Footer": `summary_crc` covers
the summary section and the footer's own fields):

- each chunk: its records against its CRC (0: none computed, as the spec allows), then parsed
  to the chunk's end; every record header outside the chunks;
- the data section against DataEnd's CRC, when the writer computed one;
- the summary against the footer's CRC; the chunks found against its chunk indexes, the
  messages found against its statistics, and against metadata.yaml's counts.

A defect is one `DamagedBagError` (exit status 2) naming the file, the chunk (its number from 1
and its byte offset) and what is wrong; nothing of the bag has been used then. `recover` scans
with `salvage`: a damaged chunk is left out, counted with its messages (from the message index
records the writer puts after each chunk), and the reading goes on; past a damaged record header
it resumes at the next chunk whose CRC matches.
"""

from dataclasses import dataclass, field
import io
import mmap
from pathlib import Path, PurePath
import struct
from typing import Iterable, Iterator, NamedTuple, Optional
import zlib

from mcap import records as rec
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import make_reader
from mcap.stream_reader import CRCValidationError, get_chunk_data_stream
import yaml

from ..core.errors import ConfigurationError

MCAP_MAGIC = b'\x89MCAP0\r\n'      # the first and the last 8 bytes of a complete MCAP file
_HEADER = 9                         # a record's opcode (1 byte) and length (8 bytes)
_FOOTER_FIELDS = 8 + 8              # summary_start, summary_offset_start: under summary_crc
_RECOVER = '; `phobos-elevator recover {bag}` keeps its intact chunks'


class DamagedBagError(ConfigurationError):
    """A bag's file is damaged or is not an MCAP file: `BAG = 'B': FILE: what is wrong`."""


def _refuse(bag, reason: str):
    raise ConfigurationError('BAG', str(bag), reason)


def anything_recorded(bag) -> bool:
    """Whether the bag folder holds any MCAP file (closed or not)."""
    return any(Path(bag).glob('*.mcap'))


def mcap_files(bag, *, closed: bool = True, lone_file: bool = False) -> list[Path]:
    """Return the MCAP files of a bag, in order.

    `closed`: as metadata.yaml lists them, each with its footer, else ConfigurationError('BAG')
    (a bag whose recorder was killed points to `recover`). Not `closed` (recover): the files
    metadata.yaml lists if it is readable, else every `*.mcap` of the folder. `lone_file`: a
    single `.mcap` file is a bag too (replay).
    """
    bag = Path(bag)
    if lone_file and bag.is_file() and bag.suffix == '.mcap':
        files = [bag]
    elif not bag.is_dir():
        _refuse(bag, 'no such folder' if not bag.exists() else
                'is not a folder' + (' nor an .mcap file' if lone_file else ''))
    elif not (bag / 'metadata.yaml').is_file():
        if not closed and any(bag.glob('*.mcap')):
            return sorted(bag.glob('*.mcap'))
        if any(bag.glob('*.mcap')):
            _refuse(bag, 'has no metadata.yaml, the bag was not closed (its recorder killed?): '
                    f'`phobos-elevator recover {bag}` rebuilds a closed bag from it')
        _refuse(bag, 'is not a bag (no metadata.yaml)')
    else:
        files = [bag / PurePath(name).name for name in _metadata(bag)['relative_file_paths']]
    if not files:
        _refuse(bag, 'metadata.yaml lists no storage file')
    for path in files:
        if not path.is_file():
            _refuse(bag, f'{path.name} is missing (metadata.yaml lists it)')
        if closed and not _has_footer(bag, path):
            _refuse(bag, f'{path.name} has no MCAP footer, the bag was not closed (its recorder '
                    f'killed?): `phobos-elevator recover {bag}` rebuilds a closed bag from it')
    return files


def _metadata(bag: Path) -> dict:
    """Return metadata.yaml's `rosbag2_bagfile_information` (storage mcap), or refuse."""
    try:
        info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        list(info['relative_file_paths'])
    except (OSError, UnicodeDecodeError, yaml.YAMLError, TypeError, KeyError):
        _refuse(bag, 'metadata.yaml is not rosbag2 metadata')
    storage = info.get('storage_identifier', 'mcap')
    if storage != 'mcap':
        _refuse(bag, f'storage {storage!r} is not supported (only mcap)')
    return info


def _has_footer(bag, path: Path) -> bool:
    try:
        with open(path, 'rb') as stream:
            size = stream.seek(0, 2)
            stream.seek(max(0, size - len(MCAP_MAGIC)))
            return size >= 2 * len(MCAP_MAGIC) and stream.read() == MCAP_MAGIC
    except OSError as error:
        _refuse(bag, f'{path.name}: {error.strerror}')


@dataclass
class Defect:
    """A damaged part of an MCAP file."""

    offset: int                    # byte offset of the record in the file
    reason: str
    chunk: Optional[int] = None    # the chunk's number from 1, when the record is a chunk
    messages: Optional[int] = None  # the messages a dropped chunk held, from its message indexes

    def where(self) -> str:
        return (f'chunk {self.chunk} at byte {self.offset}' if self.chunk is not None
                else f'byte {self.offset}')


@dataclass
class FileScan:
    """What reading an MCAP file from its start found."""

    path: Path
    schemas: dict = field(default_factory=dict)     # id -> Schema
    channels: dict = field(default_factory=dict)    # id -> Channel
    messages: list = field(default_factory=list)    # Message records in file order (`keep`)
    counts: dict = field(default_factory=dict)      # channel id -> messages in intact chunks
    chunks: list = field(default_factory=list)      # byte offsets of the intact chunks
    defects: list = field(default_factory=list)     # Defect, in file order
    complete: bool = False                          # it ends with its footer and magic
    end: str = ''                                   # how it ends when not complete
    cut: bool = False                               # it ends inside a chunk: lost, uncounted
    start_ns: Optional[int] = None                  # earliest log time of its messages
    summary: dict = field(default_factory=dict)     # 'chunk_offsets', 'statistics'

    def dropped(self) -> tuple[int, bool]:
        """Return (messages of the damaged chunks, whether that count is exact).

        Exact from the summary's statistics when the summary is intact, or when every damaged
        chunk's message indexes were read and the file is not cut inside a chunk; else a lower
        bound.
        """
        kept = sum(self.counts.values())
        stats = self.summary.get('statistics')
        if self.complete and stats is not None and stats.message_count >= kept:
            return stats.message_count - kept, True
        return (sum(d.messages or 0 for d in self.defects),
                not self.cut and all(d.messages is not None for d in self.defects))


def _stream(body) -> ReadDataStream:
    return ReadDataStream(io.BytesIO(body))


# the records read outside chunks: (body, length) -> record
_RECORDS = {
    Opcode.SCHEMA: lambda body, length: rec.Schema.read(_stream(body)),
    Opcode.CHANNEL: lambda body, length: rec.Channel.read(_stream(body)),
    Opcode.MESSAGE: lambda body, length: rec.Message.read(_stream(body), length),
    Opcode.DATA_END: lambda body, length: rec.DataEnd.read(_stream(body)),
    Opcode.CHUNK_INDEX: lambda body, length: rec.ChunkIndex.read(_stream(body)),
    Opcode.STATISTICS: lambda body, length: rec.Statistics.read(_stream(body)),
    Opcode.FOOTER: lambda body, length: rec.Footer.read(_stream(body)),
}
_KNOWN = {int(opcode) for opcode in Opcode}


class _Stamp(NamedTuple):
    """A message counted, not kept: its channel and log time."""

    channel_id: int
    log_time: int


_MESSAGE_HEAD = struct.Struct('<HIQQ')   # channel_id, sequence, log_time, publish_time


def _chunk_records(body, keep: bool = True, need_crc: bool = False) -> list:
    """Return the records of a chunk record's body, CRC checked; raise on any defect.

    Messages as Message records if `keep`, else as _Stamp. A CRC of 0 means none was computed
    (MCAP spec): accepted unless `need_crc`.
    """
    chunk = rec.Chunk.read(_stream(body))
    stream, size = get_chunk_data_stream(chunk, validate_crc=True)
    if size != chunk.uncompressed_size:
        raise ValueError(f'{size} bytes of records where its header says '
                         f'{chunk.uncompressed_size}')
    if need_crc and chunk.uncompressed_crc == 0:
        raise ValueError('no CRC to check its records against')
    data, inner, pos = stream.read(size), [], 0
    while pos < size:
        if size - pos < _HEADER:
            raise ValueError(f'its last record is cut at byte {pos} of its records')
        opcode = data[pos]
        (length,) = struct.unpack_from('<Q', data, pos + 1)
        start, pos = pos + _HEADER, pos + _HEADER + length
        if pos > size:
            raise ValueError(f'a record runs {pos - size} bytes past its end')
        if opcode == Opcode.MESSAGE:
            if length < _MESSAGE_HEAD.size:
                raise ValueError(f'a message record of {length} bytes')
            channel_id, sequence, log_time, publish_time = _MESSAGE_HEAD.unpack_from(data, start)
            inner.append(rec.Message(channel_id=channel_id, sequence=sequence, log_time=log_time,
                                     publish_time=publish_time,
                                     data=data[start + _MESSAGE_HEAD.size:pos]) if keep
                         else _Stamp(channel_id, log_time))
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            inner.append(_RECORDS[opcode](data[start:pos], length))
    return inner


def _reason(error: Exception) -> str:
    if isinstance(error, CRCValidationError):
        return 'CRC mismatch (its bytes changed after they were written)'
    return f'unreadable ({error.__class__.__name__}: {error})'.replace(': )', ')')


def _next_chunk(data, start: int) -> int:
    """Return the offset of the next chunk from `start` whose CRC matches, else the file's end."""
    size = len(data)
    pos = data.find(b'\x06', start)
    while 0 <= pos < size - _HEADER:
        (length,) = struct.unpack_from('<Q', data, pos + 1)
        if pos + _HEADER + length <= size:
            try:
                _chunk_records(data[pos + _HEADER:pos + _HEADER + length], False, True)
                return pos
            except Exception:           # any parse failure: not a chunk here
                pass
        pos = data.find(b'\x06', pos + 1)
    return size


def scan(path, *, keep: bool = False, salvage: bool = False) -> FileScan:
    """Read an MCAP file from its start; stop at its first defect unless `salvage`.

    `keep`: the Message records are kept (for `salvage.recover_bag`); else only counted.
    """
    found = FileScan(Path(path))
    with open(path, 'rb') as stream:
        size = stream.seek(0, 2)
        if size < len(MCAP_MAGIC):
            found.defects.append(Defect(0, 'is not an MCAP file (shorter than its magic)'))
            return found
        with mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as data:
            _scan(data, found, keep, salvage)
    return found


def _scan(data, found: FileScan, keep: bool, salvage: bool) -> None:
    size = len(data)
    if data[:len(MCAP_MAGIC)] != MCAP_MAGIC:
        found.defects.append(Defect(0, 'is not an MCAP file (no MCAP magic at its start)'))
        return
    pos, number, last_bad, in_summary = len(MCAP_MAGIC), 0, None, False
    while pos < size:
        if size - pos < _HEADER:
            found.end, found.cut = f'ends inside a record at byte {pos}', not in_summary
            return
        opcode = data[pos]
        (length,) = struct.unpack_from('<Q', data, pos + 1)
        end = pos + _HEADER + length
        if end > size or opcode not in _KNOWN and opcode < 0x80:
            resume = _next_chunk(data, pos + 1) if salvage else size
            if salvage and end > size and resume == size:   # the file was cut here
                found.end = f'ends inside a record at byte {pos}'
                found.cut = not in_summary and opcode in (Opcode.CHUNK, Opcode.MESSAGE)
                return
            found.defects.append(Defect(pos, f'a record header is damaged (opcode {opcode:#04x}'
                                        f', length {length})'))
            if not salvage:
                return
            pos, last_bad = resume, None
            continue
        body = data[pos + _HEADER:end]
        if opcode == Opcode.CHUNK:
            number += 1
            try:
                inner = _chunk_records(body, keep)
            except Exception as error:     # the parsers raise many kinds on damaged bytes
                last_bad = Defect(pos, _reason(error), number)
                found.defects.append(last_bad)
                if not salvage:
                    return
            else:
                last_bad = None
                found.chunks.append(pos)
                _take(found, inner, keep)
            pos = end
            continue
        if opcode == Opcode.MESSAGE_INDEX:       # after its chunk: (log time, offset) entries
            if last_bad is not None and length >= 6:
                entries = struct.unpack_from('<I', body, 2)[0] // 16
                last_bad.messages = (last_bad.messages or 0) + entries
            pos = end
            continue
        try:
            record = _RECORDS.get(opcode, lambda body, length: None)(body, length)
        except Exception as error:         # as above
            found.defects.append(Defect(pos, f'a record is damaged ({_reason(error)})'))
            if not salvage:
                return
            pos, last_bad = _next_chunk(data, pos + 1), None
            continue
        if isinstance(record, (rec.Schema, rec.Channel)) or (isinstance(record, rec.Message)
                                                             and not in_summary):
            # the summary repeats every schema and channel: those first written in a chunk
            # that is now damaged are still known
            _take(found, [record], keep)
        elif isinstance(record, rec.DataEnd):
            in_summary = True
            if record.data_section_crc and record.data_section_crc != zlib.crc32(data[:pos]):
                found.defects.append(Defect(pos, 'the data section does not match its CRC (its '
                                            'bytes changed after they were written)'))
                if not salvage:
                    return
        elif isinstance(record, rec.ChunkIndex):
            found.summary.setdefault('chunk_offsets', []).append(record.chunk_start_offset)
        elif isinstance(record, rec.Statistics):
            found.summary['statistics'] = record
        elif isinstance(record, rec.Footer):
            _footer(data, found, pos, record, end)
            return
        pos, last_bad = end, None
    found.end = 'ends without its footer'


def _take(found: FileScan, inner, keep: bool) -> None:
    for record in inner:
        if isinstance(record, (rec.Message, _Stamp)):
            found.counts[record.channel_id] = found.counts.get(record.channel_id, 0) + 1
            found.start_ns = record.log_time if found.start_ns is None \
                else min(found.start_ns, record.log_time)
            if keep and isinstance(record, rec.Message):
                found.messages.append(record)
        elif isinstance(record, rec.Schema):
            found.schemas[record.id] = record
        elif isinstance(record, rec.Channel):
            found.channels[record.id] = record


def _footer(data, found: FileScan, pos: int, footer: rec.Footer, end: int) -> None:
    """Check the footer's closing magic and the summary's CRC."""
    if data[end:end + len(MCAP_MAGIC)] != MCAP_MAGIC:
        found.defects.append(Defect(end, 'no closing MCAP magic after the footer'))
        return
    if footer.summary_crc and footer.summary_start:
        covered = data[footer.summary_start:pos + _HEADER + _FOOTER_FIELDS]
        if zlib.crc32(covered) != footer.summary_crc:
            found.defects.append(Defect(footer.summary_start, 'the summary section does not '
                                        'match its CRC (its bytes changed after they were '
                                        'written)'))
            return
    found.complete = True


def verify(bag, found: FileScan) -> None:
    """Raise DamagedBagError for the first defect of a file that a closed bag needs whole."""
    name = found.path.name
    recover = _RECOVER.format(bag=bag if Path(bag).is_dir() else Path(bag).parent)

    def damaged(reason):
        raise DamagedBagError('BAG', str(bag), f'{name}, {reason}{recover}')

    if found.defects:
        defect = found.defects[0]
        damaged(f'{defect.where()}: {defect.reason}')
    if not found.complete:
        damaged(found.end)
    offsets = found.summary.get('chunk_offsets')
    if offsets is not None and offsets != found.chunks:
        odd = sorted(set(offsets) ^ set(found.chunks))
        damaged(f'its chunks do not match its summary (the chunk at byte {odd[0]})')
    stats = found.summary.get('statistics')
    if stats is not None and {k: n for k, n in stats.channel_message_counts.items() if n} \
            != found.counts:
        damaged(f'its chunks hold {sum(found.counts.values())} messages, its summary counts '
                f'{stats.message_count}')


@dataclass
class Bag:
    """A bag whose every file was read whole and found intact (`open_bag`)."""

    path: Path
    scans: list

    @property
    def files(self) -> list:
        return [s.path for s in self.scans]

    def topics(self) -> dict:
        """{topic: {'type', 'qos', 'hash', 'schema' bytes}} of the channels, first file first."""
        topics = {}
        for s in self.scans:
            for channel in s.channels.values():
                schema = s.schemas.get(channel.schema_id)
                if schema is not None and channel.message_encoding == 'cdr':
                    topics.setdefault(channel.topic, {
                        'type': schema.name, 'schema': schema.data,
                        'qos': channel.metadata.get('offered_qos_profiles', ''),
                        'hash': channel.metadata.get('topic_type_hash', '')})
        return topics

    def counts(self) -> dict:
        """{topic: message count}, counted in the chunks."""
        counts = {}
        for s in self.scans:
            for channel_id, channel in s.channels.items():
                counts[channel.topic] = counts.get(channel.topic, 0) + s.counts.get(channel_id, 0)
        return counts

    @property
    def start_ns(self) -> Optional[int]:
        """The earliest log time of the bag, or None without messages."""
        times = [s.start_ns for s in self.scans if s.start_ns is not None]
        return min(times) if times else None

    def messages(self, topics: Optional[Iterable[str]] = None) -> Iterator[tuple]:
        """Yield (channel, Message) in log-time order, file after file (CRCs checked again)."""
        wanted = None if topics is None else sorted(set(topics))
        for path in self.files:
            with open(path, 'rb') as stream:
                reader = make_reader(stream, validate_crcs=True)
                try:
                    for _schema, channel, message in reader.iter_messages(topics=wanted):
                        yield channel, message
                except Exception as error:     # changed since it was verified
                    raise DamagedBagError('BAG', str(self.path), f'{path.name}: '
                                          f'{_reason(error)}') from None


def open_bag(bag, *, lone_file: bool = False) -> Bag:
    """Return the closed bag at `bag`, every file verified whole; else one ConfigurationError."""
    bag = Path(bag)
    files = mcap_files(bag, lone_file=lone_file)
    opened = Bag(bag, [])
    for path in files:
        try:
            found = scan(path)
        except OSError as error:
            _refuse(bag, f'{path.name}: {error.strerror}')
        verify(bag, found)
        opened.scans.append(found)
    if bag.is_dir():
        _check_metadata_counts(bag, opened.counts())
    return opened


def _check_metadata_counts(bag: Path, counts: dict) -> None:
    try:
        listed = {t['topic_metadata']['name']: int(t['message_count'])
                  for t in _metadata(bag).get('topics_with_message_count') or []}
    except (TypeError, KeyError, ValueError):
        _refuse(bag, 'metadata.yaml is not rosbag2 metadata (topics_with_message_count)')
    for topic, count in listed.items():
        if counts.get(topic, 0) != count:
            _refuse(bag, f'metadata.yaml counts {count} messages on {topic}, its MCAP files '
                    f'hold {counts.get(topic, 0)}')
