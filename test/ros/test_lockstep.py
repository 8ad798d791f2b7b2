"""
Lockstep over real DDS: sim_robot, reference, controller and recorder as separate processes.

The 'ros' scenario (1 kHz, one period of delay) for 2 simulated seconds must equal the offline
sampled run (core.simulation.closed_loop._run_sampled) tick by tick, and two runs with the same
seed must put identical bytes on the wire.
"""

import json
import signal
import subprocess
import time

from mcap.reader import make_reader
import numpy as np
import pytest
from rosbags.rosbag2 import Reader as Rosbag2Reader

from robot_vib_ctrl import topics as T
from robot_vib_ctrl.recording import find_mcap, read_run

DURATION = 2.0
TICKS = 2001
HIDDEN_WORDS = ('seed', 'K_d', 'K_i', 'inner_loop', 'vibration', 'noise', 'power', 'physics_dt',
                'gamma')


@pytest.fixture(scope='module')
def runs(launch_run, tmp_path_factory):
    """Two lockstep runs of the same scenario and seed."""
    out = []
    for i in range(2):
        res = launch_run(tmp_path_factory.mktemp(f'lockstep{i}'), 'ros',
                         [f'run.duration={DURATION}'], DURATION)
        logs = {n: res.log(n)[-2000:] for n in res.returncodes}
        assert res.ok, f'launch failed: {res.returncodes}, killed {res.killed}, logs {logs}'
        out.append(res)
    return out


@pytest.fixture(scope='module')
def offline():
    """Return the offline reference of the same scenario."""
    from robot_vib_ctrl.core import load_scenario, simulate
    return simulate(load_scenario('ros', [f'run.duration={DURATION}']))


def _payloads(run_dir):
    out = {}
    with open(find_mcap(run_dir), 'rb') as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=True):
            out.setdefault(channel.topic, []).append((message.log_time, bytes(message.data)))
    return out


def test_every_node_exits_cleanly_and_every_tick_went_over_dds(runs):
    for res in runs:
        assert res.returncodes == {'recorder': 0, 'sim_robot': 0, 'reference': 0,
                                   'controller': 0}
        assert not res.killed and not res.timed_out
        assert res.real_time_factor is not None and res.real_time_factor > 0
        run = read_run(res.run_dir)
        for topic in (T.JOINT_STATES, T.EE_POSITION, T.X_DES, T.XD_DES, T.COMMANDS,
                      T.ADAPTIVE_STATE):
            assert len(run.get(topic)) == TICKS, topic
        for name in res.returncodes:
            assert 'Traceback' not in res.log(name), name
            assert 'ExternalShutdownException' not in res.log(name), name
        # the configuration travels with the recording, as in offline run files
        assert json.loads(run.metadata[T.RUN_METADATA]['run'])['control_rate'] == 1000.0
        # and the independent rosbags reader sees every topic with every message
        with Rosbag2Reader(res.run_dir) as bag:
            counts = {c.topic: c.msgcount for c in bag.connections}
        for topic in (T.JOINT_STATES, T.EE_POSITION, T.X_DES, T.XD_DES, T.COMMANDS,
                      T.ADAPTIVE_STATE):
            assert counts[topic] == TICKS, topic


def test_lockstep_equals_offline_sampled_run(runs, offline):
    run = read_run(runs[0].run_dir)
    js, ee = run.get(T.JOINT_STATES), run.get(T.EE_POSITION)
    assert js.names == ['joint1', 'joint2', 'joint3', 'joint4', 'joint5']
    assert ee.frame_id == T.BASE_FRAME
    np.testing.assert_allclose(js.stamp, offline.t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ee.stamp, offline.t, rtol=0, atol=1e-12)
    assert np.max(np.abs(js['position'] - offline.q)) <= 1e-9
    assert np.max(np.abs(ee['data'] - offline.x)) <= 1e-9
    assert np.max(np.abs(js['velocity'] - offline.qd)) <= 1e-9
    # what the controller computed and used, tick by tick
    assert np.max(np.abs(run.get(T.COMMANDS)['data'] - offline.qd_c)) <= 1e-9
    assert np.max(np.abs(run.get(T.X_DES)['data'] - offline.x_des)) <= 1e-12
    assert np.max(np.abs(run.get(T.XD_DES)['data'] - offline.xd_des)) <= 1e-12
    state = run.get(T.ADAPTIVE_STATE)
    assert state.labels == offline.labels
    assert np.max(np.abs(state['data'] - offline.c)) <= 1e-9


#: messages per topic besides the ticks: once, /tf at 100 Hz (the arm, then x_des), /x_error
ONCE = {T.ROBOT_MODE: 1, T.ROBOT_DESCRIPTION: 1, '/tf_static': 1,
        '/tf': 2 * (round(DURATION * 100) + 1), T.X_ERROR: round(DURATION * 100) + 1}


def test_same_seed_gives_identical_payloads(runs):
    a, b = (_payloads(r.run_dir) for r in runs)
    assert set(a) == set(b)
    for topic in a:
        assert len(a[topic]) == len(b[topic]) == ONCE.get(topic, TICKS), topic
        assert a[topic] == b[topic], f'{topic} differs between two runs with the same seed'


def test_the_viewer_topics_equal_those_of_the_offline_run_file(runs, tmp_path):
    # the recorder computes /tf from the joint states it receives, the offline writer from
    # the simulation's (equal to 1e-9: see above); the transforms themselves are checked
    # against the URDF's kinematics in test/test_tf_recording.py
    from rosbags.highlevel import AnyReader

    from robot_vib_ctrl.offline import run_scenario
    run_scenario('ros', [f'run.duration={DURATION}'], out=tmp_path / 'offline',
                 ground_truth=False)
    ros, offline = _payloads(runs[0].run_dir), _payloads(tmp_path / 'offline')
    for topic in (T.ROBOT_DESCRIPTION, '/tf_static'):
        assert ros[topic] == offline[topic], topic

    def transforms(run_dir):
        out = []
        with AnyReader([run_dir]) as bag:
            for conn, t, raw in bag.messages([c for c in bag.connections if c.topic == '/tf']):
                for tr in bag.deserialize(raw, conn.msgtype).transforms:
                    v, r = tr.transform.translation, tr.transform.rotation
                    out.append((t, tr.header.stamp.sec, tr.header.stamp.nanosec,
                                tr.header.frame_id, tr.child_frame_id,
                                np.array([v.x, v.y, v.z, r.x, r.y, r.z, r.w])))
        return out
    a, b = transforms(runs[0].run_dir), transforms(tmp_path / 'offline')
    assert [x[:5] for x in a] == [x[:5] for x in b]
    assert max(np.max(np.abs(x[5] - y[5])) for x, y in zip(a, b, strict=True)) <= 1e-9


def test_nothing_hidden_is_published_or_logged(runs):
    res = runs[0]
    run = read_run(res.run_dir)
    assert not {T.GT_EE_POSITION, T.GT_BASE_ACCELERATION} & set(run.topics)
    log = res.log('sim_robot')
    for word in HIDDEN_WORDS:
        assert word not in log, f'sim_robot log mentions {word!r}'
    assert 'real-time factor' in log


def test_a_failing_node_stops_the_launch_with_a_clear_message(launch_run, tmp_path):
    # a 1/300 s period is no multiple of the (hidden) physics step: the sim refuses to start
    t0 = time.monotonic()
    res = launch_run(tmp_path, 'ros', ['run.control_rate=300'], 1.0, record=False,
                     timeout=60.0)
    assert res.returncodes['sim_robot'] == 1
    assert not res.timed_out and time.monotonic() - t0 < 30
    # stopped by SIGINT: 0, or -SIGINT if the signal came while Python was still importing
    assert all(res.returncodes[n] in (0, -signal.SIGINT) for n in ('reference', 'controller'))
    log = res.log('sim_robot')
    assert "not a multiple of the robot's internal integration step" in log
    assert '0.0005' not in log and 'physics' not in log and 'Traceback' not in log


def test_sim_robot_waits_for_peers_and_stops_cleanly_on_sigint(node_process, tmp_path):
    p = node_process('sim_robot', '-p', 'scenario:=ros')
    log = tmp_path / 'sim_robot.log'
    deadline = time.monotonic() + 30
    while 'waiting for' not in (log.read_text() if log.exists() else ''):
        assert p.poll() is None, log.read_text()
        assert time.monotonic() < deadline, 'sim_robot did not come up'
        time.sleep(0.05)
    # nobody listens: no tick published, and once a second it says what tick 0 waits for
    while 'tick 0 waits for: ' not in log.read_text():
        assert p.poll() is None and time.monotonic() < deadline, log.read_text()
        time.sleep(0.05)
    # by default, as a real robot, it waits for nothing but its controller (lockstep), and
    # says which parameter would lift the wait
    assert ('tick 0 waits for: a publisher on /forward_velocity_controller/commands (lockstep '
            'advances one period per command; mode:=realtime ticks on the wall clock at '
            'once)') in log.read_text()
    assert '/clock' not in log.read_text() and 'subscribers' not in log.read_text()
    assert 'peers connected' not in log.read_text()
    p.send_signal(signal.SIGINT)
    try:
        assert p.wait(timeout=10) == 0
    except subprocess.TimeoutExpired:
        pytest.fail('sim_robot did not stop on SIGINT')
    text = log.read_text()
    assert 'Traceback' not in text and 'ExternalShutdownException' not in text


def test_the_ros_command_shows_progress_and_prints_the_metrics_of_its_recording(tmp_path):
    """The README's main job, shortened: ``robot_vib_ctrl ros`` as a user runs it."""
    import sys

    from conftest import next_domain_id

    from robot_vib_ctrl.ros.launcher import node_env
    domain = next_domain_id()
    out = subprocess.run(
        [sys.executable, '-m', 'robot_vib_ctrl', 'ros', 'ros', '--duration', '1.5',
         '--domain-id', str(domain), '--logdir', str(tmp_path / 'logs')],
        capture_output=True, text=True, timeout=120, cwd=str(tmp_path),
        env=node_env(domain, tmp_path))
    assert out.returncode == 0, out.stdout + out.stderr
    assert 't = 1.50/1.5 s' in out.stderr                   # the progress bar reached the end
    for name in ('sim_robot', 'reference', 'controller', 'recorder'):
        assert f'{name:<12}exit 0' in out.stdout
    assert 'max |x~_j|, t <= 2 s' in out.stdout
    metrics = json.loads((tmp_path / 'logs' / 'metrics.json').read_text())
    assert metrics['samples'] == 1501 and metrics['missing_samples'] == 0
    assert metrics['duration'] == pytest.approx(1.5)
    run = read_run(tmp_path / 'logs' / 'run')
    assert len(run.get(T.JOINT_STATES)) == len(run.get(T.X_DES)) == 1501
