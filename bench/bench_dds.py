"""
What one DDS message costs in this project's loop: a ping-pong between two processes.

    ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST python bench/bench_dds.py [--rounds 5000]
        [--domain-id 191] [--messages 1 2 4]

Process A publishes ``k`` PointStamped messages per round (k topics, as the sim publishes
/clock, /ee_position, /joint_states), process B takes all k, then publishes one
Float64MultiArray back (the command); A waits for it and starts the next round.  Both run this
package's executor (``LeanExecutor``) and QoS (reliable, keep-last 1000), as the lockstep loop
does.  Printed per round: wall time (the round trip), CPU of each process (utime + stime from
/proc, all threads: Python, executor and Fast DDS), and, from the slope over k, the wall time
and CPU of one more message.  Asserts nothing.
"""

import argparse
import os
from pathlib import Path
import subprocess
import sys
import tempfile
import threading
import time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

CLK_TCK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid: int) -> float:
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def role(name: str, k: int, rounds: int, out: str) -> int:
    """One side of the ping-pong (run in a child process)."""
    from geometry_msgs.msg import PointStamped
    import rclpy
    from std_msgs.msg import Float64MultiArray

    from robot_vib_ctrl.ros.executor import LeanExecutor
    from robot_vib_ctrl.ros.runtime import COMMAND_PUB_QOS, STATE_PUB_QOS
    rclpy.init()
    node = rclpy.create_node(f'bench_{name}')
    done = threading.Event()
    topics = [f'/bench_state_{i}' for i in range(k)]
    msg = PointStamped()
    state = {'round': 0, 'seen': 0, 't0': None}
    if name == 'ping':
        pubs = [node.create_publisher(PointStamped, t, STATE_PUB_QOS) for t in topics]

        def send():
            msg.header.stamp.nanosec = state['round']
            for p in pubs:
                p.publish(msg)

        def on_reply(_):
            state['round'] += 1
            if state['round'] == 50:                 # warm: start timing here
                state['t0'] = (time.perf_counter(), cpu_seconds(os.getpid()))
            if state['round'] >= rounds + 50:
                t1 = (time.perf_counter(), cpu_seconds(os.getpid()))
                Path(out).write_text(f'{t1[0] - state["t0"][0]} {t1[1] - state["t0"][1]}')
                done.set()
                return
            send()
        reply_sub = node.create_subscription(Float64MultiArray, '/bench_reply', on_reply,
                                             COMMAND_PUB_QOS)
        gate = {'sent': False}

        def start():
            if not gate['sent'] and reply_sub.get_publisher_count() and all(
                    p.get_subscription_count() for p in pubs):
                gate['sent'] = True
                send()
        node.create_timer(0.01, start)
    else:
        reply = node.create_publisher(Float64MultiArray, '/bench_reply', COMMAND_PUB_QOS)
        out_msg = Float64MultiArray(data=[0.0] * 5)

        def on_state(_):
            state['seen'] += 1
            if state['seen'] < k:
                return
            state['seen'] = 0
            if state['round'] == 50:
                state['t0'] = cpu_seconds(os.getpid())
            if state['round'] == rounds + 49:               # ping's last batch
                Path(out).with_name('pong.txt').write_text(
                    str(cpu_seconds(os.getpid()) - state['t0']))
                done.set()
            state['round'] += 1
            reply.publish(out_msg)
        for t in topics:
            node.create_subscription(PointStamped, t, on_state, STATE_PUB_QOS)
    ex = LeanExecutor()
    ex.add_node(node)
    th = threading.Thread(target=ex.spin, daemon=True)
    th.start()
    done.wait(timeout=600)
    ex.shutdown()
    th.join(timeout=5)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


def measure(k: int, rounds: int, domain: int) -> tuple[float, float, float]:
    """(wall, CPU ping, CPU pong) per round [s] for k messages per round."""
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
               ROS_DOMAIN_ID=str(domain), PYTHONPATH=str(ROOT))
    with tempfile.TemporaryDirectory(prefix='bench_dds_') as tmp:
        out = Path(tmp) / 'ping.txt'
        args = [sys.executable, __file__, '--role']
        pong = subprocess.Popen(args + ['pong', str(k), str(rounds), str(out)], env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                start_new_session=True)
        ping = subprocess.Popen(args + ['ping', str(k), str(rounds), str(out)], env=env,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                start_new_session=True)
        try:
            if ping.wait(timeout=600) or pong.wait(timeout=60):
                raise RuntimeError(f'bench_dds role failed: ping {ping.returncode}, '
                                   f'pong {pong.returncode}')
            wall, cpu_ping = map(float, out.read_text().split())
            cpu_pong = float(out.with_name('pong.txt').read_text())
        finally:
            for p in (ping, pong):
                if p.poll() is None:
                    p.kill()
                p.wait()
    return wall / rounds, cpu_ping / rounds, cpu_pong / rounds


def main() -> int:
    if len(sys.argv) > 1 and sys.argv[1] == '--role':
        name, k, rounds, out = sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
        return role(name, k, rounds, out)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument('--rounds', type=int, default=5000)
    ap.add_argument('--domain-id', type=int, default=191)
    ap.add_argument('--messages', type=int, nargs='+', default=[1, 2, 4])
    a = ap.parse_args()
    print(f'# bench_dds: {a.rounds} rounds, {os.cpu_count()} CPUs, domain {a.domain_id}')
    print('\n| messages per round | round trip [ms] | CPU A per round [ms] | CPU B per round '
          '[ms] |\n|---|---|---|---|')
    rows = []
    for k in a.messages:
        wall, ca, cb = measure(k, a.rounds, a.domain_id)
        rows.append((k, wall, ca, cb))
        print(f'| {k} | {wall * 1e3:.3f} | {ca * 1e3:.3f} | {cb * 1e3:.3f} |')
    if len(rows) > 1:
        (k0, w0, a0, b0), (k1, w1, a1, b1) = rows[0], rows[-1]
        dk = k1 - k0
        print(f'\none more message (slope {k0} -> {k1}): wall {(w1 - w0) / dk * 1e3:.3f} ms, '
              f'CPU publisher {(a1 - a0) / dk * 1e3:.3f} ms, subscriber '
              f'{(b1 - b0) / dk * 1e3:.3f} ms; the 1-message round (one message each way): '
              f'CPU {(a0 + b0) * 1e3:.3f} ms in all')
    return 0


if __name__ == '__main__':
    sys.exit(main())
