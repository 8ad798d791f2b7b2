"""
Analysis speed: a full report of a 25 s run, and the read throughput of the run file.

The full report is the metrics and all figures; the run is recorded at 1 kHz.

    python bench/bench_report.py [--run DIR]      # default: records the 25 s "ros" run first
"""

import argparse
from pathlib import Path
import sys
import tempfile
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robot_vib_ctrl.analysis.report import make_report  # noqa: E402
from robot_vib_ctrl.offline import run_scenario  # noqa: E402
from robot_vib_ctrl.recording import read_run  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--run', help='an existing run directory')
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(a.run) if a.run else run_scenario('ros', out=Path(tmp) / 'run')[2]
        t0 = time.perf_counter()
        r = read_run(run)
        read = time.perf_counter() - t0
        n = sum(len(td) for td in r.topics.values())
        t0 = time.perf_counter()
        make_report([run], Path(tmp) / 'report', progress=False)
        full = time.perf_counter() - t0
    print(f'run file: {n} messages on {len(r.topics)} topics')
    print(f'read all topics: {read:.2f} s ({n / read:,.0f} messages/s)')
    print(f'full report (read + metrics + 5 figures + index): {full:.2f} s')


if __name__ == '__main__':
    main()
