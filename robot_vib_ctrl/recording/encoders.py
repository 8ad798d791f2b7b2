"""
Fast CDR encoders for the fixed message types of a run.

Every message is little-endian plain CDR (XCDR1) with the 4-byte
encapsulation header ``00 01 00 00``; alignment is relative to the first byte
after that header. For a given set of joint names, frame id, labels and array
lengths the byte layout of a message never changes, so each layout is
computed once (:class:`CdrLayout`) and a message is then a single
``struct.Struct.pack`` call. The same layouts drive the bulk decoders in
:mod:`robot_vib_ctrl.recording.decoders`, so encoding and decoding cannot
drift apart.

Times are int nanoseconds; a stamp is split as ``sec = ns // 10**9``,
``nanosec = ns % 10**9``.
"""

import struct

import numpy as np

from ..stamps import NS_PER_S

JOINT_STATE = 'sensor_msgs/msg/JointState'
FLOAT64_MULTI_ARRAY = 'std_msgs/msg/Float64MultiArray'
POINT_STAMPED = 'geometry_msgs/msg/PointStamped'
VECTOR3_STAMPED = 'geometry_msgs/msg/Vector3Stamped'
TF_MESSAGE = 'tf2_msgs/msg/TFMessage'
STRING = 'std_msgs/msg/String'

ENCAPSULATION = b'\x00\x01\x00\x00'
JOINT_STATE_FIELDS = ('position', 'velocity', 'effort')

_U32 = struct.Struct('<I')
_STAMP_DTYPE = np.dtype([('sec', '<i4'), ('nanosec', '<u4')])


class CdrLayout:
    """
    Byte layout of a CDR message whose variable parts all have fixed sizes.

    The message is a template of constant bytes (encapsulation header,
    strings, sequence lengths, padding) with named slots for the values that
    change from message to message: the header stamp and float64 arrays.
    A layout must end with a slot.

    Attributes
    ----------
    template : bytearray
        Whole message with zeros in the slots; ``len(template)`` is the
        message size in bytes.
    slots : dict[str, tuple[int, numpy.dtype]]
        Slot name -> (byte offset in the message, dtype of the slot value).
        ``'stamp'`` has fields ``sec`` (int32) and ``nanosec`` (uint32);
        float64 array slots have dtype ``('<f8', (n,))``.

    """

    def __init__(self):
        self.template = bytearray(ENCAPSULATION)
        self.slots = {}
        self._fmt = '<'
        self._consts = []
        self._run_start = 0

    def _align(self, size):
        self.template += bytes(-(len(self.template) - len(ENCAPSULATION)) % size)

    def uint32(self, value):
        """Append a constant uint32."""
        self._align(4)
        self.template += _U32.pack(value)

    def string(self, text):
        """Append a constant string (length with NUL, UTF-8 bytes, NUL)."""
        data = text.encode() + b'\x00'
        self.uint32(len(data))
        self.template += data

    def stamp(self, name='stamp'):
        """Append a builtin_interfaces/Time slot (default name ``'stamp'``)."""
        self._slot(name, 4, 'iI', _STAMP_DTYPE)

    def float64s(self, name, count, *, sequence=True):
        """
        Append a slot of ``count`` float64 values.

        Parameters
        ----------
        name : str
            Slot name.
        count : int
            Number of values (fixed for this layout).
        sequence : bool
            True for a ``float64[]`` sequence (preceded by its uint32 length),
            False for consecutive float64 fields such as a Point.

        """
        if sequence:
            self.uint32(count)
        # An empty sequence has no element, hence no alignment padding.
        self._slot(name, 8 if count else 1, f'{count}d', np.dtype(('<f8', (count,))))

    def _slot(self, name, alignment, fmt, dtype):
        self._align(alignment)
        self._consts.append(bytes(self.template[self._run_start:]))
        self._fmt += f'{len(self._consts[-1])}s{fmt}'
        self.slots[name] = (len(self.template), dtype)
        self.template += bytes(dtype.itemsize)
        self._run_start = len(self.template)

    def packer(self):
        """
        Return the packing function and the constant runs between slots.

        Returns
        -------
        pack : callable
            ``pack(c0, *slot0_values, c1, *slot1_values, ...) -> bytes``.
        consts : tuple[bytes, ...]
            Constant byte runs ``c0, c1, ...``, one before each slot.

        """
        assert self._run_start == len(self.template), 'a layout must end with a slot'
        return struct.Struct(self._fmt).pack, tuple(self._consts)

    def constant_mask(self):
        """Return a bool array, shape (len(template),), True outside the slots."""
        mask = np.ones(len(self.template), bool)
        for offset, dtype in self.slots.values():
            mask[offset:offset + dtype.itemsize] = False
        return mask

    def record_dtype(self):
        """Return a structured numpy dtype viewing one whole message."""
        names = list(self.slots)
        return np.dtype({
            'names': names,
            'formats': [self.slots[n][1] for n in names],
            'offsets': [self.slots[n][0] for n in names],
            'itemsize': len(self.template),
        })


def _header_layout(frame_id):
    """Start a layout with std_msgs/Header (stamp slot, constant frame_id)."""
    layout = CdrLayout()
    layout.stamp()
    layout.string(frame_id)
    return layout


def joint_state_layout(names, counts, frame_id=''):
    """
    Layout of a sensor_msgs/msg/JointState.

    Parameters
    ----------
    names : sequence of str
        Joint names, shape (n,).
    counts : tuple[int, int, int]
        Lengths of position, velocity and effort.
    frame_id : str
        Header frame id.

    """
    layout = _header_layout(frame_id)
    layout.uint32(len(names))
    for name in names:
        layout.string(name)
    for field, count in zip(JOINT_STATE_FIELDS, counts, strict=True):
        layout.float64s(field, count)
    return layout


def float64_array_layout(dims, count, data_offset=0):
    """
    Layout of a std_msgs/msg/Float64MultiArray.

    Parameters
    ----------
    dims : sequence of (str, int, int)
        ``layout.dim`` entries as (label, size, stride).
    count : int
        Length of ``data``.
    data_offset : int
        ``layout.data_offset``.

    """
    layout = CdrLayout()
    layout.uint32(len(dims))
    for label, size, stride in dims:
        layout.string(label)
        layout.uint32(size)
        layout.uint32(stride)
    layout.uint32(data_offset)
    layout.float64s('data', count)
    return layout


def xyz_stamped_layout(frame_id):
    """Layout of geometry_msgs/msg/PointStamped or Vector3Stamped (slot 'data')."""
    layout = _header_layout(frame_id)
    layout.float64s('data', 3, sequence=False)
    return layout


def tf_message_layout(frames):
    """
    Layout of a tf2_msgs/msg/TFMessage.

    Parameters
    ----------
    frames : sequence of (str, str)
        ``(frame_id, child_frame_id)`` of each transform; transform k has the slots
        ``stamp<k>`` and ``transform<k>`` (translation x, y, z, then rotation x, y, z, w).

    """
    if not frames:
        raise ValueError('a TFMessage layout needs at least one transform')
    layout = CdrLayout()
    layout.uint32(len(frames))
    for k, (parent, child) in enumerate(frames):
        layout.stamp(f'stamp{k}')
        layout.string(parent)
        layout.string(child)
        layout.float64s(f'transform{k}', 7, sequence=False)
    return layout


def _values(values):
    """Return a float sequence struct can unpack quickly (ndarray -> list)."""
    return values.tolist() if isinstance(values, np.ndarray) else values


class JointStateEncoder:
    """
    Encoder for sensor_msgs/msg/JointState with fixed joint names.

    Parameters
    ----------
    names : sequence of str
        Joint names, shape (n,).
    frame_id : str
        Header frame id.

    """

    msgtype = JOINT_STATE

    def __init__(self, names, frame_id=''):
        self.names = tuple(names)
        self.frame_id = frame_id
        self._packers = {}

    def _packer(self, counts):
        n = len(self.names)
        if any(count not in (0, n) for count in counts):
            raise ValueError(
                f'JointState position/velocity/effort must have {n} values (one per '
                f'joint) or none; got lengths {counts}')
        packer = joint_state_layout(self.names, counts, self.frame_id).packer()
        self._packers[counts] = packer
        return packer

    def encode(self, stamp_ns, position, velocity, effort):
        """
        Encode one message.

        Parameters
        ----------
        stamp_ns : int
            Header stamp [ns].
        position, velocity, effort : sequence of float
            Joint values, each shape (n,) or empty; units rad, rad/s, N m.

        Returns
        -------
        bytes
            CDR message with encapsulation header.

        """
        p, v, e = _values(position), _values(velocity), _values(effort)
        counts = (len(p), len(v), len(e))
        pack, (c0, c1, c2, c3) = self._packers.get(counts) or self._packer(counts)
        sec, nsec = divmod(stamp_ns, NS_PER_S)
        return pack(c0, sec, nsec, c1, *p, c2, *v, c3, *e)


class Float64ArrayEncoder:
    """
    Encoder for std_msgs/msg/Float64MultiArray.

    Labelled layout convention: the data is the concatenation of labelled
    segments; ``layout.dim[k]`` describes segment k with ``label``,
    ``size = stride = segment length``, and ``layout.data_offset = 0``.
    Without labels, ``layout.dim`` is empty and the data length may vary.

    Parameters
    ----------
    labels : sequence of (str, int), optional
        Segments as (label, length); the data must then have
        ``sum(length)`` values.

    """

    msgtype = FLOAT64_MULTI_ARRAY

    def __init__(self, labels=None):
        self.labels = tuple((str(label), int(size)) for label, size in labels or ())
        self._packers = {}

    def _packer(self, count):
        size = sum(s for _, s in self.labels)
        if self.labels and count != size:
            raise ValueError(
                f'Float64MultiArray data has {count} values but labels {self.labels} '
                f'describe {size}')
        dims = [(label, s, s) for label, s in self.labels]
        packer = float64_array_layout(dims, count).packer()
        self._packers[count] = packer
        return packer

    def encode(self, data):
        """
        Encode one message.

        Parameters
        ----------
        data : sequence of float
            Values, shape (k,).

        Returns
        -------
        bytes
            CDR message with encapsulation header.

        """
        d = _values(data)
        pack, (c0,) = self._packers.get(len(d)) or self._packer(len(d))
        return pack(c0, *d)


class PointStampedEncoder:
    """
    Encoder for geometry_msgs/msg/PointStamped with a fixed frame id.

    Parameters
    ----------
    frame_id : str
        Header frame id.

    """

    msgtype = POINT_STAMPED

    def __init__(self, frame_id):
        self.frame_id = frame_id
        self._pack, (self._c0, self._c1) = xyz_stamped_layout(frame_id).packer()

    def encode(self, stamp_ns, xyz):
        """
        Encode one message.

        Parameters
        ----------
        stamp_ns : int
            Header stamp [ns].
        xyz : sequence of float
            Coordinates, shape (3,).

        Returns
        -------
        bytes
            CDR message with encapsulation header.

        """
        x, y, z = _values(xyz)
        sec, nsec = divmod(stamp_ns, NS_PER_S)
        return self._pack(self._c0, sec, nsec, self._c1, x, y, z)


class Vector3StampedEncoder(PointStampedEncoder):
    """
    Encoder for geometry_msgs/msg/Vector3Stamped with a fixed frame id.

    Same wire layout as PointStamped; see :class:`PointStampedEncoder`.
    """

    msgtype = VECTOR3_STAMPED


class TFMessageEncoder:
    """
    Encoder for tf2_msgs/msg/TFMessage with fixed frame ids, every transform at one stamp.

    Parameters
    ----------
    frames : sequence of (str, str)
        ``(frame_id, child_frame_id)`` of each transform, shape (k,).

    """

    msgtype = TF_MESSAGE

    def __init__(self, frames):
        self.frames = tuple((str(p), str(c)) for p, c in frames)
        self._pack, self._consts = tf_message_layout(self.frames).packer()

    def encode(self, stamp_ns, transforms):
        """
        Encode one message.

        Parameters
        ----------
        stamp_ns : int
            Header stamp of every transform [ns].
        transforms : array_like, shape (k, 7)
            Per transform: translation [m], then the rotation quaternion x, y, z, w.

        Returns
        -------
        bytes
            CDR message with encapsulation header.

        """
        rows = np.asarray(transforms, float).tolist()
        if len(rows) != len(self.frames) or any(len(r) != 7 for r in rows):
            raise ValueError(f'TFMessage: {len(self.frames)} transforms of 7 values expected, '
                             f'got shape {np.shape(transforms)}')
        sec, nsec = divmod(stamp_ns, NS_PER_S)
        args = []
        for c_stamp, c_frames, row in zip(self._consts[::2], self._consts[1::2], rows,
                                               strict=True):
            args += (c_stamp, sec, nsec, c_frames, *row)
        return self._pack(*args)
