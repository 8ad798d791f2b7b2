"""
The controller's compile on an empty numba cache, and its warm step: the cold start's path.

    python bench/bench_compile.py [--scenario ros] [--repeats 1] [--top 12]

Each repeat runs, in a fresh process with ``NUMBA_CACHE_DIR`` at a new temporary directory (so
the tree's own cache is neither used nor touched): the import of the core, the build of the
scenario's controller, and its first step (the node's warm-up: every kernel compiled), with
numba's ``numba:compile`` events recorded.  It prints those times, the number of compilations
and the slowest of them (inclusive of what they compile inside), then a warm step: the best
mean of 7 rounds of 3000 steps.  Asserts nothing.
"""

import argparse
import json
import os
from pathlib import Path
import subprocess
import sys
import tempfile

_CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
import numpy as np
from numba.core.event import install_recorder
from robot_vib_ctrl.core import load_scenario, scenario_controller
t1 = time.perf_counter()
ctrl = scenario_controller(load_scenario(sys.argv[1]))
t2 = time.perf_counter()
n = len(ctrl.joints)
x = np.array([0.2, 0.2, 0.4])
args = (1e-3, np.full(n, 0.3), np.zeros(n), x, x + 0.01, np.zeros(3), ctrl.initial_state())
with install_recorder('numba:compile') as rec:
    ctrl.step(*args)
t3 = time.perf_counter()
starts, compiles = {}, []
for stamp, ev in rec.buffer:
    key = (id(ev.data['dispatcher']), str(ev.data['args']))
    if ev.is_start:
        starts[key] = stamp
    else:
        f = ev.data['dispatcher'].py_func
        compiles.append((stamp - starts.pop(key), f'{f.__module__}.{f.__qualname__}'))
warm = []
for _ in range(7):
    t = time.perf_counter()
    for _ in range(3000):
        ctrl.step(*args)
    warm.append((time.perf_counter() - t) / 3000)
print(json.dumps({'import': t1 - t0, 'build': t2 - t1, 'first_step': t3 - t2,
                  'compiles': sorted(compiles, reverse=True), 'warm_step': min(warm)}))
"""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--scenario', default='ros')
    ap.add_argument('--repeats', type=int, default=1)
    ap.add_argument('--top', type=int, default=12, help='slowest compilations listed')
    a = ap.parse_args()
    print(f'# bench_compile: the {a.scenario!r} controller, empty numba cache, '
          f'{os.cpu_count()} CPUs')
    for k in range(a.repeats):
        with tempfile.TemporaryDirectory(prefix='bench_numba_') as cache:
            out = subprocess.run([sys.executable, '-c', _CHILD, a.scenario], check=True,
                                 capture_output=True, text=True, cwd=Path(cache),
                                 env=dict(os.environ, NUMBA_CACHE_DIR=cache))
        r = json.loads(out.stdout.strip().splitlines()[-1])
        print(f'\nrun {k + 1}: import {r["import"]:.2f} s, build {r["build"]:.2f} s, first step '
              f'{r["first_step"]:.2f} s ({len(r["compiles"])} compilations), warm step '
              f'{r["warm_step"] * 1e6:.1f} us')
        for seconds, name in r['compiles'][:a.top]:
            print(f'  {seconds:6.2f} s  {name}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
