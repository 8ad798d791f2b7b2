"""
Realtime command freshness in the run file: ``/sim_robot/tick_stats`` (docs/interfaces.md).

The batches themselves are the core's (test/test_robot_interface.py); in lockstep the sim does
not even offer the topic.  Over DDS, a recorded realtime run
(sim_robot, reference, controller, recorder with its default topics, 500 Hz, 2 s): the batches
reach the run file and the report computes from them exactly the sim's ``stats_file``.
"""

import json
import math

import numpy as np
import pytest
from rclpy.parameter import Parameter
from rclpy.serialization import serialize_message

from robot_vib_ctrl import topics as T
from robot_vib_ctrl.analysis.report import make_report
from robot_vib_ctrl.recording import read_run
from robot_vib_ctrl.ros import conversions as cv
from robot_vib_ctrl.ros.recorder_node import DEFAULT_TOPICS, tick_stats_time_ns
from robot_vib_ctrl.ros.sim_robot_node import TICK_STATS_BATCH

#: long enough that the controller commands even if DDS discovery of the reference's writers
#: by its readers (made after its warm-up) takes a few seconds, as it can on a loaded machine
DURATION = 5.0
RT = ['-p', 'mode:=realtime', '-p', 'overrides:=[run.control_rate=500]']


def test_only_a_realtime_sim_offers_tick_stats(context):
    from robot_vib_ctrl.ros.sim_robot_node import SimRobotNode
    for mode, offered in (('lockstep', False), ('realtime', True)):
        node = SimRobotNode(context=context, parameter_overrides=[Parameter('mode', value=mode)])
        try:
            pubs = {t for t, _ in node.get_publisher_names_and_types_by_node('sim_robot', '/')}
            assert (T.TICK_STATS in pubs) == offered, mode
        finally:
            node.destroy_node()


def test_recorder_logs_a_batch_at_its_last_tick():
    labels = [(label, 2) for label in T.TICK_STATS_LABELS]
    msg = cv.float64_array_msg(np.array([0.502, 0.504, 1, 0, 1e-4, 2e-3, np.nan, 2e-3]), labels)
    assert tick_stats_time_ns(serialize_message(msg)) == 504_000_000
    for bad in (cv.float64_array_msg(np.zeros(3)), cv.float64_array_msg(np.zeros(0), [('t', 0)])):
        with pytest.raises(ValueError, match='no values in segment t'):
            tick_stats_time_ns(serialize_message(bad))
    assert T.TICK_STATS in DEFAULT_TOPICS


def _batch_times(td) -> list:
    """Segment ``t`` of every batch [ns] (bulk-decoded when all batches have one size)."""
    if td.messages is None:
        size = td.labels[0][1]
        rows = td['data'][:, :size]
    else:
        rows = [np.asarray(m.data[:m.layout.dim[0].size]) for m in td.messages]
        assert all([d.label for d in m.layout.dim] == list(T.TICK_STATS_LABELS)
                   for m in td.messages)
    return [np.round(np.asarray(r) * 1e9).astype(np.int64) for r in rows]


def test_realtime_run_file_holds_the_tick_stats_of_the_sim(node_process, tmp_path):
    run_dir = tmp_path / 'run'
    sim = node_process('sim_robot', *RT, '-p', f'duration:={DURATION}',
                       '-p', 'min_subscribers:=2', '-p', 'watchdog_timeout:=1.0',
                       '-p', f'stats_file:={tmp_path / "sim.json"}')
    ref = node_process('reference', *RT)
    ctrl = node_process('controller', *RT)
    rec = node_process('recorder', '-p', f'output:={run_dir}', '-p', 'lockstep:=false',
                       '-p', f'stop_after:={DURATION}', '-p', 'scenario:=ros',
                       '-p', 'overrides:=[run.control_rate=500]')
    assert sim.wait(timeout=90) == 0, (tmp_path / 'sim_robot.log').read_text()[-2000:]
    assert rec.wait(timeout=30) == 0, (tmp_path / 'recorder.log').read_text()[-2000:]
    assert ref.poll() is None and ctrl.poll() is None          # stopped at teardown
    stats = json.loads((tmp_path / 'sim.json').read_text())
    assert stats['robot_mode'] == 'RUNNING' and stats['faults'] == []
    ticks = stats['measured_ticks']
    # from the first command on (the controller's start-up varies with the machine's load):
    # more than one batch
    assert ticks > TICK_STATS_BATCH, ticks

    run = read_run(run_dir)
    batches = run.get(T.TICK_STATS)
    assert len(batches) == math.ceil(ticks / TICK_STATS_BATCH)
    times = _batch_times(batches)
    assert [len(t) for t in times[:-1]] == [TICK_STATS_BATCH] * (len(times) - 1)
    assert np.array_equal(batches.t_ns, [t[-1] for t in times])   # logged at its last tick
    t_all = np.concatenate(times)
    assert np.all(np.diff(t_all) > 0) and t_all[-1] == round(DURATION * 1e9)
    assert set(t_all.tolist()) <= set(run.get(T.JOINT_STATES).t_ns.tolist())   # sim times

    index = make_report([run_dir], tmp_path / 'report', progress=False)
    m = json.loads((tmp_path / 'report' / 'metrics.json').read_text())['run']
    for key in ('measured_ticks', 'fresh_ratio', 'command_age_s', 'tick_interval_error_s',
                'late_ticks', 'period_late_ticks'):
        assert m[key] == stats[key], key                      # exactly the sim's numbers
    assert f'| run | {ticks} | {stats["fresh_ratio"]:.4f} |' in index.read_text()
