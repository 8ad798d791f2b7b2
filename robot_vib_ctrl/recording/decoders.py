"""
Bulk numpy decoders for the fixed message types of a run.

The layout parameters (frame id, joint names, labels, array lengths) are read
from the first message of a topic; the shared layout functions of
:mod:`robot_vib_ctrl.recording.encoders` then give the byte offset of every
value. All messages are viewed at once through a structured dtype, after
checking that each one has exactly the constant bytes of that layout (so a
topic whose names, frame id or lengths change mid-run is reported as not
decodable here and left to the generic decoder).
"""

import struct

import numpy as np

from ..stamps import NS_PER_S
from .encoders import (
    float64_array_layout,
    FLOAT64_MULTI_ARRAY,
    Float64ArrayEncoder,
    JOINT_STATE,
    JOINT_STATE_FIELDS,
    joint_state_layout,
    JointStateEncoder,
    POINT_STAMPED,
    PointStampedEncoder,
    VECTOR3_STAMPED,
    xyz_stamped_layout,
)

_U32 = struct.Struct('<I')


class _Cursor:
    """Walk a CDR message (alignment relative to the byte after the 4-byte header)."""

    def __init__(self, data):
        self.data = data
        self.pos = 4

    def _align(self, size):
        self.pos += -(self.pos - 4) % size

    def skip_stamp(self):
        self.pos += 8

    def uint32(self):
        self._align(4)
        (value,) = _U32.unpack_from(self.data, self.pos)
        self.pos += 4
        return value

    def string(self):
        size = self.uint32()
        if size == 0 or self.pos + size > len(self.data):
            raise ValueError('bad CDR string')
        text = self.data[self.pos:self.pos + size - 1].decode()
        self.pos += size
        return text

    def skip_float64s(self):
        count = self.uint32()
        if count:
            self._align(8)
            self.pos += 8 * count
        return count


def _joint_state(data):
    cursor = _Cursor(data)
    cursor.skip_stamp()
    frame_id = cursor.string()
    names = [cursor.string() for _ in range(cursor.uint32())]
    counts = tuple(cursor.skip_float64s() for _ in JOINT_STATE_FIELDS)
    return joint_state_layout(names, counts, frame_id), {'names': names, 'frame_id': frame_id}


def _float64_array(data):
    cursor = _Cursor(data)
    dims = [(cursor.string(), cursor.uint32(), cursor.uint32()) for _ in range(cursor.uint32())]
    data_offset = cursor.uint32()
    layout = float64_array_layout(dims, cursor.skip_float64s(), data_offset)
    return layout, {'labels': [(label, size) for label, size, _ in dims]}


def _xyz_stamped(data):
    cursor = _Cursor(data)
    cursor.skip_stamp()
    frame_id = cursor.string()
    return xyz_stamped_layout(frame_id), {'frame_id': frame_id}


_EMPTY_XYZ = PointStampedEncoder('').encode(0, (0.0, 0.0, 0.0))
# msgtype -> (layout parser, message parsed when a topic has no messages)
_FIXED = {
    JOINT_STATE: (_joint_state, JointStateEncoder(()).encode(0, (), (), ())),
    FLOAT64_MULTI_ARRAY: (_float64_array, Float64ArrayEncoder().encode(())),
    POINT_STAMPED: (_xyz_stamped, _EMPTY_XYZ),
    VECTOR3_STAMPED: (_xyz_stamped, _EMPTY_XYZ),
}


def has_fast_decoder(msgtype):
    """Return True if decode_fixed() handles msgtype."""
    return msgtype in _FIXED


def decode_fixed(msgtype, messages):
    """
    Decode all messages of one fixed-type topic into arrays.

    Parameters
    ----------
    msgtype : str
        One of the fixed types (see ``has_fast_decoder``).
    messages : list of bytes
        CDR messages, shape (N,).

    Returns
    -------
    tuple or None
        ``(stamp_ns, fields, info)``: header stamps int64 [ns] shape (N,) or
        None for Float64MultiArray; ``fields`` slot name -> float64 array of
        shape (N, n) ('position'/'velocity'/'effort' or 'data'); ``info``
        holds 'names' (JointState), 'labels' (Float64MultiArray, list of
        (label, size)) and/or 'frame_id'. None if the messages do not all
        share the layout of the first one or are malformed.

    """
    parse, empty = _FIXED[msgtype]
    try:
        layout, info = parse(messages[0] if messages else empty)
    except (struct.error, ValueError):  # malformed: left to the generic decoder
        return None
    size = len(layout.template)
    if any(len(m) != size for m in messages):
        return None
    joined = b''.join(messages)
    constant = layout.constant_mask()
    raw = np.frombuffer(joined, np.uint8).reshape(len(messages), size)[:, constant]
    if not (raw == np.frombuffer(layout.template, np.uint8)[constant]).all():
        return None
    records = np.frombuffer(joined, layout.record_dtype())
    fields = {name: np.array(records[name]) for name in layout.slots if name != 'stamp'}
    stamp_ns = None
    if 'stamp' in layout.slots:
        stamp = records['stamp']
        stamp_ns = stamp['sec'].astype(np.int64) * NS_PER_S + stamp['nanosec']
    return stamp_ns, fields, info
