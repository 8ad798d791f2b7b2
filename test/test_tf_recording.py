"""
Run files carry what a 3D viewer needs (/robot_description, /tf_static, /tf) and /x_error.

Read with an independent reader (rosbags) and checked against Pinocchio's forward kinematics
of the recorded URDF: the transforms chained from the root link to the tool give the tool
position of the recorded joint positions, and the frame x_des sits at /x_des.
"""

from pathlib import Path
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
from rosbags.highlevel import AnyReader

from robot_vib_ctrl import topics as T
from robot_vib_ctrl.offline import run_scenario
from robot_vib_ctrl.recording import read_run, recover, TrackingError

DURATION = 0.3


def _ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def read_bag(run_dir):
    """Every message of a run, decoded by rosbags: topic -> [(log time, message)]."""
    out = {}
    with AnyReader([Path(run_dir)]) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
        types = {c.topic: c.msgtype for c in reader.connections}
    return out, types


def chain(static, moving, tool):
    """Compose the transforms from the root link down to ``tool``: an SE3."""
    parent_of = {}
    for tr in static + moving:
        t, r = tr.transform.translation, tr.transform.rotation
        parent_of[tr.child_frame_id] = (tr.header.frame_id, pin.XYZQUATToSE3(
            np.array([t.x, t.y, t.z, r.x, r.y, r.z, r.w])))
    M, link = pin.SE3.Identity(), tool
    while link in parent_of:
        link, P = parent_of[link]
        M = P * M
    return link, M


@pytest.fixture(scope='module', params=['ros', 'panda'])
def run(request, tmp_path_factory):
    """Return an offline run of the paper's DH arm, or of panda (meshes in its URDF)."""
    sets = [f'run.duration={DURATION}']
    if request.param == 'panda':
        sets.append('sim_robot.robot.urdf=panda')
    out = tmp_path_factory.mktemp(request.param) / 'run'
    run_scenario('ros', sets, out=out)
    return out


def test_every_message_decodes_and_the_description_is_there(run):
    msgs, types = read_bag(run)
    assert types[T.ROBOT_DESCRIPTION] == 'std_msgs/msg/String'
    assert types['/tf'] == types['/tf_static'] == 'tf2_msgs/msg/TFMessage'
    assert len(msgs[T.ROBOT_DESCRIPTION]) == 1 and len(msgs['/tf_static']) == 1
    urdf = msgs[T.ROBOT_DESCRIPTION][0][1].data
    doc = ET.fromstring(urdf)
    assert doc.tag == 'robot' and doc.find('.//mesh') is None     # primitives only
    assert doc.find('.//visual/geometry') is not None
    # the first joint state, the description and the static transforms share t = 0
    assert msgs[T.ROBOT_DESCRIPTION][0][0] == msgs['/tf_static'][0][0] == \
        msgs[T.JOINT_STATES][0][0] == 0
    # the package's own reader and recover still take the file
    assert len(read_run(run).get('/tf')) == len(msgs['/tf'])


def test_transforms_agree_with_the_urdf_kinematics(run):
    msgs, _ = read_bag(run)
    urdf = msgs[T.ROBOT_DESCRIPTION][0][1].data
    model = pin.buildModelFromXML(urdf)
    data = model.createData()
    static = msgs['/tf_static'][0][1].transforms
    joints = {_ns(m.header.stamp): m for _, m in msgs[T.JOINT_STATES]}
    x_des = {_ns(m.header.stamp): m.point for _, m in msgs[T.X_DES]}
    gt = {_ns(m.header.stamp): m.point for _, m in msgs[T.GT_EE_POSITION]}
    # the tool: the URDF frame the sim measures x at (its ground-truth x at q = recorded q)
    tool = {'robot_vib_ctrl_arm': 'tool0', 'panda': 'panda_hand'}[doc_name(urdf)]
    tool_id = model.getFrameId(tool, pin.FrameType.BODY)
    arm_stamps, goal_stamps = [], []
    for _, msg in msgs['/tf']:
        stamps = {_ns(tr.header.stamp) for tr in msg.transforms}
        assert len(stamps) == 1
        ns = stamps.pop()
        if msg.transforms[0].child_frame_id == 'x_des':
            goal_stamps.append(ns)
            (tr,) = msg.transforms
            assert tr.header.frame_id == T.BASE_FRAME
            t, p = tr.transform.translation, x_des[ns]
            assert (t.x, t.y, t.z) == (p.x, p.y, p.z)
            continue
        arm_stamps.append(ns)
        js = joints[ns]
        q = pin.neutral(model)
        for name, value in zip(js.name, js.position, strict=True):
            q[model.joints[model.getJointId(name)].idx_q] = value
        pin.framesForwardKinematics(model, data, q)
        root, M = chain(list(static), list(msg.transforms), tool)
        assert root == model.frames[1].name                  # the URDF's root link
        np.testing.assert_allclose(M.translation, data.oMf[tool_id].translation, rtol=0,
                                   atol=1e-9)
        np.testing.assert_allclose(M.rotation, data.oMf[tool_id].rotation, rtol=0, atol=1e-9)
        g = gt[ns]
        np.testing.assert_allclose(M.translation, [g.x, g.y, g.z], rtol=0, atol=1e-9)
    # 100 Hz of simulation time: every 10th joint state, from t = 0, and x_des likewise
    expected = [k * 10_000_000 for k in range(round(DURATION * 100) + 1)]
    assert arm_stamps == goal_stamps == expected
    # base_link, the frame of x and x_des, is in the tree
    children = {tr.child_frame_id for tr in static} | {tr.child_frame_id
                                                        for tr in msgs['/tf'][0][1].transforms}
    assert T.BASE_FRAME in children | {model.frames[1].name}


def test_the_error_is_x_minus_x_des_at_the_tf_rate(run):
    msgs, types = read_bag(run)
    assert types[T.X_ERROR] == 'geometry_msgs/msg/Vector3Stamped'
    x = {_ns(m.header.stamp): m.point for _, m in msgs[T.EE_POSITION]}
    x_des = {_ns(m.header.stamp): m.point for _, m in msgs[T.X_DES]}
    stamps = []
    for t, msg in msgs[T.X_ERROR]:
        ns = _ns(msg.header.stamp)
        assert t == ns and msg.header.frame_id == T.BASE_FRAME
        v, p, d = msg.vector, x[ns], x_des[ns]
        assert (v.x, v.y, v.z) == (p.x - d.x, p.y - d.y, p.z - d.z)
        stamps.append(ns)
    assert stamps == [k * 10_000_000 for k in range(round(DURATION * 100) + 1)]


def test_the_error_pairs_x_with_the_newest_x_des_not_after_it_in_either_arrival_order():
    def errors(events):
        err, out = TrackingError(rate=0), []
        for kind, ns, xyz in events:
            out += getattr(err, kind)(ns, xyz)
        out += err.finish()
        return [(ns, _vector(data)) for ns, data in out]

    x_first = [('x', 0, [1, 1, 1]), ('x_des', 0, [0, 0, 0]), ('x', 10, [2, 2, 2]),
               ('x', 20, [3, 3, 3]), ('x_des', 20, [1, 0, 0]), ('x', 30, [4, 4, 4])]
    x_des_first = [('x_des', 0, [0, 0, 0]), ('x', 0, [1, 1, 1]), ('x', 10, [2, 2, 2]),
                   ('x_des', 20, [1, 0, 0]), ('x', 20, [3, 3, 3]), ('x', 30, [4, 4, 4])]
    expected = [(0, (1, 1, 1)), (10, (2, 2, 2)), (20, (2, 3, 3)), (30, (3, 4, 4))]
    assert errors(x_first) == errors(x_des_first) == expected
    # an x older than every x_des has no error; the rate keeps the first x of each period
    assert errors([('x', 0, [1, 1, 1]), ('x_des', 5, [0, 0, 0]), ('x', 5, [1, 2, 3])]) == \
        [(5, (1, 2, 3))]
    err, kept = TrackingError(rate=100), []
    for k in range(25):
        ns = k * 1_000_000
        kept += [n for n, _ in err.x_des(ns, [0, 0, 0]) + err.x(ns, [0, 0, 0])]
    assert kept == [0, 10_000_000, 20_000_000]


def _vector(cdr):
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    v = store.deserialize_cdr(cdr, 'geometry_msgs/msg/Vector3Stamped').vector
    return (v.x, v.y, v.z)


def doc_name(urdf):
    return ET.fromstring(urdf).get('name')


def test_recover_keeps_the_transforms(run, tmp_path):
    report = recover(run, tmp_path / 'copy')
    assert report.complete
    msgs, _ = read_bag(tmp_path / 'copy')
    assert len(msgs['/tf_static']) == 1 and len(msgs[T.ROBOT_DESCRIPTION]) == 1
    assert len(msgs['/tf']) == report.per_topic['/tf']
