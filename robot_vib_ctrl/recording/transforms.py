"""
What a 3D viewer needs of a run: ``/robot_description``, ``/tf_static`` and ``/tf``.

:class:`RunTransforms` turns the robot's URDF and its joint states into the messages that
``robot_state_publisher`` would publish, as CDR bytes (written to a :class:`RunWriter` if one is
given, and returned for a live view):

- ``/robot_description`` (std_msgs/msg/String): the URDF with meshes replaced by primitives
  (:func:`robot_vib_ctrl.core.viewer_urdf`), so the arm shows from the run file alone; once.
- ``/tf_static`` (tf2_msgs/msg/TFMessage): fixed joints, joints no joint state moves (gripper
  fingers, at 0), and ``base_link`` (:data:`robot_vib_ctrl.topics.BASE_FRAME`, the frame of x
  and x_des) on the URDF's root link when they differ; once, at the first joint state.
- ``/tf``: the moving joints at joint-state stamps, and the frame :data:`X_DES_FRAME` (child of
  ``base_link`` at x_des, no rotation) at x_des stamps; at most ``rate`` Hz of simulation time
  each (the first sample at or after each multiple of 1/rate; 0: every sample).

Every transform is stamped with the simulation time of its sample (viewers look transforms up
by ``header.stamp``), and logged at that time.

:class:`TrackingError` adds what the shipped layout's error plot reads: ``/x_error``
(geometry_msgs/msg/Vector3Stamped in ``base_link``), x - x_des at x's stamps, at the same rate.
"""

from collections import deque

from .. import topics as T
from ..core import LinkTransforms, viewer_urdf
from ..stamps import NS_PER_S
from .encoders import STRING, TF_MESSAGE, TFMessageEncoder, Vector3StampedEncoder
from .writer import string_cdr

TF = '/tf'
TF_STATIC = '/tf_static'
#: child frame of ``base_link`` at the desired point x_des
X_DES_FRAME = 'x_des'
#: default rate of /tf in run files [Hz of simulation time] (bench/bench_recording.py: the
#: cost per sample; 0 = every joint state)
DEFAULT_TF_RATE = 100.0
_IDENTITY = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0)


class Decimator:
    """
    At most ``rate`` samples per second of stamps: the first at or after each multiple of 1/rate.

    ``rate`` 0 keeps every sample.  Stamps must not decrease.
    """

    def __init__(self, rate: float):
        if rate < 0:
            raise ValueError(f'a rate must be >= 0 Hz, got {rate}')
        self.period_ns = round(NS_PER_S / rate) if rate > 0 else 0
        self._next = None

    def due(self, stamp_ns: int) -> bool:
        """Tell whether the sample at ``stamp_ns`` is kept (and, if so, note it)."""
        if self._next is not None and stamp_ns < self._next:
            return False
        if self.period_ns:
            self._next = (stamp_ns // self.period_ns + 1) * self.period_ns
        return True


class RunTransforms:
    """
    ``/robot_description``, ``/tf_static`` and ``/tf`` of a run (see the module docstring).

    Parameters
    ----------
    urdf : str
        The robot's URDF (as on ``/robot_description``).
    joints : sequence of str
        The joint names of its joint states, in their order.
    writer : RunWriter, optional
        Where to write the messages (None: only returned).
    rate : float
        Rate of ``/tf`` [Hz of simulation time]; 0: every sample.
    base_frame : str
        Frame of x and x_des; attached to the URDF's root link when the names differ.

    Raises
    ------
    ValueError
        A bad URDF, or joint names that are not its movable joints.

    """

    def __init__(self, urdf, joints, writer=None, rate=DEFAULT_TF_RATE,
                 base_frame=T.BASE_FRAME):
        links = LinkTransforms(urdf, joints)
        self.links, self.writer, self.base_frame = links, writer, base_frame
        static = [(p, c, tuple(x)) for p, c, x in links.static]
        if base_frame != links.root and base_frame not in {c for _, c, _ in static} | {
                c for _, c in links.moving_frames}:
            static.append((links.root, base_frame, _IDENTITY))
        self._static = static
        self._static_encoder = (TFMessageEncoder([(p, c) for p, c, _ in static])
                                if static else None)
        self._moving = TFMessageEncoder(links.moving_frames) if links.moving_frames else None
        self._x_des = TFMessageEncoder([(base_frame, X_DES_FRAME)])
        self._joints_due, self._x_des_due = Decimator(rate), Decimator(rate)
        #: the /robot_description message (primitives only), CDR
        self.description = string_cdr(viewer_urdf(urdf))
        self.started = False
        self.static_message = None

    def _write(self, topic, msgtype, ns, data):
        if self.writer is not None:
            self.writer.write(topic, msgtype, ns, data)
        return data

    def start(self, stamp_ns: int) -> list:
        """
        Write ``/robot_description`` and ``/tf_static`` at ``stamp_ns``; once.

        Returns
        -------
        list of (str, str, bytes)
            ``(topic, msgtype, cdr)`` written (empty after the first call).

        """
        if self.started:
            return []
        self.started = True
        out = [(T.ROBOT_DESCRIPTION, STRING, self.description)]
        if self._static_encoder is not None:
            self.static_message = self._static_encoder.encode(
                stamp_ns, [x for _, _, x in self._static])
            out.append((TF_STATIC, TF_MESSAGE, self.static_message))
        for topic, msgtype, data in out:
            self._write(topic, msgtype, stamp_ns, data)
        return out

    def joint_state_due(self, stamp_ns: int) -> bool:
        """Tell whether the joint state at ``stamp_ns`` gets transforms (note it if so)."""
        return self._moving is not None and self._joints_due.due(stamp_ns)

    def joint_state(self, stamp_ns: int, q) -> bytes:
        """
        Write the ``/tf`` of the joint positions ``q`` [rad] at ``stamp_ns``; return its CDR.

        Call it for the samples :meth:`joint_state_due` keeps (after :meth:`start`).
        """
        return self._write(TF, TF_MESSAGE, stamp_ns,
                           self._moving.encode(stamp_ns, self.links.moving(q)))

    def x_des_due(self, stamp_ns: int) -> bool:
        """Tell whether the x_des sample at ``stamp_ns`` gets a transform (note it if so)."""
        return self._x_des_due.due(stamp_ns)

    def x_des(self, stamp_ns: int, xyz) -> bytes:
        """Write the ``/tf`` of the frame x_des at ``xyz`` [m] at ``stamp_ns``; return its CDR."""
        x, y, z = (float(v) for v in xyz)
        return self._write(TF, TF_MESSAGE, stamp_ns,
                           self._x_des.encode(stamp_ns, [(x, y, z, *_IDENTITY[3:])]))


class TrackingError:
    """
    ``/x_error``: x - x_des [m] at x's stamps, at most ``rate`` Hz of them (0: every sample).

    An x sample pairs with the newest x_des stamped not after it (offline: the one of its tick),
    and is decided once an x_des stamped at or after it is in, or at :meth:`finish`.  So the
    errors do not depend on which of the two topics arrives first.  An x older than every x_des
    gets no error.

    Parameters
    ----------
    writer : RunWriter, optional
        Where to write the messages (None: only returned).
    rate : float
        At most this many errors per second of x stamps [Hz]; 0: every x.
    read : callable, optional
        Turns what :meth:`x` and :meth:`x_des` are given into ``xyz`` (e.g. a CDR reader, so
        that only the paired samples are decoded); default: they are given ``xyz``.
    base_frame : str
        Frame of x and x_des, and of the error.

    """

    msgtype = Vector3StampedEncoder.msgtype
    #: x_des samples kept for x samples still to come
    MAX_PENDING = 4096

    def __init__(self, writer=None, rate=DEFAULT_TF_RATE, read=None, base_frame=T.BASE_FRAME):
        self.writer = writer
        self._read = read if read is not None else _xyz
        self._due = Decimator(rate)
        self._x_des = deque(maxlen=self.MAX_PENDING)     # (stamp, sample)
        self._x = deque(maxlen=self.MAX_PENDING)         # (stamp, sample) not yet decided
        self._encoder = Vector3StampedEncoder(base_frame)

    def x_des(self, stamp_ns: int, sample) -> list:
        """Take an x_des sample; return the ``(stamp, CDR)`` of the errors it decides."""
        self._x_des.append((stamp_ns, sample))
        return self._pair(last=False) if self._x else []

    def x(self, stamp_ns: int, sample) -> list:
        """Take an x sample; return the ``(stamp, CDR)`` of the errors decided (this one's too)."""
        if not self._due.due(stamp_ns):
            return []
        self._x.append((stamp_ns, sample))
        return self._pair(last=False)

    def finish(self) -> list:
        """Decide every x still waiting, with the newest x_des before it; return the errors."""
        return self._pair(last=True)

    def _pair(self, last: bool) -> list:
        out, ref, pending = [], self._x_des, self._x
        while pending and ref:
            ns, x = pending[0]
            if not last and ref[-1][0] < ns:
                break                          # an x_des at or before ns may still come
            pending.popleft()
            while len(ref) > 1 and ref[1][0] <= ns:
                ref.popleft()
            if ref[0][0] > ns:
                continue                       # x before every x_des: no error
            x, xd = self._read(x), self._read(ref[0][1])
            data = self._encoder.encode(ns, [a - b for a, b in zip(x, xd, strict=True)])
            if self.writer is not None:
                self.writer.write(T.X_ERROR, self.msgtype, ns, data)
            out.append((ns, data))
        if last:
            pending.clear()
        return out


def _xyz(sample):
    return [float(v) for v in sample]
