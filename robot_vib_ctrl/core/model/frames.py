"""
The transforms between the links of a URDF, from Pinocchio, and a URDF that any viewer draws.

:class:`LinkTransforms` gives what ``robot_state_publisher`` publishes: one transform per URDF
joint, parent link -> child link.  Fixed joints (and movable joints no joint state names, such
as gripper fingers) never change: :attr:`LinkTransforms.static`; the joints of the joint state
move: :meth:`LinkTransforms.moving`.  Both come from Pinocchio's frame placements of the whole
document (``pin.buildModelFromXML``), never from a kinematics of our own.

:func:`viewer_urdf` replaces mesh geometry (``package://`` files that a recording cannot carry)
by primitives, so a 3D panel shows the arm from the run file alone.
"""

from typing import Sequence
import xml.etree.ElementTree as ET

import numpy as np
from numpy.typing import NDArray
import pinocchio as pin

from .urdf import _read_tree, _root

FloatArray = NDArray[np.float64]

#: radius of the cylinders and spheres :func:`viewer_urdf` draws [m]
VIEWER_RADIUS = 0.03


def _xyz(elem: ET.Element | None) -> FloatArray:
    if elem is None or elem.get('xyz') is None:
        return np.zeros(3)
    return np.array([float(v) for v in elem.get('xyz').split()])


class LinkTransforms:
    """
    Parent -> child transforms of every joint of a URDF, for the joint positions of a state.

    Parameters
    ----------
    urdf : str
        The URDF document (as on ``/robot_description``).
    joints : sequence of str
        Names of the joints a joint state gives, in its order (shape (n,)); each a movable
        joint of the document.

    Attributes
    ----------
    root : str
        The document's root link.
    static : list of (str, str, ndarray)
        ``(parent, child, xyzquat)`` of the joints that never move: fixed joints and movable
        joints not in ``joints`` (at 0, clipped into their limits); ``xyzquat`` is shape (7,),
        translation [m] then quaternion ``x, y, z, w``.
    moving_frames : list of (str, str)
        ``(parent, child)`` of the joints in ``joints``, in the document's order.

    Raises
    ------
    ValueError
        A malformed document (as :func:`~.urdf.parse_urdf` says), Pinocchio cannot build the
        model, or a name of ``joints`` is not a movable joint of the document.

    """

    def __init__(self, urdf: str, joints: Sequence[str]):
        tree = _read_tree(urdf, 'URDF')
        try:
            self.model = pin.buildModelFromXML(urdf)
        except (ValueError, RuntimeError) as exc:
            raise ValueError(f'URDF: Pinocchio could not build the model: {exc}') from None
        self.data = self.model.createData()
        model = self.model
        urdf_joints = [(j.name, j.type, j.parent, j.child) for j in tree.joints.values()]
        self.root = _root(tree)
        names = list(joints)
        unknown = [j for j in names if not model.existJointName(j)]
        if unknown:
            movable = [model.names[i] for i in range(1, model.njoints)]
            raise ValueError(f'URDF: joint state names {unknown} are not movable joints of the '
                             f'document (its movable joints: {movable})')
        # the configuration: joints of the state at their value, the others at 0 in limits
        q = pin.neutral(model)
        for i in range(1, model.njoints):
            jm = model.joints[i]
            if jm.nq == 1:
                q[jm.idx_q] = np.clip(0.0, model.lowerPositionLimit[jm.idx_q],
                                      model.upperPositionLimit[jm.idx_q])
        self._q = q
        self._slots = []                      # (index in the state, idx_q, nq)
        for k, name in enumerate(names):
            jm = model.joints[model.getJointId(name)]
            self._slots.append((k, jm.idx_q, jm.nq))
        self.n = len(names)
        moving = set(names)
        self._frame = {}
        for parent, child in ((p, c) for _, _, p, c in urdf_joints):
            for link in (parent, child):
                if link not in self._frame:
                    self._frame[link] = model.getFrameId(link, pin.FrameType.BODY)
        pin.framesForwardKinematics(model, self.data, q)
        self.static = [(p, c, self._relative(p, c)) for name, _, p, c in urdf_joints
                       if name not in moving]
        self.moving_frames = [(p, c) for name, _, p, c in urdf_joints if name in moving]
        self._moving_ids = [(self._frame[p], self._frame[c]) for p, c in self.moving_frames]

    def _relative(self, parent: str, child: str) -> FloatArray:
        oMf = self.data.oMf
        return pin.SE3ToXYZQUAT(oMf[self._frame[parent]].actInv(oMf[self._frame[child]]))

    def moving(self, q: Sequence[float]) -> FloatArray:
        """
        Return the transforms of the moving joints at the joint positions ``q``.

        Parameters
        ----------
        q : sequence of float, shape (n,)
            Joint positions in the order of ``joints`` [rad].

        Returns
        -------
        ndarray, shape (len(moving_frames), 7)
            One row per :attr:`moving_frames`: translation [m], quaternion ``x, y, z, w``.

        """
        cfg = self._q
        for k, idx, nq in self._slots:
            if nq == 1:
                cfg[idx] = q[k]
            else:                              # a continuous joint: (cos, sin)
                cfg[idx], cfg[idx + 1] = np.cos(q[k]), np.sin(q[k])
        pin.framesForwardKinematics(self.model, self.data, cfg)
        oMf = self.data.oMf
        out = np.empty((len(self._moving_ids), 7))
        for i, (p, c) in enumerate(self._moving_ids):
            out[i] = pin.SE3ToXYZQUAT(oMf[p].actInv(oMf[c]))
        return out


def viewer_urdf(urdf: str) -> str:
    """
    Return the URDF with its mesh geometry replaced by primitives that every viewer draws.

    Kinematics and inertials are kept as they are.  ``<collision>`` elements are removed; a
    ``<visual>`` with a ``<mesh>`` is removed, and a link that had one gets a cylinder from its
    origin to the origin of each child joint (radius :data:`VIEWER_RADIUS`) and a sphere at its
    origin.  A document without meshes is returned unchanged.

    Parameters
    ----------
    urdf : str
        The URDF document.

    Returns
    -------
    str
        The document, meshes replaced.

    Raises
    ------
    ValueError
        A malformed document (as :func:`~.urdf.parse_urdf` says).

    """
    _read_tree(urdf, 'URDF')
    doc = ET.fromstring(urdf)
    if doc.find('.//mesh') is None:
        return urdf
    offsets: dict[str, list[FloatArray]] = {}
    for j in doc.findall('joint'):
        offsets.setdefault(j.find('parent').get('link'), []).append(_xyz(j.find('origin')))
    for link in doc.findall('link'):
        for c in link.findall('collision'):
            link.remove(c)
        meshed = [v for v in link.findall('visual') if v.find('geometry/mesh') is not None]
        if not meshed:
            continue
        for v in meshed:
            link.remove(v)
        _primitive(link, 'sphere', np.zeros(3), np.eye(3), radius=f'{VIEWER_RADIUS * 1.3:g}')
        for seg in offsets.get(link.get('name'), []):
            length = float(np.linalg.norm(seg))
            if length > 1e-6:
                turn = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), seg / length)
                _primitive(link, 'cylinder', seg / 2, turn.matrix(),
                           radius=f'{VIEWER_RADIUS:g}', length=repr(length))
    ET.indent(doc, '  ')
    return '<?xml version="1.0"?>\n' + ET.tostring(doc, encoding='unicode') + '\n'


def _primitive(link: ET.Element, shape: str, xyz: FloatArray, R: FloatArray, **size) -> None:
    visual = ET.SubElement(link, 'visual')
    rpy = pin.rpy.matrixToRpy(np.asarray(R))
    ET.SubElement(visual, 'origin', xyz=' '.join(repr(float(v)) for v in xyz),
                  rpy=' '.join(repr(float(v)) for v in rpy))
    ET.SubElement(ET.SubElement(visual, 'geometry'), shape, **size)
