"""Write a rosbag2 bag with MCAP storage, as `ros2 bag record -s mcap` (Jazzy) writes it.

The bag is a directory `<name>/` with `<name>_0.mcap` and `metadata.yaml` (version 9). Inside the
MCAP file: profile `ros2`, one `ros2msg` schema per type (full definition text with its
dependencies), one `cdr` channel per topic with `offered_qos_profiles` and `topic_type_hash`
metadata, and at close a metadata record `rosbag2` holding `serialized_metadata`.

Chunks default as in rosbag2's MCAP plugin: 768 KiB (the mcap C++ DefaultChunkSize), no chunk
compression (rosbag2_storage_mcap sets `compression = None` for its own default). A finished
chunk is flushed to the file at once, so a crash loses at most the open chunk; `flush()` closes
the open chunk on demand (the chunk record and its message indexes are then complete in the
file, in the kernel's page cache: a SIGKILL of the process loses nothing of them), and with
`flush_period_s` a `write()` closes it when that much wall time has passed since the last one.

Disk space: with `min_free_bytes`, after each chunk reaches the file the free space of the file
system is checked; below the limit `write()` raises `DiskSpaceError` (the message is in the bag
and the bag can still be closed normally: the open chunk is small then). A failing write
(`OSError`, e.g. ENOSPC from another writer filling the disk) leaves the writer unusable;
`abort()` then cuts the file back to the end of its last complete chunk so that
`phobos-elevator recover` can rebuild a bag from it.
"""

import os
from pathlib import Path
import threading
import time

from mcap.writer import CompressionType, Writer
import yaml

from . import types
from ..core.errors import ElevatorError

ROS_DISTRO = 'jazzy'
METADATA_VERSION = 9
CHUNK_SIZE = 768 * 1024
_COMPRESSION = {'none': CompressionType.NONE, '': CompressionType.NONE,
                'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4}


class RecordingError(ElevatorError):
    """A bag cannot be created or written."""


class DiskSpaceError(RecordingError):
    """The bag's file system has less free space than the writer's `min_free_bytes`."""


def free_bytes(path) -> int:
    """Bytes available to an unprivileged writer on the file system of `path`."""
    st = os.statvfs(path)
    return st.f_bavail * st.f_frsize


def _duration(value) -> dict:
    if isinstance(value, dict):
        return {'sec': int(value['sec']), 'nsec': int(value['nsec'])}
    ns = int(getattr(value, 'nanoseconds', value))
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


def _policy(value) -> str:
    if isinstance(value, str):
        return value.lower()
    return value.short_key if hasattr(value, 'short_key') else str(value).lower()


def qos_to_dict(qos) -> dict:
    """Return a QoS profile (rclpy QoSProfile or mapping) as rosbag2 v9 writes it."""
    get = qos.get if isinstance(qos, dict) else (lambda key, default=None:
                                                 getattr(qos, key, default))
    return {
        'history': _policy(get('history', 'keep_last')),
        'depth': int(get('depth', 0) or 0),
        'reliability': _policy(get('reliability', 'reliable')),
        'durability': _policy(get('durability', 'volatile')),
        'deadline': _duration(get('deadline', 0)),
        'lifespan': _duration(get('lifespan', 0)),
        'liveliness': _policy(get('liveliness', 'automatic')),
        'liveliness_lease_duration': _duration(get('liveliness_lease_duration', 0)),
        'avoid_ros_namespace_conventions': bool(get('avoid_ros_namespace_conventions', False)),
    }


def _dump(data) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=False)


class Rosbag2McapWriter:
    """A rosbag2 MCAP bag being written to directory `path` (which must be new or empty)."""

    def __init__(self, path, *, compression: str = 'none', chunk_size: int = CHUNK_SIZE,
                 flush_period_s: float | None = None, min_free_bytes: int = 0):
        self.path = Path(path)
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise RecordingError(f'{self.path} exists and is not an empty directory')
        if compression not in _COMPRESSION:
            raise RecordingError(f'compression {compression!r} not in none, zstd, lz4')
        self.path.mkdir(parents=True, exist_ok=True)
        self.file_name = f'{self.path.name}_0.mcap'
        self._file = open(self.path / self.file_name, 'wb')
        self._writer = Writer(self._file, chunk_size=chunk_size,
                              compression=_COMPRESSION[compression])
        self._writer.start(profile='ros2', library='phobos_elevator_ros rosbag2 mcap writer')
        self._lock = threading.Lock()
        self._schemas = {}     # type name -> schema id
        self._topics = {}      # topic -> dict(channel_id, type, qos, hash, count)
        self._start = None
        self._end = None
        self._count = 0
        self._closed = False
        self._broken = None            # the OSError that made the file unusable
        self._flush_period_s = flush_period_s
        self._min_free_bytes = int(min_free_bytes)
        self._last_flush = time.monotonic()
        self._good_offset = self._file.tell()   # end of the last complete record in the file

    def add_topic(self, name: str, type_name: str, offered_qos_profiles=(),
                  type_hash: str = '', schema_data: bytes | None = None) -> None:
        """Create the channel of topic name (type `pkg/msg/Type`); a second call is ignored.

        schema_data: the `ros2msg` schema text to store (default: from the type store).
        """
        with self._lock:
            self._check_open()
            if name in self._topics:
                return
            if type_name not in self._schemas:
                try:
                    data = types.message_definition(type_name).encode() \
                        if schema_data is None else bytes(schema_data)
                except types.UnknownTypeError as error:
                    raise RecordingError(str(error)) from None
                self._schemas[type_name] = self._writer.register_schema(
                    name=type_name, encoding='ros2msg', data=data)
            qos = [qos_to_dict(q) for q in offered_qos_profiles]
            if not type_hash:
                try:
                    type_hash = types.type_hash(type_name)
                except types.UnknownTypeError:
                    type_hash = ''          # a recovered bag's type no longer installed
            channel_id = self._writer.register_channel(
                topic=name, message_encoding='cdr', schema_id=self._schemas[type_name],
                metadata={'offered_qos_profiles': _dump(qos) if qos else '',
                          'topic_type_hash': type_hash})
            self._topics[name] = {'channel_id': channel_id, 'type': type_name, 'qos': qos,
                                  'hash': type_hash, 'count': 0}

    @property
    def topics(self):
        return {name: info['type'] for name, info in self._topics.items()}

    def has_topic(self, name: str) -> bool:
        """Whether the topic's channel exists (`topics` without building it, per message)."""
        return name in self._topics

    def message_count(self, topic=None) -> int:
        return self._count if topic is None else self._topics[topic]['count']

    def _check_open(self):
        if self._closed:
            raise RecordingError('bag is closed')
        if self._broken is not None:
            raise RecordingError(f'bag is unusable after a failed write: {self._broken}')

    def write(self, topic: str, raw_bytes: bytes, log_time_ns: int,
              publish_time_ns: int = None, sequence: int | None = None) -> None:
        """Append one CDR-serialized message of a topic added before.

        Raises OSError if the file cannot be written (the writer is then unusable: `abort()`),
        DiskSpaceError after writing when the free space fell below `min_free_bytes`.
        """
        log_time_ns = int(log_time_ns)
        publish_time_ns = log_time_ns if publish_time_ns is None else int(publish_time_ns)
        with self._lock:
            self._check_open()
            info = self._topics.get(topic)
            if info is None:
                raise RecordingError(f'unknown topic {topic!r}: add_topic() first')
            info['count'] += 1
            self._count += 1
            self._start = log_time_ns if self._start is None else min(self._start, log_time_ns)
            self._end = log_time_ns if self._end is None else max(self._end, log_time_ns)
            before = self._file.tell()
            try:
                self._writer.add_message(channel_id=info['channel_id'], log_time=log_time_ns,
                                         data=bytes(raw_bytes), publish_time=publish_time_ns,
                                         sequence=info['count'] if sequence is None
                                         else int(sequence))
                if self._file.tell() != before:   # a chunk was finished: get it to the disk
                    self._file.flush()
                    self._chunk_written()
                elif (self._flush_period_s is not None and
                      time.monotonic() - self._last_flush >= self._flush_period_s):
                    self._flush_locked()
            except OSError as error:
                self._broken = error
                raise

    def _chunk_written(self):
        """Remember where the last complete chunk ends and check the free space.

        Called once a chunk (and its message indexes) is in the file.
        """
        self._good_offset = self._file.tell()
        self._last_flush = time.monotonic()
        if self._min_free_bytes:
            free = free_bytes(self.path)
            if free < self._min_free_bytes:
                raise DiskSpaceError(
                    f'{self.path}: only {free // 1024} KiB left on its file system '
                    f'(the recorder stops below {self._min_free_bytes // 1024} KiB)')

    def _flush_locked(self):
        before = self._file.tell()
        self._writer.flush()              # finishes the chunk, flushes the Python file
        if self._file.tell() != before:
            self._chunk_written()
        else:
            self._last_flush = time.monotonic()

    def flush(self) -> None:
        """Finish the open chunk and flush it to the file (raises as `write()`)."""
        with self._lock:
            if self._closed or self._broken is not None:
                return
            try:
                self._flush_locked()
            except OSError as error:
                self._broken = error
                raise

    @property
    def broken(self):
        """The OSError that made the bag unwritable, or None."""
        return self._broken

    def abort(self) -> int:
        """Close the file after a failed write, cut back to the end of its last complete chunk.

        This frees the space of a partial chunk; no summary, no metadata.yaml. Returns the file's
        new size. `phobos-elevator recover` rebuilds a bag from what is left.
        """
        with self._lock:
            self._closed = True
            try:
                self._file.close()
            except OSError:
                pass              # the buffered rest of the failed write
            try:
                os.truncate(self.path / self.file_name, self._good_offset)
            except OSError:
                pass
            return self._good_offset

    def metadata(self) -> dict:
        """Return the bag's metadata: the mapping under `rosbag2_bagfile_information`."""
        start = self._start or 0
        duration = (self._end - self._start) if self._start is not None else 0
        return {
            'version': METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': self._count,
            'topics_with_message_count': [
                {'topic_metadata': {'name': name, 'type': info['type'],
                                    'serialization_format': 'cdr',
                                    'offered_qos_profiles': info['qos'],
                                    'type_description_hash': info['hash']},
                 'message_count': info['count']}
                for name, info in self._topics.items()],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self.file_name],
            'files': [{'path': self.file_name,
                       'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration},
                       'message_count': self._count}],
            'custom_data': None,
            'ros_distro': ROS_DISTRO,
        }

    def close(self) -> None:
        """Write the `rosbag2` record, the MCAP summary and metadata.yaml; idempotent.

        After a failed write (`broken`) it only aborts (see `abort()`); an OSError while closing
        aborts too and is raised.
        """
        if self._broken is not None:
            self.abort()
            return
        with self._lock:
            if self._closed:
                return
            metadata = self.metadata()
            try:
                self._writer.flush()
                self._good_offset = self._file.tell()
                # as rosbag2's update_metadata(): the BagMetadata mapping, without the top key
                self._writer.add_metadata('rosbag2', {'serialized_metadata': _dump(metadata)})
                self._writer.finish()
                self._file.close()
            except OSError as error:
                self._broken = error
            else:
                self._closed = True
        if self._broken is not None:
            self.abort()
            raise self._broken
        with self._lock:
            tmp = self.path / 'metadata.yaml.tmp'
            tmp.write_text(_dump({'rosbag2_bagfile_information': metadata}))
            tmp.replace(self.path / 'metadata.yaml')

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
