"""Serialized ROS 2 messages written directly: little-endian plain CDR, as rmw_fastrtps sends
them and rosbag2 stores them (a 4-byte encapsulation header `00 01 00 00`, then every value
aligned to its own size, counted from the end of the header; strings are a uint32 length
including the NUL, the bytes and the NUL; sequences a uint32 count then the elements).

For a message published at every sample whose nested fields make rclpy's conversion the cost
(`markers.Scene`): `rclpy` publishes bytes as they are, and its readers decode them as usual.
"""

import struct

HEADER = b'\x00\x01\x00\x00'
_ZEROS = bytes(8)
_U32 = struct.Struct('<I').pack


def string(text: str) -> bytes:
    """A CDR string: length with the NUL, UTF-8 bytes, NUL (unaligned: the writer aligns)."""
    data = text.encode()
    return _U32(len(data) + 1) + data + b'\x00'


class Writer:
    """Pieces of one serialized message, with the offset that alignment counts from."""

    __slots__ = ('parts', 'offset')

    def __init__(self):
        self.parts = [HEADER]
        self.offset = 0

    def put(self, data: bytes) -> None:
        self.parts.append(data)
        self.offset += len(data)

    def align(self, size: int) -> None:
        """Pad with zeros to a multiple of size (4 or 8)."""
        pad = -self.offset % size
        if pad:
            self.parts.append(_ZEROS[:pad])
            self.offset += pad

    def u32(self, value: int) -> None:
        self.align(4)
        self.put(_U32(value))

    def value(self) -> bytes:
        return b''.join(self.parts)
