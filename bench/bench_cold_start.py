"""
Cold and warm start of the README's main job: ``robot_vib_ctrl ros --duration 10``.

First with an empty numba cache (a new machine, a fresh CI container), then again with it
filled.  Prints figures, asserts nothing.

    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST python bench/bench_cold_start.py
        [--domain-id 193] [--duration 10] [--repeats 1]

Each measurement runs ``robot_vib_ctrl ros --duration D`` (four processes, lockstep, recorder)
with ``NUMBA_CACHE_DIR`` pointing at a fresh temporary directory (cold) and then at the same
one (warm), so the tree's own cache is neither used nor touched.  The whole figure is the
command's start to its last line on stdout; the breakdown comes from the node logs' timestamps:
each node's first line (it is built: imports, kernels compiled or loaded, warm-up step), the
sim's ``peers connected: tick 0`` and ``done:`` lines (the loop), and the last line.  The
start-up cost proper is the whole figure less the loop (``start + end``); the loop itself runs
at the lockstep real-time factor (bench/bench_ros.py).  CPU is that of every process of the run
(user + system, from the children's rusage).
"""

import argparse
import os
from pathlib import Path
import re
import resource
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
_STAMP = re.compile(r'\[(\d+\.\d+)\] \[(\w+)\]: (.*)')
NODES = ('sim_robot', 'controller', 'reference', 'recorder')


def _lines(log: Path) -> list[tuple[float, str]]:
    out = []
    for line in log.read_text(errors='replace').splitlines():
        m = _STAMP.search(line)
        if m:
            out.append((float(m.group(1)), m.group(3)))
    return out


def run_once(cache: Path, domain: int, duration: float) -> dict:
    """Run the main job once; return its timeline [s from the command's start] and CPU."""
    with tempfile.TemporaryDirectory(prefix='bench_cold_') as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache),
                   ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        logs = Path(tmp) / 'logs'
        cpu0 = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.time()
        p = subprocess.Popen([sys.executable, '-m', 'robot_vib_ctrl', 'ros', '--duration',
                              str(duration), '--domain-id', str(domain), '--logdir', str(logs)],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             env=env, cwd=tmp, stdin=subprocess.DEVNULL)
        last, tail = t0, []
        for line in p.stdout:                   # the progress bar writes \r-lines: any line
            last = time.time()
            tail = (tail + [line])[-20:]
        code = p.wait(timeout=600)
        exited = time.time()
        cpu1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        if code:
            raise RuntimeError(''.join(tail)[-2000:])
        out = {'last_line': last - t0, 'exit': exited - t0,
               'cpu': (cpu1.ru_utime - cpu0.ru_utime) + (cpu1.ru_stime - cpu0.ru_stime)}
        for node in NODES:
            lines = _lines(logs / f'{node}.log')
            if lines:
                out[f'{node} up'] = lines[0][0] - t0
        for stamp, text in _lines(logs / 'sim_robot.log'):
            if text.startswith('peers connected: tick 0'):
                out['tick 0'] = stamp - t0
            elif text.startswith('done:'):
                out['loop end'] = stamp - t0
        return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--domain-id', type=int, default=193)
    ap.add_argument('--duration', type=float, default=10.0, help='simulated seconds')
    ap.add_argument('--repeats', type=int, default=1, help='cold + warm pairs')
    a = ap.parse_args()
    print(f'# bench_cold_start: `robot_vib_ctrl ros --duration {a.duration:g}`, '
          f'{os.cpu_count()} CPUs, domain {a.domain_id}')
    print('\n| numba cache | command -> last line [s] | start (-> tick 0) [s] | loop [s] | '
          'end (loop -> last line) [s] | start + end [s] | nodes up: sim, controller, '
          'reference, recorder [s] | CPU, all processes [s] |\n|---|---|---|---|---|---|---|---|')
    for _ in range(a.repeats):
        with tempfile.TemporaryDirectory(prefix='bench_numba_') as cache:
            for label in ('empty', 'filled'):
                r = run_once(Path(cache), a.domain_id, a.duration)
                loop = r['loop end'] - r['tick 0']
                up = ', '.join(f'{r[f"{n} up"]:.1f}' if f'{n} up' in r else 'n/a'
                               for n in NODES)
                print(f'| {label} | {r["last_line"]:.1f} | {r["tick 0"]:.1f} | {loop:.1f} | '
                      f'{r["last_line"] - r["loop end"]:.1f} | {r["last_line"] - loop:.1f} | '
                      f'{up} | {r["cpu"]:.1f} |', flush=True)
    return 0


if __name__ == '__main__':
    sys.exit(main())
