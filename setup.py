"""ament_python package robot_vib_ctrl (colcon on a ROS install, or pip in a venv)."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'robot_vib_ctrl'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/profiles', glob('config/profiles/*.yaml')),
        ('share/' + package_name + '/launch', glob('launch/*.py')),
        ('share/' + package_name + '/urdf', glob('urdf/*.urdf')),
    ],
    package_data={package_name: ['config/*.yaml', 'config/profiles/*.yaml', 'arms/*.urdf',
                                 'arms/*.md']},
    install_requires=['setuptools', 'numpy', 'scipy', 'numba', 'pin', 'example-robot-data',
                      'PyYAML', 'tqdm', 'mcap',
                      'mcap-ros2-support', 'rosbags', 'matplotlib', 'pyarrow', 'ray', 'optuna',
                      'cmaes', 'foxglove-sdk'],
    zip_safe=True,
    maintainer='robot_vib_ctrl developers',
    maintainer_email='dev@robot-vib-ctrl.invalid',
    description='Adaptive neural task-space control of a closed-architecture arm under random '
                'vibration (IEEE Access 2022), with a black-box simulated robot.',
    license='Apache-2.0',
    tests_require=['pytest'],
    python_requires='>=3.11',
    entry_points={
        'console_scripts': [
            'robot_vib_ctrl = robot_vib_ctrl.cli:main',
            'sim_robot = robot_vib_ctrl.ros.sim_robot_node:main',
            'controller = robot_vib_ctrl.ros.controller_node:main',
            'reference = robot_vib_ctrl.ros.reference_node:main',
            'recorder = robot_vib_ctrl.ros.recorder_node:main',
        ],
        # the pytest plugin: fixtures to test a controller against the robot (light import)
        'pytest11': ['robot_vib_ctrl = robot_vib_ctrl.testing.plugin'],
        # controller.type names: the built-in laws, registered as any package registers its own
        'robot_vib_ctrl.controllers': [
            'adaptive_nn = robot_vib_ctrl.core.control.adaptive:AdaptiveNNController',
            'resolved_rate = robot_vib_ctrl.core.control.baselines:ResolvedRate',
            'wang_observer = robot_vib_ctrl.core.control.wang2020:WangObserverAdaptive',
        ],
    },
)
