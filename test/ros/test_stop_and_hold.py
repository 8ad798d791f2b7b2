"""
The protective stop holds the arm, over real DDS (issue 8's failing case).

The arm is moved away from its initial pose by a publisher on the command topic, then the
commands stop (silence, or a stream of NaN commands).  The robot ramps down, its brakes hold
the stop pose under the base vibration, no joint ever exceeds its velocity limit, and a reset
releases the hold without a jump at the first command.  (A SIGKILLed controller, realtime and
lockstep: test_fail_safe.py.)
"""

import json
import signal
import time

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from robot_vib_ctrl import topics as T
from robot_vib_ctrl.ros import conversions as cv
from robot_vib_ctrl.ros.launcher import REALTIME_PRIORITY
from robot_vib_ctrl.ros.recorder_node import RECORDER_QOS
from robot_vib_ctrl.ros.runtime import COMMAND_PUB_QOS, STATUS_SUB_QOS

VELOCITY_LIMIT = 3.14
#: the drift a held joint may show over the hold [rad]
DRIFT = 1e-3
#: simulated seconds of hold observed (the core test holds 10 s: test_robot_interface.py)
HOLD = 2.0
RT = ['-p', 'mode:=realtime', '-p', 'watchdog_timeout:=0.1',
      '-p', f'realtime_priority:={REALTIME_PRIORITY}',      # as the launcher runs it
      '-p', 'wait_for_clock_subscriber:=false',
      '-p', 'overrides:=[run.control_rate=500]']
MOVE = [0.2, 0.5, -0.3, 0.0, 0.0]


def _reset(probe, client):
    answer = {}
    client.call_async(Trigger.Request()).add_done_callback(lambda f: answer.update(r=f.result()))
    probe.wait_for(lambda: 'r' in answer, 10, 'the reset answer')
    return answer['r']


@pytest.mark.parametrize('stop', ['silence', 'non_finite'])
def test_a_moved_arm_is_held_where_it_stopped_and_released_without_a_jump(
        node_process, probe, tmp_path, stop):
    n = probe.node
    js, modes = [], []
    n.create_subscription(JointState, T.JOINT_STATES, lambda m: js.append(
        (cv.stamp_ns(m.header.stamp) * 1e-9, cv.from_array(m.position),
         cv.from_array(m.velocity))), RECORDER_QOS)          # deep: a slow probe loses nothing
    n.create_subscription(String, T.ROBOT_MODE, lambda m: modes.append(m.data), STATUS_SUB_QOS)
    pub = n.create_publisher(Float64MultiArray, T.COMMANDS, COMMAND_PUB_QOS)
    client = n.create_client(Trigger, T.RESET)
    sim = node_process('sim_robot', *RT, '-p', 'min_subscribers:=0',
                       '-p', f'stats_file:={tmp_path / "sim.json"}')
    probe.wait_for(lambda: pub.get_subscription_count() >= 1 and len(js) > 10 and modes, 30,
                   'the robot and its mode', [sim])
    q0 = js[-1][1]
    commands = probe.stream(pub, MOVE)              # move it: ~0.5 rad on joint 2
    probe.wait_for(lambda: np.abs(js[-1][1] - q0).max() > 0.3, 10, 'the arm moved', [sim])
    assert modes[-1] == 'RUNNING', modes
    q_moved = js[-1][1]
    commands.set(np.full(5, np.nan) if stop == 'non_finite' else None)
    probe.wait_for(lambda: modes[-1].startswith('FAULT'), 10, 'FAULT', [sim])
    commands.set(None)
    assert any(m.startswith('DECELERATING') for m in modes)
    fault = modes[-1]
    if stop == 'non_finite':
        assert fault.startswith('FAULT: watchdog after '), fault
        assert 'rejected commands (non-finite): no valid command for 0.1 s' in fault, fault
    else:
        assert fault == 'FAULT: watchdog: no valid command for 0.1 s', fault
    t_fault = js[-1][0]
    probe.wait_for(lambda: js[-1][0] >= t_fault + 0.1 + HOLD, 30, 'the hold', [sim])
    t = np.array([s[0] for s in js])
    q = np.array([s[1] for s in js])
    qd = np.array([s[2] for s in js])
    hold = t >= t_fault + 0.1
    drift = np.abs(q[hold] - q[hold][0]).max(axis=0)
    assert np.all(drift <= DRIFT), drift              # held under the scenario's vibration
    assert np.abs(qd).max() < VELOCITY_LIMIT           # at any time, stopping included
    assert np.abs(q[hold][0] - q_moved).max() < 0.2    # near where the commands stopped

    time.sleep(0.25)              # no malformed command for max(2 x watchdog, 0.1 s): quiet
    answer = _reset(probe, client)
    assert answer.success, answer.message
    probe.wait_for(lambda: modes[-1] == 'RUNNING', 5, 'RUNNING', [sim])
    k = len(js)
    probe.wait_for(lambda: len(js) > k + 50, 5, 'ticks after the reset', [sim])
    q_brake = js[-1][1]
    assert np.abs(np.array([s[1] for s in js[k:]]) - q_brake).max() <= DRIFT   # still held
    k = len(js)
    commands.set(np.zeros(5))        # the first command opens the brakes; the stream keeps
    probe.wait_for(lambda: len(js) > k + 20, 5, 'ticks after the release', [sim])  # it fed
    after = np.array([s[1] for s in js[k:k + 20]])
    assert np.abs(after - q_brake).max() < 1e-3        # no jump when the brakes open
    sim.send_signal(signal.SIGINT)
    assert sim.wait(timeout=15) == 0
    commands.stop()
    stats = json.loads((tmp_path / 'sim.json').read_text())
    assert stats['faults'] == [fault.removeprefix('FAULT: ')]
    assert stats['robot_mode'] == 'RUNNING'
    log = (tmp_path / 'sim_robot.log').read_text()
    assert 'brakes engaged, holding the stop pose' in log and 'Traceback' not in log
