"""
The numerical core: pure numpy/scipy/numba and Pinocchio, never ROS.

Sub-packages, each importing only from those below it (held by import-linter, setup.cfg)::

    simulation offline closed loops (continuous, sampled), batched rollouts, run results
    control    controllers: the paper's adaptive law (13)-(27), baselines, references, RBF net
    robot      the black box: plant (1), hidden loops, vibration (33), firmware, brakes, sensors
    model      the arm: description (DH table or URDF), Pinocchio model, chain kernels,
               regressors Y (6), Q (8) and Gamma(q)
    config     the parameter schema, scenario files

Code outside the core imports from here (``from robot_vib_ctrl.core import simulate``), never
from a sub-package, so a module can move without its users knowing.  Names are resolved on
first use (PEP 562), so importing this package costs nothing until a name is asked for.
"""

from importlib import import_module

#: public name -> the module (below this package) that defines it
_EXPORTS = {
    # config.params
    'section': 'config.params',
    # config.scenario
    'parse_yaml': 'config.scenario',
    'resolve_config': 'config.scenario',
    'run_metadata': 'config.scenario',
    # config.schema
    'check_section': 'config.schema',
    'check_value': 'config.schema',
    'flatten': 'config.schema',
    'markdown': 'config.schema',
    'NODES': 'config.schema',
    'Param': 'config.schema',
    'REQUIRED': 'config.schema',
    'TABLES': 'config.schema',
    'PLUGIN_PARAMS': 'config.schema',
    'unflatten': 'config.schema',
    # control.adaptive
    'AdaptiveNNController': 'control.adaptive',
    # control.controller_base
    'Evaluation': 'control.controller_base',
    'step_at': 'control.controller_base',
    # control.controllers
    'controller_class': 'control.controllers',
    'CONTROLLERS': 'control.controllers',
    'make_controller': 'control.controllers',
    'registered': 'control.controllers',
    # control.plugin
    'ArmInfo': 'control.plugin',
    'ControllerPlugin': 'control.plugin',
    'PluginController': 'control.plugin',
    'PluginError': 'control.plugin',
    'plugin_version': 'control.plugin',
    # control.reference
    'make_reference': 'control.reference',
    'make_retargetable': 'control.reference',
    'PointToPoint': 'control.reference',
    # model.regressors
    'ExcitationRegressor': 'model.regressors',
    'KinematicRegressor': 'model.regressors',
    'PaperGamma': 'model.regressors',
    'PhysicalGamma': 'model.regressors',
    # model.arm, model.description, model.urdf
    'ArmDescription': 'model.description',
    'ChainDescription': 'model.description',
    'RobotDescription': 'model.description',
    'describe': 'model.arm',
    'gives_arm': 'model.arm',
    'robot_description': 'model.arm',
    'arm_urdf': 'model.urdf',
    'parse_urdf': 'model.urdf',
    'shipped_arms': 'model.urdf',
    'write_urdf': 'model.urdf',
    # model.frames
    'LinkTransforms': 'model.frames',
    'viewer_urdf': 'model.frames',
    # model.robot
    'Robot': 'model.robot',
    # robot.brakes
    'Brakes': 'robot.brakes',
    'default_holding_torque': 'robot.brakes',
    # robot.inner_loops
    'make_inner_loop': 'robot.inner_loops',
    # robot.robot_interface
    'RobotInterface': 'robot.robot_interface',
    # robot.sim
    'ControlPeriodError': 'robot.sim',
    'Measurement': 'robot.sim',
    'SimRobot': 'robot.sim',
    # robot.supervisor
    'Limits': 'robot.supervisor',
    'Rejection': 'robot.supervisor',
    'RobotMode': 'robot.supervisor',
    'Supervisor': 'robot.supervisor',
    # robot.tick_stats
    'LABELS': 'robot.tick_stats',
    'percentiles': 'robot.tick_stats',
    'tick_stats_metrics': 'robot.tick_stats',
    'TickStats': 'robot.tick_stats',
    # robot.vibration
    'BaseVibration': 'robot.vibration',
    'paper_mean_square': 'robot.vibration',
    'stationary_mean_square': 'robot.vibration',
    'VibrationParams': 'robot.vibration',
    # simulation.batch, simulation.scenario
    'load_scenario': 'simulation.scenario',
    'controller_robot': 'simulation.scenario',
    'scenario_controller': 'simulation.scenario',
    'with_arm_defaults': 'simulation.scenario',
    'simulate_batch': 'simulation.batch',
    'simulate_rows': 'simulation.batch',
    # simulation.closed_loop
    'run_settings': 'simulation.closed_loop',
    'simulate': 'simulation.closed_loop',
    # simulation.results
    'run_metrics': 'simulation.results',
    'RunData': 'simulation.results',
}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    """Import a public name from its module on first use."""
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f'module {__name__!r} has no attribute {name!r}') from None
    value = getattr(import_module(f'{__name__}.{module}'), name)
    globals()[name] = value
    return value


def __dir__():
    """List the public names."""
    return __all__
