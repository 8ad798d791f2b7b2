"""
The loop's messages as bytes: serialised (CDR) once per tick, without rclpy message objects.

Per tick the loop publishes and takes a JointState, a PointStamped and a Float64MultiArray;
rclpy's conversion of each between Python objects and C structs costs ~15-30 us of Python per
message, on the critical path of a 1 kHz loop (docs/realtime.md).  Here a message is written
with the run file's encoders (:mod:`robot_vib_ctrl.recording.encoders`: one ``struct.pack``,
byte for byte what rmw_fastrtps writes, padding included) and published with
``publish(bytes)``; a subscription created with ``raw=True`` hands over the bytes, read here
with ``numpy.frombuffer`` once the message is checked to have exactly the constant bytes
(encapsulation, frame id, joint names, sequence lengths) of the layout learnt from the last
message that did.  Any other message (new names, other lengths, a big-endian writer) goes
through ``rclpy.serialization.deserialize_message`` and the same checks as before, so what a
node accepts and how it fails are unchanged.
"""

import struct

from geometry_msgs.msg import PointStamped, Vector3Stamped
import numpy as np
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from ..recording.encoders import (
    ENCAPSULATION,
    float64_array_layout,
    Float64ArrayEncoder,
    joint_state_layout,
    JointStateEncoder,
    PointStampedEncoder,
    xyz_stamped_layout,
)
from ..stamps import NS_PER_S
from . import conversions as cv

#: the encoders publishers use (re-exported: nodes import the wire format from here only)
ENCODERS = (Float64ArrayEncoder, JointStateEncoder, PointStampedEncoder)
_STAMP = struct.Struct('<iI')
_F8 = np.dtype('<f8')


def _constant_runs(layout) -> tuple[tuple[int, bytes], ...]:
    """``(offset, bytes)`` of each constant run of a layout (everything outside its slots)."""
    mask = layout.constant_mask()
    runs, start = [], None
    for i, const in enumerate(mask.tolist() + [False]):
        if const and start is None:
            start = i
        elif not const and start is not None:
            runs.append((start, bytes(layout.template[start:i])))
            start = None
    return tuple(runs)


class _Layout:
    """A learnt layout: its size, constant runs and slot offsets."""

    def __init__(self, layout):
        self.size = len(layout.template)
        self.runs = _constant_runs(layout)
        self.slots = {name: offset for name, (offset, _) in layout.slots.items()}

    def matches(self, raw: bytes) -> bool:
        if len(raw) != self.size:
            return False
        for offset, const in self.runs:
            if not raw.startswith(const, offset):
                return False
        return True


def clock_cdr(ns: int) -> bytes:
    """Return a ``rosgraph_msgs/Clock`` at ``ns`` [ns >= 0], serialised."""
    return ENCAPSULATION + _STAMP.pack(*divmod(ns, NS_PER_S))


def _stamp_ns(raw: bytes) -> int:
    sec, nanosec = _STAMP.unpack_from(raw, 4)
    return sec * NS_PER_S + nanosec


class JointStateReader:
    """
    ``(stamp ns, q, qd)`` of a raw ``/joint_states`` message, joints in a fixed order, by NAME.

    Raises the ValueError of :class:`~robot_vib_ctrl.ros.conversions.JointOrder` for a
    message whose names or lengths do not fit.
    """

    def __init__(self, joints):
        self._order = cv.JointOrder(joints)
        self._layout: _Layout | None = None
        self._index = None

    def __call__(self, raw: bytes):
        lay = self._layout
        if lay is not None and lay.matches(raw):
            n = len(self._index)
            q = np.frombuffer(raw, _F8, n, lay.slots['position'])[self._index]
            qd = np.frombuffer(raw, _F8, n, lay.slots['velocity'])[self._index]
            return _stamp_ns(raw), q, qd
        msg = deserialize_message(raw, JointState)
        q, qd = self._order(msg)                # raises for a message that does not fit
        counts = (len(msg.position), len(msg.velocity), len(msg.effort))
        n = len(msg.name)
        if counts[:2] == (n, n) and counts[2] in (0, n):
            layout = joint_state_layout(list(msg.name), counts, msg.header.frame_id)
            self._layout = _Layout(layout)
            names = list(msg.name)
            self._index = np.array([names.index(j) for j in self._order.joints], dtype=np.intp)
            if not self._layout.matches(raw):    # e.g. another encoding: always the slow path
                self._layout = None
        return cv.stamp_ns(msg.header.stamp), q, qd


class XyzStampedReader:
    """``(stamp ns, xyz)`` of a raw PointStamped or Vector3Stamped (``kind``)."""

    def __init__(self, kind: type = PointStamped):
        self._kind = kind
        self._layouts: dict[int, _Layout] = {}

    def __call__(self, raw: bytes):
        lay = self._layouts.get(len(raw))
        if lay is not None and lay.matches(raw):
            return _stamp_ns(raw), np.frombuffer(raw, _F8, 3, lay.slots['data']).copy()
        msg = deserialize_message(raw, self._kind)
        xyz = cv.point_xyz(msg) if self._kind is PointStamped else cv.vector3_xyz(msg)
        layout = _Layout(xyz_stamped_layout(msg.header.frame_id))
        if layout.matches(raw) and len(self._layouts) < 8:
            self._layouts[layout.size] = layout
        return cv.stamp_ns(msg.header.stamp), xyz


class Float64ArrayReader:
    """The data of a raw Float64MultiArray (``data_offset`` honoured), as a new vector."""

    def __init__(self):
        self._layouts: dict[int, _Layout] = {}

    def __call__(self, raw: bytes):
        lay = self._layouts.get(len(raw))
        if lay is not None and lay.matches(raw):
            n = (lay.size - lay.slots['data']) // 8
            return np.frombuffer(raw, _F8, n, lay.slots['data']).copy()
        msg = deserialize_message(raw, Float64MultiArray)
        data = cv.float64_array_data(msg)
        if msg.layout.data_offset == 0 and len(self._layouts) < 8:
            dims = [(d.label, d.size, d.stride) for d in msg.layout.dim]
            layout = _Layout(float64_array_layout(dims, len(msg.data)))
            if layout.matches(raw):
                self._layouts[layout.size] = layout
        return data


def vector3_reader() -> XyzStampedReader:
    """Return a reader of raw Vector3Stamped messages."""
    return XyzStampedReader(Vector3Stamped)


