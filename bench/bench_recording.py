"""
Benchmark of robot_vib_ctrl.recording on a synthetic 25 s, 1 kHz, 7-topic run.

Prints figures only: encode cost, full RunWriter cost, raw mcap Writer cost
per compression, read throughput, and the cost of the viewer's transforms (/tf per
joint-state sample: Pinocchio frame placements + TFMessage encoding + MCAP write, per arm),
each the best of REPEAT runs (the machine may be shared).
Run: ``python bench/bench_recording.py``.
"""

import os
from pathlib import Path
import sys
import tempfile
import time

from mcap.writer import CompressionType, Writer
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robot_vib_ctrl.recording import (  # noqa: E402, I100
    DEFAULT_CHUNK_SIZE,
    Float64ArrayEncoder,
    JointStateEncoder,
    PointStampedEncoder,
    read_run,
    RunWriter,
    Vector3StampedEncoder,
)

TICKS = 25_000  # 25 s at 1 kHz
REPEAT = 3
T0_NS = 1_700_000_000_000_000_000
NAMES = ['shoulder_pan', 'shoulder_lift', 'elbow', 'wrist_1', 'wrist_2']
LABELS = [('theta_hat', 4), ('beta_hat', 1), ('Theta_hat', 28), ('Upsilon_hat', 25)]


def best_time(function):
    """Return the smallest wall time [s] of REPEAT calls of function()."""
    times = []
    for _ in range(REPEAT):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)


def synthetic_run():
    """Return tick stamps [ns] shape (T,) and smooth signals of a run."""
    t = np.arange(TICKS) * 1e-3
    phase = np.arange(58) * 0.1
    return T0_NS + np.arange(TICKS) * 1_000_000, {
        'q': np.sin(t[:, None] + phase[:5]),
        'qd': np.cos(t[:, None] + phase[:5]),
        'tau': 0.1 * np.sin(3 * t[:, None] + phase[:5]),
        'x': np.sin(t[:, None] + phase[:3]),
        'adaptive': np.tanh(t[:, None] * 0.1 + phase),
    }


def write_tick(writer, stamp, s, i):
    """Write the 7 messages of tick i."""
    writer.write_joint_state('/joint_states', stamp, NAMES, s['q'][i], s['qd'][i], s['tau'][i])
    writer.write_float64_array('/forward_velocity_controller/commands', stamp, s['qd'][i])
    writer.write_point('/ee_position', stamp, 'base_link', s['x'][i])
    writer.write_point('/x_des', stamp, 'base_link', s['x'][i])
    writer.write_vector3('/xd_des', stamp, 'base_link', s['x'][i])
    writer.write_float64_array('/controller/adaptive_state', stamp, s['adaptive'][i], LABELS)
    writer.write_vector3(
        '/sim_robot/ground_truth/base_acceleration', stamp, 'base_link', s['x'][i])


def bench_encode(stamps, s):
    """Print encode cost per message type; return all encoded messages in tick order."""
    stamps = stamps.tolist()
    js, f64, f64l = JointStateEncoder(NAMES), Float64ArrayEncoder(), Float64ArrayEncoder(LABELS)
    point, vec = PointStampedEncoder('base_link'), Vector3StampedEncoder('base_link')
    cases = {
        'JointState (5 joints)':
            lambda i: js.encode(stamps[i], s['q'][i], s['qd'][i], s['tau'][i]),
        'Float64MultiArray (5)': lambda i: f64.encode(s['qd'][i]),
        'Float64MultiArray (58, labelled)': lambda i: f64l.encode(s['adaptive'][i]),
        'PointStamped': lambda i: point.encode(stamps[i], s['x'][i]),
        'Vector3Stamped': lambda i: vec.encode(stamps[i], s['x'][i]),
    }
    per_tick = {'JointState (5 joints)': 1, 'Float64MultiArray (5)': 1,
                'Float64MultiArray (58, labelled)': 1, 'PointStamped': 2, 'Vector3Stamped': 2}
    print('encode (ndarray rows as input):')
    tick_cost = 0.0
    for name, encode in cases.items():
        cost = best_time(lambda encode=encode: [encode(i) for i in range(TICKS)]) / TICKS * 1e6
        tick_cost += per_tick[name] * cost
        print(f'  {name:34s} {cost:6.2f} us/msg')
    label = 'mean over the 7 messages of a tick'
    print(f'  {label:34s} {tick_cost / 7:6.2f} us/msg')
    return {name: [encode(i) for i in range(TICKS)] for name, encode in cases.items()}


def bench_write(stamps, s, directory):
    """Print the full RunWriter cost (encode + MCAP) per message."""
    path = Path(directory, 'bench_run')
    stamps = stamps.tolist()

    def write():
        with RunWriter(path, overwrite=True) as writer:
            for i, stamp in enumerate(stamps):
                write_tick(writer, stamp, s, i)

    elapsed = best_time(write)
    size = sum(f.stat().st_size for f in path.iterdir())
    print(f'RunWriter full write: {elapsed / (7 * TICKS) * 1e6:.2f} us/msg '
          f'({7 * TICKS} msgs in {elapsed:.2f} s, {size / 1e6:.1f} MB on disk, '
          f'chunk {DEFAULT_CHUNK_SIZE // 1024} KiB)')
    return path


def write_raw_mcap(path, compression, stamps, payloads):
    """Write pre-encoded payloads (7 per tick) with the bare mcap Writer."""
    with open(path, 'wb') as stream:
        writer = Writer(stream, chunk_size=DEFAULT_CHUNK_SIZE, compression=compression)
        writer.start('ros2', 'bench')
        schema = writer.register_schema('x', 'ros2msg', b'')
        channels = [writer.register_channel(f'/t{k}', 'cdr', schema) for k in range(7)]
        for i, stamp in enumerate(stamps):
            for k, channel in enumerate(channels):
                writer.add_message(channel, stamp, payloads[min(k, 4)][i], stamp)
        writer.finish()


def bench_mcap_writer(stamps, encoded, directory):
    """Print the mcap Writer.add_message cost alone, per compression, for pre-encoded data."""
    print(f'mcap Writer.add_message alone (pre-encoded, chunk {DEFAULT_CHUNK_SIZE // 1024} KiB):')
    payloads = list(encoded.values())
    path = Path(directory, 'raw.mcap')
    for compression in (CompressionType.NONE, CompressionType.LZ4, CompressionType.ZSTD):
        elapsed = best_time(
            lambda compression=compression:
                write_raw_mcap(path, compression, stamps.tolist(), payloads))
        print(f'  {compression.name:5s} {elapsed / (7 * TICKS) * 1e6:6.2f} us/msg, '
              f'{os.path.getsize(path) / 1e6:5.1f} MB')


def bench_read(path):
    """Print read throughput for all topics, one topic and a time window."""
    for label, kwargs in [
            ('all topics', {}),
            ('/joint_states only', {'topics': ['/joint_states']}),
            ('all topics, 5 s window', {'start_ns': T0_NS + 10 * 10**9,
                                        'end_ns': T0_NS + 15 * 10**9})]:
        elapsed = best_time(lambda kwargs=kwargs: read_run(path, **kwargs))
        count = sum(len(data) for data in read_run(path, **kwargs).topics.values())
        print(f'read_run {label:24s} {count / elapsed:10.0f} msgs/s '
              f'({count} msgs in {elapsed:.3f} s)')


def bench_transforms(directory):
    """Print the cost of /tf per joint-state sample, and per simulated second at 1 kHz, 100 Hz."""
    from robot_vib_ctrl.core import arm_urdf, describe
    from robot_vib_ctrl.recording import RunTransforms
    samples = 5000
    print(f'/tf per joint-state sample (RunTransforms, {samples} samples):')
    for arm in ('paper', 'ur5e', 'panda'):
        text, _ = arm_urdf(arm)
        joints = describe({'urdf': arm}).joints
        q = np.sin(np.arange(samples)[:, None] * 1e-3 + np.arange(len(joints)))
        rows = q.tolist()
        path = Path(directory, f'tf_{arm}')
        with RunWriter(path, overwrite=True) as writer:
            tf = RunTransforms(text, joints, writer, rate=0)
            tf.start(0)
            fk = best_time(lambda tf=tf, rows=rows: [tf.links.moving(r) for r in rows])
            full = best_time(lambda tf=tf, rows=rows: [tf.joint_state(i * 1_000_000, r)
                                                       for i, r in enumerate(rows)])
            goal = best_time(lambda tf=tf, rows=rows: [tf.x_des(i * 1_000_000, r[:3])
                                                       for i, r in enumerate(rows)])
            fk, full, goal = (v / samples * 1e6 for v in (fk, full, goal))
        per_s = {rate: (full + goal) * rate / 1e3 for rate in (1000, 100)}
        print(f'  {arm:6s} {len(tf.links.moving_frames)} moving, {len(tf.links.static)} '
              f'static: frames {fk:5.1f} us, + encode and write {full:5.1f} us, x_des '
              f'{goal:4.1f} us; per simulated second {per_s[1000]:5.1f} ms at 1 kHz, '
              f'{per_s[100]:4.1f} ms at 100 Hz (the default tf_rate)')


def main():
    stamps, signals = synthetic_run()
    with tempfile.TemporaryDirectory() as directory:
        encoded = bench_encode(stamps, signals)
        path = bench_write(stamps, signals, directory)
        bench_mcap_writer(stamps, encoded, directory)
        bench_read(path)
        bench_transforms(directory)


if __name__ == '__main__':
    main()
