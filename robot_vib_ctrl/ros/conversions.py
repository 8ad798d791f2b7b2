"""
Conversions between ROS messages and numpy arrays (no node, no rclpy executor needed).

Times on the wire are ``builtin_interfaces/Time``; inside the package they are int nanoseconds
(the run-file convention, :mod:`robot_vib_ctrl.recording.encoders`): ``sec = ns // 10**9``,
``nanosec = ns % 10**9``.  Simulation time ``t`` [s] maps to ``round(t * 1e9)`` ns.
"""

from array import array
from typing import Sequence

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PointStamped, Vector3Stamped
import numpy as np
from numpy.typing import NDArray
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from ..stamps import NS_PER_S

FloatArray = NDArray[np.float64]


# ------------------------------------------------------------------------------------ time
def time_msg(ns: int) -> Time:
    """``builtin_interfaces/Time`` of int nanoseconds (ns >= 0)."""
    return Time(sec=ns // NS_PER_S, nanosec=ns % NS_PER_S)


def stamp_ns(stamp: Time) -> int:
    """Int nanoseconds of a ``builtin_interfaces/Time``."""
    return stamp.sec * NS_PER_S + stamp.nanosec


def clock_msg(ns: int) -> Clock:
    """``rosgraph_msgs/Clock`` at ``ns``."""
    return Clock(clock=time_msg(ns))


# --------------------------------------------------------------------------- float arrays
def to_array(values: FloatArray) -> array:
    """
    Return a float64 vector as the ``array('d')`` rosidl stores float64[] in.

    That array makes the assignment to a message field fast.
    """
    out = array('d')
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
    return out


def from_array(values) -> FloatArray:
    """Return a float64[] message field (``array('d')`` or sequence) as a new numpy vector."""
    if isinstance(values, array):
        return np.frombuffer(values, dtype=np.float64).copy()
    return np.asarray(values, dtype=np.float64).copy()


# --------------------------------------------------------------------------- joint states
def joint_state_msg(ns: int, names: Sequence[str], position: FloatArray, velocity: FloatArray,
                    effort: FloatArray, frame_id: str = '') -> JointState:
    """``sensor_msgs/JointState`` stamped ``ns``."""
    msg = JointState()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = to_array(position)
    msg.velocity = to_array(velocity)
    msg.effort = to_array(effort)
    return msg


class JointOrder:
    """
    Maps ``/joint_states`` (any order of names) to a fixed joint order, by NAME.

    Parameters
    ----------
    joints : sequence of str
        The order wanted (e.g. the controller's, which is also the command order).

    Raises
    ------
    ValueError
        From :meth:`__call__` if a message lacks a wanted joint, names an unknown joint, has
        duplicate names, or its position/velocity arrays do not match its names.

    """

    def __init__(self, joints: Sequence[str]):
        self.joints = tuple(joints)
        self._names: tuple | None = None
        self._index: NDArray[np.intp] | None = None

    def _permutation(self, names: tuple) -> NDArray[np.intp]:
        wanted = set(self.joints)
        missing = [j for j in self.joints if j not in names]
        unknown = [j for j in names if j not in wanted]
        if missing or unknown or len(set(names)) != len(names):
            parts = []
            if missing:
                parts.append(f'missing joints {missing}')
            if unknown:
                parts.append(f'unknown joints {unknown}')
            if len(set(names)) != len(names):
                parts.append('duplicate joint names')
            raise ValueError(f'/joint_states names {list(names)} do not match the expected '
                             f'joints {list(self.joints)}: ' + ', '.join(parts))
        return np.array([names.index(j) for j in self.joints], dtype=np.intp)

    def __call__(self, msg: JointState) -> tuple[FloatArray, FloatArray]:
        """``(q, qd)`` in this order from a JointState message."""
        names = tuple(msg.name)
        if names != self._names:
            self._index = self._permutation(names)
            self._names = names
        q, qd = from_array(msg.position), from_array(msg.velocity)
        n = len(names)
        if q.size != n or qd.size != n:
            raise ValueError(f'/joint_states has {n} names but {q.size} positions and '
                             f'{qd.size} velocities')
        return q[self._index], qd[self._index]


# ----------------------------------------------------------------------- points, vectors
def _stamped_xyz(cls, field: str, ns: int, xyz: FloatArray, frame_id: str):
    msg = cls()
    msg.header.stamp = time_msg(ns)
    msg.header.frame_id = frame_id
    v = getattr(msg, field)
    v.x, v.y, v.z = (float(c) for c in xyz)
    return msg


def point_msg(ns: int, xyz: FloatArray, frame_id: str) -> PointStamped:
    """``geometry_msgs/PointStamped``."""
    return _stamped_xyz(PointStamped, 'point', ns, xyz, frame_id)


def vector3_msg(ns: int, xyz: FloatArray, frame_id: str) -> Vector3Stamped:
    """``geometry_msgs/Vector3Stamped``."""
    return _stamped_xyz(Vector3Stamped, 'vector', ns, xyz, frame_id)


def point_xyz(msg: PointStamped) -> FloatArray:
    """Return the point of a PointStamped as a (3,) vector."""
    p = msg.point
    return np.array([p.x, p.y, p.z])


def vector3_xyz(msg: Vector3Stamped) -> FloatArray:
    """Return the vector of a Vector3Stamped as a (3,) vector."""
    v = msg.vector
    return np.array([v.x, v.y, v.z])


# ------------------------------------------------------------------- Float64MultiArray
def float64_array_msg(data: FloatArray, labels: Sequence[tuple[str, int]] = ()
                      ) -> Float64MultiArray:
    """
    ``std_msgs/Float64MultiArray``, optionally with labelled segments.

    Labelled convention (as :class:`robot_vib_ctrl.recording.Float64ArrayEncoder`): ``data`` is
    the concatenation of segments; ``layout.dim[k]`` = (label, size, stride = size);
    ``data_offset = 0``.  Without labels ``layout.dim`` is empty (a plain command).
    """
    msg = Float64MultiArray()
    if labels:
        size = sum(int(s) for _, s in labels)
        if size != len(data):
            raise ValueError(f'{len(data)} values but labels {list(labels)} describe {size}')
        msg.layout.dim = [MultiArrayDimension(label=str(label), size=int(s), stride=int(s))
                          for label, s in labels]
    msg.layout.data_offset = 0
    msg.data = to_array(data)
    return msg


def float64_array_data(msg: Float64MultiArray) -> FloatArray:
    """Return the data of a Float64MultiArray as a numpy vector (``data_offset`` honoured)."""
    return from_array(msg.data)[msg.layout.data_offset:]


def float64_array_labels(msg: Float64MultiArray) -> list[tuple[str, int]]:
    """Return the labelled segments (label, size) of a Float64MultiArray."""
    return [(d.label, int(d.size)) for d in msg.layout.dim]
