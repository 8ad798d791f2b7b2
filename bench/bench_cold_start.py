"""
Cold start of the README's main job: wall time from the command to tick 0.

First on a machine whose numba cache is empty, then again with it filled.  Prints figures,
asserts nothing.

    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST python bench/bench_cold_start.py [--domain-id 193]

Each measurement runs ``robot_vib_ctrl ros --duration 1`` (four processes, lockstep, recorder)
with ``NUMBA_CACHE_DIR`` pointing at a fresh temporary directory (cold) and then at the same
one (warm), so the tree's own cache is neither used nor touched.  Tick 0 is the sim's
``peers connected: tick 0`` log line (its timestamp) minus the start of the command.
"""

import argparse
import os
from pathlib import Path
import re
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
_TICK0 = re.compile(r'\[(\d+\.\d+)\] \[sim_robot\]: peers connected: tick 0')


def command_to_tick0(cache: Path, domain: int) -> tuple[float, float]:
    """Run the main job once; return (command -> tick 0, command -> exit) [s]."""
    with tempfile.TemporaryDirectory(prefix='bench_cold_') as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache),
                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        t0 = time.time()
        p = subprocess.run([sys.executable, '-m', 'robot_vib_ctrl', 'ros', '--duration', '1',
                            '--domain-id', str(domain), '--logdir', str(Path(tmp) / 'logs')],
                           capture_output=True, text=True, env=env, cwd=tmp, timeout=600)
        t_end = time.time() - t0
        if p.returncode:
            raise RuntimeError(p.stdout[-2000:] + p.stderr[-2000:])
        m = _TICK0.search((Path(tmp) / 'logs' / 'sim_robot.log').read_text())
        return float(m.group(1)) - t0, t_end


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--domain-id', type=int, default=193)
    a = ap.parse_args()
    print(f'# bench_cold_start: {os.cpu_count()} CPUs, domain {a.domain_id}')
    print('\n| numba cache | command -> tick 0 [s] | command -> exit [s] |\n|---|---|---|')
    with tempfile.TemporaryDirectory(prefix='bench_numba_') as cache:
        for label in ('empty (first run on a machine)', 'filled'):
            tick0, total = command_to_tick0(Path(cache), a.domain_id)
            print(f'| {label} | {tick0:.1f} | {total:.1f} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
