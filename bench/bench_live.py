"""
What the live view costs the loop: lockstep real-time factor without and with ``--live``.

Four configurations of the 'ros' scenario over ROS (four processes, lockstep, recorded),
alternated ``--repeat`` times: no live view; the live view with no viewer connected; the live
view with one WebSocket client (subprotocol foxglove.sdk.v1) subscribed to every channel; the
same client through the bridge for older viewers (foxglove.websocket.v1, ``live_compat_port``).
Prints each run's real-time factor (the sim's report), the median per configuration, its
ratio to the first, and what the client received.  On a shared machine the spread of single
runs is larger than the effect, so first, without ROS, it measures what serving adds to the
recorder per simulated second: :meth:`LiveView.send` of one tick's messages (1 kHz, the loop's
topics decimated to 100 Hz), with no client, one client subscribed to everything, and that
client through the bridge.
Figures only, no thresholds.

Run: ``python bench/bench_live.py [--duration 10] [--repeat 2] [--domain-id 77]
[--micro-only]`` (loopback discovery, its own ROS_DOMAIN_ID; the server binds 127.0.0.1 on a
free port).
"""

import argparse
import json
from pathlib import Path
import re
import statistics
import sys
import tempfile
import threading
import time

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robot_vib_ctrl.ros.launcher import launch  # noqa: E402, I100

SDK, COMPAT = 'foxglove.sdk.v1', 'foxglove.websocket.v1'


def viewer(url_box, stop, counts, protocol=SDK):
    """Connect to the live view once it is announced; subscribe to everything; count."""
    from websockets.exceptions import ConnectionClosed
    from websockets.sync.client import connect
    while not url_box and not stop.is_set():
        time.sleep(0.01)
    if not url_box:
        return
    with connect(url_box[0], subprotocols=[protocol], proxy=None, max_size=None) as ws:
        subscribed = 0
        while not stop.is_set():
            try:
                msg = ws.recv(timeout=0.5)
            except TimeoutError:
                continue
            except ConnectionClosed:
                break
            if isinstance(msg, str):
                info = json.loads(msg)
                if info.get('op') == 'advertise':
                    subs = [{'id': subscribed + k, 'channelId': c['id']}
                            for k, c in enumerate(info['channels'])]
                    subscribed += len(subs)
                    ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
            else:
                counts['frames'] = counts.get('frames', 0) + 1
                counts['bytes'] = counts.get('bytes', 0) + len(msg)


def micro(ticks=20_000):
    """Print the recorder's cost of serving one tick, without and with a viewer."""
    import numpy as np

    from robot_vib_ctrl import topics as T
    from robot_vib_ctrl.recording import (
        Float64ArrayEncoder,
        JointStateEncoder,
        PointStampedEncoder,
        Vector3StampedEncoder,
    )
    from robot_vib_ctrl.ros.live import LiveView
    names = [f'joint{i}' for i in range(1, 6)]
    js, f64 = JointStateEncoder(names), Float64ArrayEncoder()
    point, vec = PointStampedEncoder(T.BASE_FRAME), Vector3StampedEncoder(T.BASE_FRAME)
    q = np.zeros(5)
    tick = [(T.JOINT_STATES, lambda ns: js.encode(ns, q, q, q)),
            (T.EE_POSITION, lambda ns: point.encode(ns, q[:3])),
            (T.X_DES, lambda ns: point.encode(ns, q[:3])),
            (T.XD_DES, lambda ns: vec.encode(ns, q[:3])),
            (T.COMMANDS, lambda ns: f64.encode(q)),
            (T.ADAPTIVE_STATE, lambda ns: f64.encode(np.zeros(58)))]
    types = {t: {T.JOINT_STATES: 'sensor_msgs/msg/JointState', T.EE_POSITION:
                 'geometry_msgs/msg/PointStamped', T.X_DES: 'geometry_msgs/msg/PointStamped',
                 T.XD_DES: 'geometry_msgs/msg/Vector3Stamped'}.get(
                     t, 'std_msgs/msg/Float64MultiArray') for t, _ in tick}
    data = [[(topic, make(k * 1_000_000)) for topic, make in tick] for k in range(ticks)]
    for clients in ('no viewer', '1 viewer', '1 viewer, bridged'):
        bridged = clients.endswith('bridged')
        view = LiveView(types, '127.0.0.1', 0, 100.0, compat_port=0 if bridged else None)
        url_box, stop, counts = [], threading.Event(), {}
        thread = None
        if clients != 'no viewer':
            url_box.append(view.compat.url if bridged else view.url)
            thread = threading.Thread(target=viewer, daemon=True, args=(
                url_box, stop, counts, COMPAT if bridged else SDK))
            thread.start()
            time.sleep(1.0)                    # connected and subscribed
        cpu = time.process_time()
        wall = time.perf_counter()
        for k, messages in enumerate(data):
            for topic, payload in messages:
                view.send(topic, k * 1_000_000, payload)
        wall = time.perf_counter() - wall
        cpu = time.process_time() - cpu         # this process: the send path, server threads
        time.sleep(0.5)
        stop.set()
        if thread is not None:
            thread.join(10)
        view.close()
        print(f'LiveView.send, {clients:17s}: {wall / ticks * 1e6:5.2f} us of the '
              f'caller per 1 kHz tick ({len(tick)} messages), {cpu / ticks * 1e6:5.2f} us of '
              f'CPU with the server threads (and the client, if any: {counts.get("frames", 0)}'
              ' messages received)', flush=True)


def one_run(kind, duration, domain, logdir):
    """Return (real-time factor, client counts) of one launch."""
    node_params = None if kind == 'off' else {'recorder': {
        'live': True, 'live_port': 0, **({'live_compat_port': 0} if kind == 'bridge' else {})}}
    url_box, stop, counts = [], threading.Event(), {}
    thread = None
    if kind in ('client', 'bridge'):
        thread = threading.Thread(target=viewer, daemon=True, args=(
            url_box, stop, counts, COMPAT if kind == 'bridge' else SDK))
        thread.start()

    def on_live(line):
        url_box.append(re.findall(r'ws://[0-9.]+:\d+', line)[-1])   # the bridge's, if any
    res = launch('ros', [], duration, domain, logdir, node_params=node_params,
                 on_live=on_live if node_params else None)
    stop.set()
    if thread is not None:
        thread.join(10)
    if not res.ok:
        raise SystemExit(f'{kind}: the launch failed: {res.returncodes} (logs {logdir})')
    return res.real_time_factor, counts


def main():
    p = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    p.add_argument('--duration', type=float, default=10.0, help='simulated seconds [10]')
    p.add_argument('--repeat', type=int, default=2, help='runs per configuration [2]')
    p.add_argument('--domain-id', type=int, default=77, help='ROS_DOMAIN_ID [77]')
    p.add_argument('--micro-only', action='store_true', help='only the ROS-free part')
    args = p.parse_args()
    micro()
    if args.micro_only:
        return
    kinds = ('off', 'live', 'client', 'bridge')
    labels = {'off': 'no live view', 'live': '--live, no viewer',
              'client': '--live, 1 viewer on every channel',
              'bridge': '--live, that viewer through the bridge'}
    rtf = {k: [] for k in kinds}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.repeat):
            for kind in kinds:
                factor, counts = one_run(kind, args.duration, args.domain_id,
                                         Path(tmp) / f'{kind}{r}')
                rtf[kind].append(factor)
                extra = (f', the viewer got {counts.get("frames", 0)} messages, '
                         f'{counts.get("bytes", 0) / 1e6:.1f} MB'
                         if kind in ('client', 'bridge') else '')
                print(f'run {r} {labels[kind]:39s} real-time factor {factor:.3f}{extra}',
                      flush=True)
    base = statistics.median(rtf['off'])
    print(f"lockstep 'ros', {args.duration:g} s simulated, median of {args.repeat}:")
    for kind in kinds:
        m = statistics.median(rtf[kind])
        print(f'  {labels[kind]:39s} {m:.3f}  ({m / base:.3f} of no live view)')


if __name__ == '__main__':
    main()
