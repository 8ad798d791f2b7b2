"""
ROS 2 loop figures: lockstep and realtime loop timing, and CPU per node.

The figures are the lockstep real-time factor, the realtime freshness/command age/tick
jitter, and CPU per node.  Prints figures, asserts nothing.

    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST python bench/bench_ros.py [--duration 3]
        [--domain-id 190] [--rates 1000 500] [--quick] [--priority 40] [--record]
        [--lockstep-only | --realtime-only] [--controller plain] [--executor rclpy]
        [--profile DIR] [--py-spy DIR]

``--record`` adds the recorder (the README's main job: four processes, lockstep, 1 kHz).

Every node is its own process (python -m robot_vib_ctrl.ros.<node>), loopback discovery, the
given ROS_DOMAIN_ID, output in a temporary directory.  CPU per node is utime+stime from
/proc/<pid>/stat, counted from the sim's first tick ('peers connected') to the end of the loop
(sampled every 20 ms), divided by the number of ticks.
"""

import argparse
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import tempfile
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from robot_vib_ctrl.ros.launcher import node_env, write_params  # noqa: E402

CLK_TCK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid: int) -> float | None:
    """Utime + stime of a live process [s] (None once it is gone)."""
    try:
        fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return None
    return (int(fields[11]) + int(fields[12])) / CLK_TCK     # fields 14, 15 of stat


def node_command(name: str, executor: str = 'lean', profile: str | None = None) -> list:
    """
    Return the command that starts a node.

    That is ``python -m robot_vib_ctrl.ros.<name>_node``, or through bench/node.py for
    another executor or a profile.
    """
    if executor == 'lean' and not profile:
        return [sys.executable, '-m', f'robot_vib_ctrl.ros.{name}_node']
    return [sys.executable, str(ROOT / 'bench' / 'node.py'), '--executor', executor,
            *(['--profile', profile] if profile else []), name]


def run_loop(mode: str, rate: float, reference: str, duration: float, domain: int,
             priority: int = 0, timeout: float = 120.0, record: bool = False,
             executor: str = 'lean', profile: str | None = None,
             controller: str = 'package', py_spy: str | None = None) -> dict:
    """
    Run sim_robot + controller (+ reference, + recorder) once.

    ``controller`` 'plain' runs examples/plain_controller.py (a user's own rclpy node, at the
    same SCHED_FIFO priority through ``chrt``) instead of the package's controller;
    ``py_spy`` DIR records each node with py-spy (collapsed stacks, ``DIR/<mode>-<node>.txt``).
    Return the sim's stats and CPU per node.
    """
    with tempfile.TemporaryDirectory(prefix='bench_ros_') as tmp:
        d = Path(tmp)
        stats_file = d / 'sim_stats.json'
        params = write_params(d / 'params.yaml', 'ros', [f'run.control_rate={rate}'],
                              duration, mode=mode, reference=reference,
                              priority=priority if mode == 'realtime' else 0,
                              record_dir=d / 'run' if record else None,
                              node_params={'sim_robot': {
                                  'stats_file': str(stats_file),
                                  # the plain controller does not read /ee_position
                                  **({'min_subscribers': 0} if controller == 'plain' else {})}})
        env = node_env(domain, d)
        names = (['sim_robot', 'controller'] + (['reference'] if reference == 'topics' else [])
                 + (['recorder'] if record else []))
        procs = {}
        for name in names:
            if name == 'controller' and controller == 'plain':
                cmd = [sys.executable, str(ROOT / 'examples' / 'plain_controller.py')]
                if priority and mode == 'realtime':
                    cmd = ['chrt', '-f', str(priority), *cmd]
            else:
                cmd = [*node_command(name, executor, profile), '--ros-args',
                       '--params-file', str(params)]
            with open(d / f'{name}.log', 'wb') as out:
                procs[name] = subprocess.Popen(
                    cmd, stdout=out, stderr=subprocess.STDOUT,
                    stdin=subprocess.DEVNULL, env=env, cwd=str(d), start_new_session=True)
        spies: list = []
        cpu0, last = {}, {}
        deadline = time.monotonic() + timeout
        try:
            while procs['sim_robot'].poll() is None and time.monotonic() < deadline:
                for n, p in procs.items():
                    c = cpu_seconds(p.pid)
                    if c is not None:
                        last[n] = c
                if not cpu0 and 'peers connected' in (d / 'sim_robot.log').read_text(
                        errors='replace'):
                    cpu0 = dict(last)
                    if py_spy:                   # from tick 0 on: the loop, not the start-up
                        spies = spy(procs, Path(py_spy), mode)
                time.sleep(0.02)
        finally:
            for p in procs.values():
                if p.poll() is None:
                    p.send_signal(signal.SIGINT)
            for p in [*procs.values(), *spies]:
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()
                    p.wait()
        if not stats_file.exists():
            return {'error': (d / 'sim_robot.log').read_text(errors='replace')[-800:]}
        stats = json.loads(stats_file.read_text())
        ticks = max(stats['ticks'], 1)
        stats['cpu_ms_per_tick'] = {n: 1e3 * (last[n] - cpu0.get(n, 0.0)) / ticks
                                    for n in last if cpu0}
        return stats


def spy(procs: dict, out_dir: Path, mode: str) -> list:
    """Start py-spy on each node (collapsed stacks of busy threads: out_dir/<mode>-<node>.txt)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    spies = []
    for name, p in procs.items():
        with open(out_dir / f'{mode}-{name}.log', 'wb') as out:
            spies.append(subprocess.Popen(
                [str(Path(sys.executable).parent / 'py-spy'), 'record', '--pid', str(p.pid),
                 '--format', 'raw', '--rate', '200', '--nonblocking', '-o',
                 str(out_dir / f'{mode}-{name}.txt')],
                stdout=out, stderr=subprocess.STDOUT, start_new_session=True))
    return spies


def fmt_ms(d: dict | None, key: str) -> str:
    v = (d or {}).get(key)
    return f'{v * 1e3:.3f}' if v is not None else 'n/a'


def steal_ms() -> float:
    """
    Return the machine's steal time so far [ms]: when the hypervisor ran something else.

    The ``steal`` column of /proc/stat's ``cpu`` line, summed over the CPUs, in USER_HZ ticks
    (100 per second); NaN where there is none (not Linux, or no hypervisor reports it).
    """
    try:
        fields = Path('/proc/stat').read_text().split('\n', 1)[0].split()
        return int(fields[8]) * 1000.0 / os.sysconf('SC_CLK_TCK')
    except (OSError, IndexError, ValueError):
        return float('nan')


def runs(mode, a, refs):
    """Yield ``(rate, reference, stats, CPU text)`` of each successful run; a row per failure."""
    for rate in a.rates:
        for ref in refs:
            steal = steal_ms()
            s = run_loop(mode, rate, ref, a.duration, a.domain_id, a.priority,
                         record=a.record, executor=a.executor, profile=a.profile,
                         controller=a.controller, py_spy=a.py_spy)
            s['steal_ms'] = steal_ms() - steal
            if 'error' in s:
                print(f'| {rate:g} | {ref} | failed: {s["error"]!r} |')
                continue
            yield rate, ref, s, ', '.join(f'{n} {v:.2f}'
                                          for n, v in s['cpu_ms_per_tick'].items())


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--duration', type=float, default=3.0, help='simulated seconds per run')
    ap.add_argument('--domain-id', type=int, default=190)
    ap.add_argument('--rates', type=float, nargs='+', default=[1000.0, 500.0])
    ap.add_argument('--quick', action='store_true', help='only the internal-reference runs')
    ap.add_argument('--priority', type=int, default=0,
                    help='realtime runs: SCHED_FIFO priority of the nodes (0: normal)')
    ap.add_argument('--record', action='store_true', help='also run the recorder')
    ap.add_argument('--executor', choices=('lean', 'rclpy'), default='lean',
                    help="the nodes' executor (rclpy: SingleThreadedExecutor, to compare)")
    ap.add_argument('--profile', metavar='DIR', help='each node writes DIR/<node>.prof')
    ap.add_argument('--py-spy', metavar='DIR',
                    help='record each node with py-spy into DIR/<mode>-<node>.txt')
    ap.add_argument('--controller', choices=('package', 'plain'), default='package',
                    help="plain: examples/plain_controller.py, a user's own rclpy node "
                         '(realtime only)')
    ap.add_argument('--lockstep-only', action='store_true', help='no realtime runs')
    ap.add_argument('--realtime-only', action='store_true', help='no lockstep runs')
    a = ap.parse_args()
    refs = ['internal'] if a.quick else ['topics', 'internal']
    print(f'# bench_ros: {a.duration:g} s simulated per run, {os.cpu_count()} CPUs, '
          f'domain {a.domain_id}, SCHED_FIFO priority {a.priority}, executor '
          f'{a.executor}, recorder {"on" if a.record else "off"}')
    if not a.realtime_only:
        print('\n## lockstep: real-time factor (sim time / wall time of the loop)\n')
        print('| rate [Hz] | reference | RTF | command wait p50 / p99 [ms] | CPU/tick [ms] |')
        print('|---|---|---|---|---|')
        for rate, ref, s, cpu in runs('lockstep', a, refs):
            w = s.get('command_wait_s')
            print(f'| {rate:g} | {ref} | {s["real_time_factor"]:.2f} | {fmt_ms(w, "p50")} / '
                  f'{fmt_ms(w, "p99")} | {cpu} |')
    if a.lockstep_only:
        return 0
    print('\n## realtime: sim free-running on the wall clock\n')
    print('Targets at 1 kHz (issue 17): fresh >= 0.99, p99 age <= 2 periods, no tick more than '
          'one period late (interval > 2 periods; "late": > 1.5 periods), RTF 1.00 +- 0.01. '
          'Steal: time the hypervisor gave the CPUs to others during the run (/proc/stat).\n')
    print('| rate [Hz] | reference | fresh ratio | command age p50 / p99 [ms] | '
          'tick interval error p50 / p99 / max [ms] | late / a period late | RTF | faults | '
          'CPU/tick [ms] | steal [ms] |')
    print('|---|---|---|---|---|---|---|---|---|---|')
    for rate, ref, s, cpu in runs('realtime', a, refs):
        age, jit = s.get('command_age_s'), s.get('tick_interval_error_s')
        fresh = s.get('fresh_ratio')
        print(f'| {rate:g} | {ref} | {fresh if fresh is None else round(fresh, 4)} | '
              f'{fmt_ms(age, "p50")} / {fmt_ms(age, "p99")} | {fmt_ms(jit, "p50")} / '
              f'{fmt_ms(jit, "p99")} / {fmt_ms(jit, "max")} | {s.get("late_ticks")} / '
              f'{s.get("period_late_ticks")} | {s["real_time_factor"]:.3f} | '
              f'{len(s["faults"])} | {cpu} | {s["steal_ms"]:.0f} |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
