"""
Run one node of the package the way a benchmark needs it, without touching production code.

Usage:

    python bench/node.py [--executor rclpy] [--profile DIR] <node> [--ros-args ...]

``--executor rclpy`` spins the node on rclpy's ``SingleThreadedExecutor`` instead of the
package's ``LeanExecutor`` (the comparison of docs/interfaces.md, Speed); ``--profile DIR``
writes a cProfile of the executor thread (the callbacks) to ``DIR/<node>.prof``.  ``<node>`` is
``sim_robot``, ``controller``, ``reference`` or ``recorder``.  bench/bench_ros.py starts the
nodes through this file when given either option.
"""

import argparse
import importlib
import os
from pathlib import Path
import sys

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from robot_vib_ctrl.ros import runtime  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--executor', choices=('lean', 'rclpy'), default='lean')
    ap.add_argument('--profile', metavar='DIR', help='write DIR/<node>.prof')
    ap.add_argument('node', choices=('sim_robot', 'controller', 'reference', 'recorder'))
    a, ros_args = ap.parse_known_args()
    if a.executor == 'rclpy':
        from rclpy.executors import SingleThreadedExecutor
        runtime.make_executor = lambda node: SingleThreadedExecutor()
    if a.profile:
        import cProfile
        Path(a.profile).mkdir(parents=True, exist_ok=True)
        plain = runtime.spin_executor

        def profiled(executor, node):
            prof = cProfile.Profile()
            prof.enable()
            try:
                plain(executor, node)
            finally:
                prof.disable()
                prof.dump_stats(os.path.join(a.profile, f'{node.get_name()}.prof'))
        runtime.spin_executor = profiled
    module = importlib.import_module(f'robot_vib_ctrl.ros.{a.node}_node')
    return module.main(ros_args)


if __name__ == '__main__':
    sys.exit(main())
