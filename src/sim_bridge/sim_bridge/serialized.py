"""Messages kept serialized and patched in place, for publishing or recording at high rates.

Publishing a message object makes rclpy convert it to C and serialize it, every time; at the
simulation's 500 Hz that costs more than the DDS write itself. A :class:`SerializedMessage` is
serialized once; what changes per sample (the stamp, float64 values whose count never changes)
is written straight into those bytes through numpy views, and ``publisher.publish(bytes)`` sends
them as they are. Subscribers receive exactly the message the object would have given.

The patched fields are found by serializing distinct marker values in them (:data:`STAMP_MARKER`,
:func:`marker_doubles`) and looking those bytes up in the result. Needs no ROS installation
except :meth:`SerializedMessage.from_message`.
"""

from __future__ import annotations

import array
import struct

import numpy as np

__all__ = ["SerializedMessage", "STAMP_MARKER", "marker_doubles"]

#: (sec, nanosec) to give the stamp of a message serialized for :class:`SerializedMessage`.
STAMP_MARKER = (1_234_567_891, 987_654_321)

_markers = np.random.default_rng(0x5EED)


def marker_doubles(n: int) -> array.array:
    """``n`` float64 values to put in a field to patch (random mantissas: found nowhere else)."""
    return array.array("d", _markers.uniform(1.0, 2.0, n))


class SerializedMessage:
    """One message in serialized (CDR) form, with its stamp and chosen float64 fields patchable.

    Parameters
    ----------
    data : bytes
        The serialized message (with its 4-byte encapsulation header), stamped
        :data:`STAMP_MARKER`, with marker values in the fields to patch.
    """

    def __init__(self, data: bytes):
        self.buffer = bytearray(data)
        # The encapsulation header says the byte order: 0x0001 little endian, 0x0000 big.
        self._order = "<" if self.buffer[1] & 1 else ">"
        self._stamp = struct.Struct(self._order + "iI")
        self._stamp_offset = self._find(self._stamp.pack(*STAMP_MARKER))

    @classmethod
    def from_message(cls, msg, stamp) -> "SerializedMessage":
        """Serialize the rclpy message ``msg``; ``stamp`` (e.g. ``msg.header.stamp``) is set to
        the marker."""
        from rclpy.serialization import serialize_message

        stamp.sec, stamp.nanosec = STAMP_MARKER
        return cls(serialize_message(msg))

    def _find(self, pattern: bytes) -> int:
        offset = self.buffer.find(pattern)
        if offset < 0 or self.buffer.find(pattern, offset + 1) >= 0:
            raise ValueError("marker values not found exactly once in the serialized message")
        return offset

    def view(self, markers) -> np.ndarray:
        """A writable float64 view of the serialized bytes where the ``markers`` values sit, in
        order."""
        dtype = np.dtype(self._order + "f8")
        values = np.asarray(markers, dtype=dtype)
        if values.size == 0:
            return np.empty(0, dtype=dtype)
        offset = self._find(values.tobytes())
        return np.frombuffer(self.buffer, dtype=dtype, count=values.size, offset=offset)

    def set_stamp(self, sec: int, nanosec: int) -> None:
        """Write the stamp."""
        self._stamp.pack_into(self.buffer, self._stamp_offset, sec, nanosec)

    def data(self) -> bytes:
        """The serialized message as it is now (for ``publisher.publish`` or a bag writer)."""
        return bytes(self.buffer)
