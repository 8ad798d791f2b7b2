"""
Robot profiles over ROS: the package's controller against a profile's firmware, over DDS.

The franka profile without its rate limiter ends the 'ros' law's first command (a step from
rest) with the named reflex, on /sim_robot/robot_mode; the rsi_egm profile stops a command
stream that loses packets past its missed-packet limit, with the reason.
"""

import sys

import pytest

CONTROLLER = [sys.executable, '-m', 'robot_vib_ctrl.ros.controller_node', '--ros-args',
              '--params-file']


def _drive(robot) -> None:
    robot.start(CONTROLLER + [str(robot.logdir / 'params.yaml')], name='controller')


def test_franka_ends_a_step_command_with_the_named_reflex(robot_under_test):
    robot = robot_under_test('ros', ['sim_robot.profile=franka'], duration=2.0)
    assert robot.joints[0] == 'panda_joint1'
    _drive(robot)
    reason = robot.wait_for_fault('joint_motion_generator', timeout=90)
    assert reason.startswith('joint_motion_generator_velocity_discontinuity'), reason
    assert robot.mode.startswith('FAULT: joint_motion_generator_velocity_discontinuity'), \
        robot.mode                                          # category 0: brakes at once


@pytest.mark.parametrize('loss', [0.95])
def test_rsi_egm_stops_a_stream_that_loses_packets_past_its_limit(robot_under_test, loss):
    robot = robot_under_test('ros', ['sim_robot.profile=rsi_egm',
                                     f'sim_robot.command_loss={loss}',
                                     'sim_robot.timing.timeout=10.0'], mode='realtime')
    _drive(robot)
    reason = robot.wait_for_fault('communication', timeout=90)
    assert reason.startswith('communication: commands lost: 11 consecutive'), reason
    assert any(m.startswith('DECELERATING: communication') for m in robot.modes) or \
        robot.mode.startswith('FAULT: communication'), robot.modes   # category 1: the ramp
