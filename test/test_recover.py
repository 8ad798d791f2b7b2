"""Runs survive a killed writer: `recover` salvages every complete chunk."""

import os
from pathlib import Path
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from robot_vib_ctrl import topics as T
from robot_vib_ctrl.recording import read_run, recover, RunFileError, RunWriter

WRITER = r"""
import os, sys, time
import numpy as np
from robot_vib_ctrl.recording import RunWriter
path, progress = sys.argv[1], sys.argv[2]
w = RunWriter(path, metadata={'robot_vib_ctrl.run': {'seed': '1'}})
names = ['joint1', 'joint2', 'joint3', 'joint4', 'joint5']
k = 0
while True:
    ns = k * 1_000_000
    w.write_joint_state('/joint_states', ns, names, np.full(5, k), np.zeros(5), np.zeros(5))
    w.write_point('/ee_position', ns, 'base_link', [k, 0.0, 0.0])
    k += 1
    if k % 500 == 0:                     # atomically: the test never reads a half-written file
        with open(progress + '.tmp', 'w') as f:
            f.write(str(k))
        os.replace(progress + '.tmp', progress)
"""


def test_truncated_file_is_recovered(tmp_path):
    with RunWriter(tmp_path / 'run', metadata={T.RUN_METADATA: {'seed': '3'}}) as w:
        for k in range(20000):
            w.write_point(T.EE_POSITION, k * 1000, T.BASE_FRAME, [k, 0, 0])
    mcap = next((tmp_path / 'run').glob('*.mcap'))
    data = mcap.read_bytes()
    broken = tmp_path / 'broken.mcap'
    broken.write_bytes(data[:len(data) * 6 // 10])
    with pytest.raises(RunFileError, match='recover'):
        read_run(broken)
    rep = recover(broken, tmp_path / 'salvaged')
    assert not rep.complete and 'EndOfFile' in rep.reason
    run = read_run(tmp_path / 'salvaged')
    x = run.get(T.EE_POSITION)['data'][:, 0]
    assert 0.4 * 20000 < len(x) < 20000
    assert np.array_equal(x, np.arange(len(x)))          # in order, nothing invented
    assert run.metadata[T.RUN_METADATA] == {'seed': '3'}
    # a complete file is copied whole
    whole = recover(tmp_path / 'run', tmp_path / 'copy')
    assert whole.complete and whole.messages == 20000


def test_sigkill_mid_run_loses_at_most_the_open_chunk(tmp_path):
    progress = tmp_path / 'progress'
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parents[1]))
    with open(tmp_path / 'writer.log', 'w') as log:
        proc = subprocess.Popen([sys.executable, '-c', WRITER, str(tmp_path / 'run'),
                                 str(progress)], stdout=log, stderr=log, env=env,
                                start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        written = 0
        while time.monotonic() < deadline and written < 3000:
            time.sleep(0.05)
            written = int(progress.read_text()) if progress.exists() else 0
        assert written >= 3000, f'the writer reached only {written} ticks in 60 s'
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    rep = recover(tmp_path / 'run', tmp_path / 'salvaged')
    run = read_run(tmp_path / 'salvaged')
    n = len(run.get(T.JOINT_STATES))
    # one 128 KiB chunk holds ~500 ticks of these two topics: at most that is lost
    assert n >= written - 600, (n, written)
    assert np.array_equal(run.get(T.JOINT_STATES)['position'][:, 0], np.arange(n))
    assert rep.per_topic[T.JOINT_STATES] == n
    print(f'written {written}, recovered {n}')


def test_recover_rejects_non_mcap(tmp_path):
    bad = tmp_path / 'x.mcap'
    bad.write_text('not an mcap file at all')
    with pytest.raises(RunFileError, match='not an MCAP file'):
        recover(bad, tmp_path / 'out')
    assert not (tmp_path / 'out').exists()            # nothing half-made


def _record_boundaries(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, end, opcode) of every top-level MCAP record (after the 8-byte magic)."""
    import struct
    out, offset = [], 8
    while offset + 9 <= len(data):
        opcode, length = data[offset], struct.unpack_from('<Q', data, offset + 1)[0]
        out.append((offset, offset + 9 + length, opcode))
        offset += 9 + length
    return out


def test_recover_never_fails_at_any_truncation_and_keeps_every_complete_chunk(tmp_path):
    """
    Check that recover never fails at any truncation and keeps every complete chunk.

    Truncation at every record boundary (and one byte either side) and at random offsets:
    a RunFileError when not even the header is left, else a run holding a prefix of the
    messages that includes every chunk completed before the cut.  Nothing is left behind.
    """
    CHUNK = 0x06
    with RunWriter(tmp_path / 'run', metadata={T.RUN_METADATA: {'seed': '3'}},
                   chunk_size=2048) as w:
        for k in range(600):
            w.write_point(T.EE_POSITION, k * 1000, T.BASE_FRAME, [k, 0, 0])
            if k % 7 == 0:
                w.write_float64_array(T.COMMANDS, k * 1000, np.full(5, k))
    data = next((tmp_path / 'run').glob('*.mcap')).read_bytes()
    records = _record_boundaries(data)
    assert records[0][2] == 0x01                     # the header
    chunks = [(start, end) for start, end, op in records if op == CHUNK]
    assert len(chunks) >= 20
    rng = np.random.default_rng(7)
    offsets = {0, 1, 7, 8, 9, len(data) - 1, len(data)}
    for start, end, _ in records:
        offsets.update((start - 1, start, start + 1, end - 1, end, end + 1))
    offsets.update(rng.integers(0, len(data), 500 - len(offsets) + 50).tolist())
    offsets = sorted(o for o in offsets if 0 <= o <= len(data))
    assert len(offsets) >= 500
    full = [float(x) for x in read_run(tmp_path / 'run').get(T.EE_POSITION)['data'][:, 0]]
    counts = {}
    broken = tmp_path / 'broken.mcap'
    for cut in offsets:
        broken.write_bytes(data[:cut])
        out = tmp_path / f'out{cut}'
        try:
            rep = recover(broken, out)
        except RunFileError as exc:
            assert cut < records[0][1], (cut, exc)    # only a cut into the header record
            assert not out.exists()
            continue
        x = read_run(out).get(T.EE_POSITION)['data'][:, 0] if rep.per_topic.get(
            T.EE_POSITION) else np.zeros(0)
        assert list(x) == full[:len(x)], cut           # a prefix, in order, nothing invented
        assert rep.complete == (cut == len(data)), (cut, rep.reason)
        counts[cut] = rep.messages
        assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith('.')) == []
    cuts = sorted(counts)
    assert all(counts[a] <= counts[b] for a, b in zip(cuts, cuts[1:], strict=False))    # monotone
    for start, end in chunks:                        # a completed chunk is always kept
        before = max((c for c in cuts if c <= start), default=None)
        if before is not None and end in counts:
            assert counts[end] > counts[before], (start, end)
    assert counts[len(data)] == 600 + 86


def test_recover_refuses_an_occupied_output_and_writes_nothing(tmp_path):
    with RunWriter(tmp_path / 'run') as w:
        w.write_point(T.EE_POSITION, 0, T.BASE_FRAME, [0, 0, 0])
    (tmp_path / 'out').mkdir()
    (tmp_path / 'out' / 'keep.txt').write_text('mine')
    with pytest.raises(ValueError, match='--overwrite'):
        recover(tmp_path / 'run', tmp_path / 'out')
    assert [p.name for p in (tmp_path / 'out').iterdir()] == ['keep.txt']
    rep = recover(tmp_path / 'run', tmp_path / 'out', overwrite=True)
    assert rep.complete and rep.messages == 1
    assert sorted(p.name for p in (tmp_path / 'out').iterdir()) == [
        'keep.txt', 'metadata.yaml', 'out_0.mcap']
