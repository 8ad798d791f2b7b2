"""
The live view: a WebSocket client (subprotocol foxglove.sdk.v1) on a launched run.

The recorder serves the run on 127.0.0.1 (port 0: any free one, from its log line).  The client
checks the advertised channels, subscribes, and gets joint states at the live rate (100 Hz of
simulation time, counted on the messages' own times: no wall-clock threshold), the URDF and the
robot mode (sent again on subscribing: the server does not latch) and transforms.  A client of
the older subprotocol foxglove.websocket.v1 is refused by the server and served by the bridge
on ``live_compat_port``.  A busy port is one clear line.
"""

import json
import re
import socket
import struct
import threading
import time

import numpy as np
import pytest
from rosbags.typesys import get_typestore, Stores

from robot_vib_ctrl import topics as T
from robot_vib_ctrl.recording import read_run
from robot_vib_ctrl.ros.live import LiveError, LiveView

websockets = pytest.importorskip('websockets.sync.client')
#: simulated (and, in realtime mode, wall) seconds of the run
DURATION = 10.0
#: wall seconds the client listens
LISTEN = 3.0
LIVE_RATE = 100.0
EXPECTED = {T.JOINT_STATES, T.EE_POSITION, T.X_DES, T.COMMANDS, T.ROBOT_MODE, '/tf',
            '/tf_static', T.ROBOT_DESCRIPTION, T.X_ERROR}


def _connect(url, protocol='foxglove.sdk.v1'):
    return websockets.connect(url, subprotocols=[protocol], proxy=None, open_timeout=20,
                              max_size=None)


def _advertised(ws):
    """Return the server info and the channels (by topic) once EXPECTED are advertised."""
    channels, info = {}, None
    deadline = time.monotonic() + 20
    while not EXPECTED <= set(channels) and time.monotonic() < deadline:
        msg = json.loads(ws.recv(timeout=20))
        if msg['op'] == 'serverInfo':
            info = msg
        elif msg['op'] == 'advertise':
            channels.update({c['topic']: c for c in msg['channels']})
    return info, channels


def _listen(ws, seconds):
    """Return the text and binary frames received within ``seconds`` of wall time."""
    texts, frames = [], []
    end = time.monotonic() + seconds
    while (left := end - time.monotonic()) > 0:
        try:
            msg = ws.recv(timeout=left)
        except TimeoutError:
            break
        (texts if isinstance(msg, str) else frames).append(msg)
    return texts, frames


@pytest.fixture(scope='module')
def live_run(launch_run, tmp_path_factory):
    """Yield (url, result, thread) of a realtime run with the live view, launched in the thread."""
    logdir = tmp_path_factory.mktemp('live')
    url, result = [], {}
    announced = threading.Event()

    def on_live(line):
        url.extend(re.findall(r'ws://127\.0\.0\.1:\d+', line))   # the server, the bridge
        announced.set()

    def run():
        result['res'] = launch_run(logdir, 'ros', [], DURATION, mode='realtime',
                                   node_params={'recorder': {'live': True, 'live_port': 0,
                                                             'live_compat_port': 0}},
                                   on_live=on_live, timeout=120.0)
        announced.set()
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    assert announced.wait(90), 'the recorder never logged its live view'
    assert len(url) == 2, f'the launch ended without a live view and its bridge: {result}'
    yield url[0], result, thread, url[1]
    thread.join(150)


def test_the_server_refuses_the_older_subprotocol(live_run):
    url = live_run[0]
    with pytest.raises(Exception, match='400'):      # older Lichtblick offers only this one
        with _connect(url, 'foxglove.websocket.v1'):
            pass


def test_an_older_viewer_is_served_through_the_bridge(live_run):
    with _connect(live_run[3], 'foxglove.websocket.v1') as ws:
        assert ws.subprotocol == 'foxglove.websocket.v1'
        info, channels = _advertised(ws)
        assert info is not None and info['name'] == 'robot_vib_ctrl'
        assert EXPECTED <= set(channels), sorted(channels)
        ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': 7, 'channelId': channels[T.JOINT_STATES]['id']}]}))
        data, deadline = [], time.monotonic() + 30     # the run may not be ticking yet
        while len(data) < 10 and time.monotonic() < deadline:
            _, frames = _listen(ws, 1.0)
            data += [f for f in frames if f[0] == 1 and struct.unpack_from('<I', f, 1)[0] == 7]
    assert len(data) >= 10, f'{len(data)} joint states through the bridge in 30 s'
    msg = get_typestore(Stores.ROS2_JAZZY).deserialize_cdr(bytes(data[-1][13:]),
                                                           'sensor_msgs/msg/JointState')
    assert list(msg.name) == [f'joint{i}' for i in range(1, 6)]


def test_the_viewer_sees_the_channels_the_urdf_and_joint_states_at_the_live_rate(live_run):
    url, result, thread, _ = live_run
    store = get_typestore(Stores.ROS2_JAZZY)
    with _connect(url) as ws:
        assert ws.subprotocol == 'foxglove.sdk.v1'
        info, channels = _advertised(ws)
        assert EXPECTED <= set(channels), sorted(channels)
        assert info is not None and 'time' in info['capabilities']
        for c in channels.values():
            assert c['encoding'] == 'cdr' and c['schemaEncoding'] == 'ros2msg', c
        assert channels['/tf']['schemaName'] == 'tf2_msgs/msg/TFMessage'
        subscribe = [T.JOINT_STATES, T.ROBOT_DESCRIPTION, '/tf', '/tf_static', T.X_ERROR,
                     T.ROBOT_MODE]
        ws.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': k, 'channelId': channels[t]['id']} for k, t in enumerate(subscribe)]}))
        _, frames = _listen(ws, LISTEN)
    got = {t: [] for t in subscribe}
    clock = []
    for f in frames:
        if f[0] == 1:                                       # message data
            sub, log_time = struct.unpack_from('<IQ', f, 1)
            got[subscribe[sub]].append((log_time, bytes(f[13:])))
        elif f[0] == 2:                                     # time
            clock.append(struct.unpack_from('<Q', f, 1)[0])
    # the URDF, sent again to this subscriber (it was published before it came)
    assert got[T.ROBOT_DESCRIPTION], 'no /robot_description after subscribing'
    urdf = store.deserialize_cdr(got[T.ROBOT_DESCRIPTION][0][1], 'std_msgs/msg/String').data
    assert urdf.lstrip().startswith('<?xml') and '<robot' in urdf
    assert got['/tf_static'] and got['/tf']
    # the robot mode, published once at the start, likewise
    assert got[T.ROBOT_MODE], 'no robot mode after subscribing'
    mode = store.deserialize_cdr(got[T.ROBOT_MODE][0][1], 'std_msgs/msg/String').data
    assert mode == 'RUNNING', mode
    tf = store.deserialize_cdr(got['/tf'][-1][1], 'tf2_msgs/msg/TFMessage')
    assert tf.transforms[0].header.frame_id
    # joint states at 100 Hz of simulation time (the live rate), stamped with it
    js = got[T.JOINT_STATES]
    assert len(js) >= 20, f'{len(js)} joint states in {LISTEN} s'
    msg = store.deserialize_cdr(js[-1][1], 'sensor_msgs/msg/JointState')
    assert list(msg.name) == [f'joint{i}' for i in range(1, 6)]
    span = (js[-1][0] - js[0][0]) * 1e-9
    assert len(js) <= span * LIVE_RATE + 2                  # never above the live rate
    assert len(js) >= 0.5 * span * LIVE_RATE, (len(js), span)
    assert clock, 'no time broadcast'
    # the tracking error, as the run file has it (x - x_des at the /tf rate)
    assert got[T.X_ERROR], 'no /x_error'
    err = store.deserialize_cdr(got[T.X_ERROR][-1][1], 'geometry_msgs/msg/Vector3Stamped')
    assert err.header.frame_id == T.BASE_FRAME
    thread.join(150)
    res = result['res']
    assert res.returncodes['recorder'] == 0, res.log('recorder')[-2000:]
    assert 'Traceback' not in res.log('recorder')
    run = read_run(res.run_dir)
    x, x_des, e = (run.get(t) for t in (T.EE_POSITION, T.X_DES, T.X_ERROR))
    assert len(e.t_ns) >= 0.9 * DURATION * 100 and e.frame_id == T.BASE_FRAME
    k = np.searchsorted(x.t_ns, e.t_ns)                    # x at each error's stamp
    j = np.searchsorted(x_des.t_ns, e.t_ns, side='right') - 1   # the newest x_des not after
    assert (x.t_ns[k] == e.t_ns).all() and (j >= 0).all()
    np.testing.assert_array_equal(e.fields['data'], x.fields['data'][k] - x_des.fields['data'][j])


def test_a_busy_port_is_one_clear_line():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        port = s.getsockname()[1]
        with pytest.raises(LiveError) as err:
            LiveView({T.JOINT_STATES: 'sensor_msgs/msg/JointState'}, '127.0.0.1', port)
    text = str(err.value)
    assert '\n' not in text and f'127.0.0.1:{port}' in text and 'live_port' in text


def test_a_busy_bridge_port_is_one_clear_line_and_frees_the_server():
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        s.listen()
        port = s.getsockname()[1]
        with socket.socket() as free:
            free.bind(('127.0.0.1', 0))
            server_port = free.getsockname()[1]
        with pytest.raises(LiveError) as err:
            LiveView({T.JOINT_STATES: 'sensor_msgs/msg/JointState'}, '127.0.0.1', server_port,
                     compat_port=port)
    text = str(err.value)
    assert '\n' not in text and f'127.0.0.1:{port}' in text and 'live_compat_port' in text
    view = LiveView({T.JOINT_STATES: 'sensor_msgs/msg/JointState'}, '127.0.0.1', server_port)
    view.close()                                   # the failed start released its port
