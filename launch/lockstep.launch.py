"""
``ros2 launch robot_vib_ctrl lockstep.launch.py [scenario:=ros] [mode:=lockstep]
[duration:=] [reference:=topics] [record:=<run dir>] [overrides:='run.control_rate=500']
[watchdog_timeout:=]``

sim_robot, reference (unless ``reference:=internal``), controller and, with ``record``, the
recorder of one scenario (docs/interfaces.md), with the same parameter file as
``robot_vib_ctrl ros`` writes: the arguments, their defaults and the file all come from
:mod:`robot_vib_ctrl.ros.launcher` (``LAUNCH_ARGUMENTS``, ``write_params``), so the two ways
to start a run cannot drift apart.  The sim exits after ``duration`` simulated seconds and the
launch shuts down with it.

The ROS ``launch`` packages are not on PyPI: without a ROS install use ``robot_vib_ctrl ros``.
"""

from pathlib import Path
import tempfile

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from robot_vib_ctrl.ros.launcher import (
    LAUNCH_ARGUMENTS, checked_scenario, node_names, scenario_duration, write_params)


def _nodes(context):
    arg = {name: LaunchConfiguration(name).perform(context) for name in LAUNCH_ARGUMENTS}
    overrides = arg['overrides'].split()
    duration = (float(arg['duration']) if arg['duration']
                else scenario_duration(arg['scenario'], overrides))
    checked_scenario(arg['scenario'], overrides, duration)
    record = Path(arg['record']).resolve() if arg['record'] else None
    extra = ({'sim_robot': {'watchdog_timeout': float(arg['watchdog_timeout'])}}
             if arg['watchdog_timeout'] else None)
    params = Path(tempfile.mkdtemp(prefix='robot_vib_ctrl_launch_')) / 'params.yaml'
    write_params(params, arg['scenario'], overrides, duration, mode=arg['mode'],
                 record_dir=record, reference=arg['reference'], node_params=extra)
    nodes = {name: Node(package='robot_vib_ctrl', executable=name, name=name, output='screen',
                        parameters=[str(params)])
             for name in node_names(record is not None, arg['reference'])}
    return [*nodes.values(),
            RegisterEventHandler(OnProcessExit(target_action=nodes['sim_robot'],
                                               on_exit=[EmitEvent(event=Shutdown())]))]


def generate_launch_description():
    return LaunchDescription(
        [DeclareLaunchArgument(name, default_value=default, description=text)
         for name, (default, text) in LAUNCH_ARGUMENTS.items()]
        + [OpaqueFunction(function=_nodes)])
