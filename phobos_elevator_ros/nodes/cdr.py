"""Serialized ROS 2 messages written directly.

little-endian plain CDR, as rmw_fastrtps sends them and rosbag2 stores them (a 4-byte encapsulation
header `00 01 00 00`, then every value aligned to its own size, counted from the end of the header;
strings are a uint32 length including the NUL, the bytes and the NUL; sequences a uint32 count then
the elements).

For a message published at every sample whose nested fields make rclpy's conversion the cost
(`markers.Scene`): `rclpy` publishes bytes as they are, and its readers decode them as usual.
"""

import struct

import numpy as np

HEADER = b'\x00\x01\x00\x00'
_ZEROS = bytes(8)
_U32 = struct.Struct('<I').pack


def string(text: str) -> bytes:
    """Return a CDR string: length with the NUL, UTF-8 bytes, NUL (unaligned: writers align)."""
    data = text.encode()
    return _U32(len(data) + 1) + data + b'\x00'


class Writer(bytearray):
    """One message being serialized.

    The encapsulation header, then what is put (`put` is bytearray's own extend, called at C
    speed).
    """

    def __init__(self):
        super().__init__(HEADER)

    put = bytearray.extend

    @property
    def offset(self) -> int:
        """Where alignment counts from: the end of the header."""
        return len(self) - len(HEADER)

    def align(self, size: int) -> None:
        """Pad with zeros to a multiple of size (4 or 8)."""
        pad = -(len(self) - len(HEADER)) % size
        if pad:
            self.extend(_ZEROS[:pad])

    def u32(self, value: int) -> None:
        self.align(4)
        self.extend(_U32(value))

    def value(self) -> bytes:
        return bytes(self)


_STAMP = struct.Struct('<iI').pack


def stamp(ns: int) -> bytes:
    """builtin_interfaces/Time of a stamp in nanoseconds (sec, nanosec)."""
    return _STAMP(ns // 1_000_000_000, ns % 1_000_000_000)


def strings(items) -> bytes:
    """Return a string[] for a start at a multiple of 4 (its elements need no more)."""
    w = Writer()
    w.u32(len(items))
    for item in items:
        w.align(4)
        w.put(string(item))
    return w.value()[len(HEADER):]


def header(w: Writer, stamp_ns: int, frame: bytes) -> None:
    """std_msgs/Header at the start of a message; `frame` a serialized `string`."""
    w.put(stamp(stamp_ns))
    w.put(frame)


def doubles(w: Writer, values) -> None:
    """Return a float64[] from a float array.

    Or a tuple of floats (packed without NumPy's cost of a call, which a handful of values does not
    repay).
    """
    if isinstance(values, tuple):
        data = struct.pack(f'<{len(values)}d', *values)
    else:
        data = np.ascontiguousarray(values, dtype='<f8').tobytes()
    w.u32(len(data) // 8)
    if data:
        w.align(8)
        w.put(data)


def clock(stamp_ns: int) -> bytes:
    """rosgraph_msgs/Clock."""
    return HEADER + stamp(stamp_ns)


def joint_state(stamp_ns: int, frame: bytes, names: bytes, position, velocity,
                effort) -> bytes:
    """sensor_msgs/JointState; `names` from `strings`."""
    w = Writer()
    header(w, stamp_ns, frame)
    w.align(4)
    w.put(names)
    for values in (position, velocity, effort):
        doubles(w, values)
    return w.value()


def pose_array(stamp_ns: int, frame: bytes, points) -> bytes:
    """geometry_msgs/PoseArray of positions (n, 3), orientation the identity."""
    poses = np.zeros((len(points), 7), dtype='<f8')
    poses[:, :3] = points
    poses[:, 6] = 1.0
    w = Writer()
    header(w, stamp_ns, frame)
    w.u32(len(poses))
    if len(poses):
        w.align(8)
        w.put(poses.tobytes())
    return w.value()


_TRANSFORM = struct.Struct('<7d').pack


def tf_message(stamp_ns: int, transforms) -> bytes:
    """tf2_msgs/TFMessage of TransformStamped at one stamp.

    `transforms` tuples (parent, child: serialized `string`s, (x, y, z, qx, qy, qz, qw)).
    """
    w = Writer()
    w.u32(len(transforms))
    time = stamp(stamp_ns)
    for parent, child, values in transforms:
        w.align(4)
        w.put(time)
        w.put(parent)
        w.align(4)
        w.put(child)
        w.align(8)
        w.put(_TRANSFORM(*values))
    return w.value()


def joint_trajectory(stamp_ns: int, frame: bytes, names: bytes, points) -> bytes:
    """trajectory_msgs/JointTrajectory.

    `names` from `strings`, `points` tuples (positions, velocities, accelerations, effort,
    time_from_start in ns).
    """
    w = Writer()
    header(w, stamp_ns, frame)
    w.align(4)
    w.put(names)
    w.u32(len(points))
    for *arrays, from_start_ns in points:
        for values in arrays:
            doubles(w, values)
        w.align(4)
        w.put(stamp(from_start_ns))          # a Duration: int32 sec, uint32 nanosec
    return w.value()


_BYTE_ORDERS = {b'\x00\x01': '<iI', b'\x00\x00': '>iI'}


def header_stamp_ns(data: bytes) -> int | None:
    """Return the header stamp (ns) of a serialized message that starts with a std_msgs/Header.

    Read where plain CDR puts it in either byte order; None for another encoding.
    """
    layout = _BYTE_ORDERS.get(bytes(data[:2]))
    if layout is None:
        return None
    sec, nanosec = struct.unpack_from(layout, data, len(HEADER))
    return sec * 1_000_000_000 + nanosec


class Reader:
    """Values read in order from a serialized message in plain CDR (either byte order)."""

    __slots__ = ('data', 'pos', 'order')

    def __init__(self, data: bytes):
        order = _BYTE_ORDERS.get(bytes(data[:2]))
        if order is None:
            raise ValueError(f'encapsulation {bytes(data[:2]).hex()}: not plain CDR')
        self.data, self.pos, self.order = data, len(HEADER), order[0]

    def _take(self, layout: str, size: int, align: int) -> tuple:
        self.pos += -(self.pos - len(HEADER)) % align
        values = struct.unpack_from(self.order + layout, self.data, self.pos)
        self.pos += size
        return values

    def u32(self) -> int:
        return self._take('I', 4, 4)[0]

    def stamp_ns(self) -> int:
        """Return a builtin_interfaces Time or Duration, in ns."""
        sec, nanosec = self._take('iI', 8, 4)
        return sec * 1_000_000_000 + nanosec

    def string(self) -> str:
        n = self.u32()
        text = bytes(self.data[self.pos:self.pos + n - 1]).decode()
        self.pos += n
        return text

    def strings(self) -> tuple:
        return tuple(self.string() for _ in range(self.u32()))

    def doubles(self) -> tuple:
        n = self.u32()
        return self._take(f'{n}d', 8 * n, 8) if n else ()
