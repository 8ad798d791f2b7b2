"""
Realtime mode over real DDS at 500 Hz: the controller answers every joint state and tracks.

The sim free-runs on the wall clock (zero-order hold of the newest command).

The controller evaluates the reference itself (``reference: internal``): two processes in the
loop, both SCHED_FIFO (``realtime_priority``, as the launcher sets in realtime mode and as
ros2_control does for its control thread).  How fresh the commands are is a property of the
machine: ``bench/bench_ros.py`` measures it (target >= 99 % fresh ticks, p99 command age <= 2
periods; docs/interfaces.md, Speed).  Here only what must hold on any machine: the loop closes.
"""

import json

import pytest

from robot_vib_ctrl.ros.launcher import REALTIME_PRIORITY

RATE = 500.0
DURATION = 8.0


@pytest.fixture(scope='module')
def realtime_run(launch_run, tmp_path_factory):
    d = tmp_path_factory.mktemp('realtime')
    res = launch_run(d, 'ros', [f'run.control_rate={RATE}'], DURATION, mode='realtime',
                     record=False, reference='internal', timeout=120.0,
                     priority=REALTIME_PRIORITY,
                     node_params={'sim_robot': {'stats_file': str(d / 'sim.json')},
                                  'controller': {'stats_file': str(d / 'ctrl.json')}})
    assert res.ok, f'{res.returncodes}: {res.log("sim_robot")[-1500:]}'
    return json.loads((d / 'sim.json').read_text()), json.loads((d / 'ctrl.json').read_text())


def test_realtime_500hz_tracks(realtime_run):
    sim, ctrl = realtime_run
    assert sim['realtime_priority'] == REALTIME_PRIORITY
    assert sim['faults'] == [] and sim['robot_mode'] == 'RUNNING'
    assert sim['rejected_total'] == 0
    assert ctrl['first_error'] > 0.1             # it starts ~0.13 m away
    assert ctrl['last_error'] < 0.01             # offline, same rate: ~3e-3 m
    assert ctrl.get('non_finite_commands', 0) == 0


def test_realtime_500hz_ticks_are_measured_and_answered(realtime_run):
    sim, ctrl = realtime_run
    assert sim['measured_ticks'] >= 0.5 * DURATION * RATE        # the robot ticked on time
    assert sim['fresh_ratio'] > 0.5, sim                          # the controller answers
    assert sim['command_age_s']['p50'] < 0.1, sim['command_age_s']   # ... without a backlog
    assert ctrl['steps'] >= sim['measured_ticks'] * sim['fresh_ratio'] - 1
