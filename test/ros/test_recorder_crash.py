"""
The recorder stopped mid-run (lockstep, over real DDS): SIGKILL, SIGINT, SIGTERM.

One session: sim_robot, a controller (internal reference) and three recorders of the same
topics.  Recorder ``killed`` gets SIGKILL after ~800 ticks: ``robot_vib_ctrl recover`` then
salvages its complete chunks, a prefix of the run.  Later ``int`` gets SIGINT and ``term``
SIGTERM: each must leave a complete, indexed run (rosbags opens it, counts agree).

Loss bound of a SIGKILL: the writer is unbuffered and writes a chunk when its records exceed
128 KiB (``DEFAULT_CHUNK_SIZE``), so only the open chunk is lost: at most 128 KiB of message
records plus the record that would have closed it (a record is the CDR payload + 31 bytes).
To know exactly what the recorder had written, the sim is paused (SIGSTOP) before the kill
until every published tick has reached the recorders; nothing is in flight.
"""

import json
import os
import signal
import subprocess
import sys
import time

from geometry_msgs.msg import PointStamped
from mcap.reader import make_reader
import numpy as np
import pytest
from rosbags.rosbag2 import Reader as Rosbag2Reader
from sensor_msgs.msg import JointState
import yaml

from robot_vib_ctrl import topics as T
from robot_vib_ctrl.recording import DEFAULT_CHUNK_SIZE, find_mcap, read_run, RunFileError
from robot_vib_ctrl.ros.recorder_node import RECORDER_METADATA
from robot_vib_ctrl.ros.runtime import LOCKSTEP_SUB_QOS

TOPICS = [T.JOINT_STATES, T.EE_POSITION, T.COMMANDS, T.ADAPTIVE_STATE]
RECORDERS = ('killed', 'int', 'term')
#: what the recorder adds for 3D viewers (from /robot_description and the joint states)
VIEWER = {'/tf', '/tf_static', T.ROBOT_DESCRIPTION}
#: MCAP message record = opcode 1 + length 8 + channel 2 + sequence 4 + log/publish time 16
RECORD_OVERHEAD = 31
MS = 1_000_000


def _payloads(run_dir):
    """Topic -> [(log time, CDR bytes)] in file order."""
    out = {}
    with open(find_mcap(run_dir), 'rb') as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            out.setdefault(channel.topic, []).append((message.log_time, bytes(message.data)))
    return out


def _rosbags_counts(run_dir):
    """Messages per topic as rosbags reads them (iterated, not only its metadata.yaml)."""
    counts = {}
    with Rosbag2Reader(run_dir) as bag:
        for connection, _, _ in bag.messages():
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
        listed = {c.topic: c.msgcount for c in bag.connections}
    assert listed == counts
    return counts


def _check_complete_run(run_dir):
    """
    Check that ``run_dir`` is a closed, complete run; return read_run's counts.

    A closed run: indexed, metadata.yaml, counts equal everywhere, ticks from 0 without a
    gap, unstamped messages at the stamps of their joint states.
    """
    meta = yaml.safe_load((run_dir / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    listed = {t['topic_metadata']['name']: t['message_count']
              for t in meta['topics_with_message_count']}
    run = read_run(run_dir)
    counts = {topic: len(td) for topic, td in run.topics.items()}
    received = json.loads(run.metadata[RECORDER_METADATA]['counts'])
    assert set(counts) == set(TOPICS) | VIEWER
    assert counts == listed == _rosbags_counts(run_dir)
    assert {topic: counts[topic] for topic in TOPICS} == received
    assert meta['message_count'] == sum(counts.values())
    assert T.RUN_METADATA in run.metadata             # the configuration went in too
    stamps = run.get(T.JOINT_STATES).t_ns
    assert stamps[0] == 0 and np.array_equal(np.diff(stamps), np.full(len(stamps) - 1, MS))
    for topic in (T.COMMANDS, T.ADAPTIVE_STATE):     # i-th at the i-th joint-state stamp
        t = run.get(topic).t_ns
        k = min(len(t), len(stamps))
        assert np.array_equal(t[:k], stamps[:k]) and np.all(t[k:] == stamps[-1]), topic
    return counts


def test_recorder_killed_interrupted_or_terminated_mid_run(node_process, probe, tmp_path):
    js, ee = [], []                            # raw messages, all of them from tick 0
    probe.node.create_subscription(JointState, T.JOINT_STATES, js.append, LOCKSTEP_SUB_QOS,
                                   raw=True)
    probe.node.create_subscription(PointStamped, T.EE_POSITION, ee.append, LOCKSTEP_SUB_QOS,
                                   raw=True)
    # the run would last 60 s: it is stopped long before (the watchdog would not fire while
    # the sim is paused either)
    sim = node_process('sim_robot', '-p', 'duration:=60.0', '-p', 'watchdog_timeout:=5.0',
                       '-p', f'min_subscribers:={len(RECORDERS) + 2}',
                       '-p', 'wait_for_clock_subscriber:=false')
    ctrl = node_process('controller', '-p', 'reference:=internal')
    rec = {name: node_process('recorder', '-p', f'output:={tmp_path / name}',
                              '-p', f'topics:=[{",".join(TOPICS)}]', '-p', 'scenario:=ros',
                              log=f'recorder_{name}')
           for name in RECORDERS}
    procs = [sim, ctrl, *rec.values()]
    probe.wait_for(lambda: len(js) >= 800, 90, '800 lockstep ticks', procs)

    # SIGKILL with nothing in flight: pause the sim, let every tick reach the recorders
    os.kill(sim.pid, signal.SIGSTOP)
    try:
        n = -1
        while n != len(js):                    # the probe saw every published tick
            n = len(js)
            time.sleep(0.2)
        time.sleep(0.3)                        # and the recorders wrote them
        rec['killed'].send_signal(signal.SIGKILL)
        assert rec['killed'].wait(timeout=10) == -signal.SIGKILL
        # what the killed recorder had written: every tick out (the sim may have stopped
        # between /ee_position and /joint_states), one command and state per joint state
        published = len(js)
        written = {T.JOINT_STATES: published, T.EE_POSITION: len(ee),
                   T.COMMANDS: published, T.ADAPTIVE_STATE: published}
    finally:
        os.kill(sim.pid, signal.SIGCONT)

    alive = [sim, ctrl, rec['int'], rec['term']]
    probe.wait_for(lambda: len(js) >= published + 500, 60, '500 more ticks', alive)
    rec['int'].send_signal(signal.SIGINT)
    probe.wait_for(lambda: len(js) >= published + 600, 60, '100 more ticks',
                   [sim, ctrl, rec['term']])
    rec['term'].send_signal(signal.SIGTERM)
    for name in ('int', 'term'):
        assert rec[name].wait(timeout=15) == 0, name
        log = (tmp_path / f'recorder_{name}.log').read_text()
        assert 'Traceback' not in log and 'ExternalShutdownException' not in log

    # (b) SIGINT and SIGTERM: complete, indexed files, the shorter a prefix of the longer
    full = {name: _check_complete_run(tmp_path / name) for name in ('int', 'term')}
    shorter, longer = sorted(('int', 'term'), key=lambda name: full[name][T.JOINT_STATES])
    assert full[shorter][T.JOINT_STATES] > published + 100     # they recorded on after the kill
    reference = _payloads(tmp_path / longer)
    for topic, messages in _payloads(tmp_path / shorter).items():
        # (unstamped messages past the last joint state are flushed at its stamp)
        k = min(len(messages), full[shorter][T.JOINT_STATES])
        assert messages[:k] == reference[topic][:k], topic

    # (a) SIGKILL: an unindexed file; recover salvages a prefix, at most the open chunk lost
    killed = tmp_path / 'killed'
    assert not (killed / 'metadata.yaml').exists()
    with pytest.raises(RunFileError, match='recover'):
        read_run(killed)
    out = subprocess.run([sys.executable, '-m', 'robot_vib_ctrl', 'recover', str(killed),
                          '--out', str(tmp_path / 'salvaged')],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and 'stopped at:' in out.stdout, out.stdout + out.stderr
    salvaged = _payloads(tmp_path / 'salvaged')
    assert set(salvaged) == set(TOPICS) | VIEWER
    lost_bytes, lost = 0, {}
    for topic in TOPICS:
        got = salvaged[topic]
        assert got == reference[topic][:len(got)], f'{topic}: not a prefix of the run'
        lost[topic] = written[topic] - len(got)
        assert lost[topic] >= 0, topic
        lost_bytes += sum(len(data) + RECORD_OVERHEAD
                          for _, data in reference[topic][len(got):written[topic]])
    largest = max(len(d) for m in reference.values() for _, d in m) + RECORD_OVERHEAD
    assert lost_bytes <= DEFAULT_CHUNK_SIZE + largest, (lost, lost_bytes)
    # the salvaged run opens with both readers
    run = read_run(tmp_path / 'salvaged')
    counts = {topic: len(td) for topic, td in run.topics.items()}
    assert counts == _rosbags_counts(tmp_path / 'salvaged')
    assert counts == {topic: len(m) for topic, m in salvaged.items()}
    assert T.RUN_METADATA in run.metadata
    print(f'SIGKILL after {published} ticks: lost {lost} messages, {lost_bytes} bytes of '
          f'records (bound {DEFAULT_CHUNK_SIZE + largest}); recovered {counts}')
