"""
A write failure while recording (a full disk, a file-size limit) ends the run with one line.

The line names the file, how far it got (the simulation time of the last complete message)
and the ``robot_vib_ctrl recover`` command, which salvages the file's complete chunks:

* offline, ``robot_vib_ctrl run`` under ``RLIMIT_FSIZE`` (EFBIG): exit status 1, the line
  last on stderr, no traceback; the command in it recovers the run up to where it stopped;
* :class:`RunWriter` with a file faking ENOSPC: the first failing write raises
  :class:`RunWriteError`, later ones the same, close() nothing more; a failure in close()
  itself (the summary, metadata.yaml) is one RunWriteError too;
* over ROS, the recorder node under ``RLIMIT_FSIZE`` beside a realtime sim: one fatal log
  line, exit status 1, the sim goes on, the file recovers.
"""

import errno
import io
import os
from pathlib import Path
import pickle
import re
import shlex
import signal
import subprocess
import sys
import time
import traceback

import numpy as np
import pytest

from robot_vib_ctrl import topics as T
from robot_vib_ctrl.recording import read_run, recover, RunWriteError, RunWriter
from robot_vib_ctrl.recording import writer as writer_module

ROOT = Path(__file__).resolve().parents[1]
#: the file-size limit of the child processes [bytes]: a few chunks of a run
LIMIT = 200_000
JOINTS = [f'joint{i}' for i in range(1, 6)]
#: run ``python -m <module> <args>`` (argv[3:]) under RLIMIT_FSIZE = argv[1], SIGXFSZ ignored
#: (EFBIG instead); with a scenario in argv[2], a short unrecorded run of it first compiles its
#: numba code, whose cache files (up to megabytes) the limit would refuse on a fresh tree
LIMITED = r"""
import resource, runpy, signal, sys
limit, warm_up, module = int(sys.argv[1]), sys.argv[2], sys.argv[3]
if warm_up:
    from robot_vib_ctrl.offline import run_scenario
    run_scenario(warm_up, ['run.duration=0.002'], record=False)
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
sys.argv = [module, *sys.argv[4:]]
runpy.run_module(module, run_name='__main__', alter_sys=True)
"""
#: the one line: file, error, bytes, simulation time and messages, the recover command
LINE = re.compile(r'cannot write the run file (?P<file>\S+): (?P<reason>.+) after '
                  r'(?P<bytes>\d+) bytes; the messages up to t=(?P<t>[0-9.]+) s of simulation '
                  r'time \((?P<n>\d+) messages\) are complete; salvage them with: '
                  r'(?P<command>robot_vib_ctrl recover .+)$')


def _limited(module, *args, warm_up='', limit=LIMIT):
    """Return the command line running ``python -m module args`` under a file-size limit."""
    return [sys.executable, '-c', LIMITED, str(limit), warm_up, module, *args]


def _recover_as_told(command, cwd):
    """Run the recover command of a message; return the recovered run directory."""
    argv = shlex.split(command)
    assert argv[:2] == ['robot_vib_ctrl', 'recover'] and argv[3] == '--out', argv
    out = subprocess.run([sys.executable, '-m', 'robot_vib_ctrl', *argv[1:]], cwd=cwd,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and 'stopped at:' in out.stdout, out.stdout + out.stderr
    return Path(cwd) / argv[4]


def _check_recovered(run_dir, n, t_ns):
    """Check the recovered run: n messages, the last at t_ns, joint states from 0, no gap."""
    run = read_run(run_dir)
    counts = {topic: len(td) for topic, td in run.topics.items()}
    assert sum(counts.values()) == n, counts
    assert max(int(td.t_ns[-1]) for td in run.topics.values()) == t_ns
    stamps = run.get(T.JOINT_STATES).t_ns
    period = stamps[1] - stamps[0]
    assert stamps[0] == 0 and np.array_equal(stamps, np.arange(len(stamps)) * period)
    assert T.RUN_METADATA in run.metadata
    return run, counts


# ------------------------------------------------------------------------------- offline
def test_offline_run_over_the_file_size_limit_ends_with_one_line(tmp_path):
    run_dir = tmp_path / 'run'
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(ROOT)] + [p for p in os.environ.get('PYTHONPATH', '').split(os.pathsep) if p]))
    t0 = time.monotonic()
    p = subprocess.run(_limited('robot_vib_ctrl', 'run', 'paper', '--set', 'run.duration=5',
                                '--out', 'run', '--quiet', warm_up='paper'),
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    wall = time.monotonic() - t0
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 1, p.stdout[-2000:] + p.stderr[-3000:]
    assert 'Traceback' not in p.stderr, p.stderr[-3000:]
    assert lines and lines[-1].startswith('robot_vib_ctrl run: error: '), p.stderr[-3000:]
    m = LINE.search(lines[-1])
    assert m, lines[-1]
    assert m['file'] == str(Path('run') / 'run_0.mcap')
    assert m['reason'] == 'File too large (EFBIG)'
    assert m['command'] == 'robot_vib_ctrl recover run --out run-recovered'
    assert 'real time' not in p.stdout                   # no metrics: the run did not finish
    size = os.path.getsize(run_dir / 'run_0.mcap')
    assert int(m['bytes']) == size == LIMIT            # it stopped at the first failed write
    assert not (run_dir / 'metadata.yaml').exists()
    n, t = int(m['n']), float(m['t'])
    assert 0.05 < t < 2.0 and n > 1000, lines[-1]
    _, counts = _check_recovered(_recover_as_told(m['command'], tmp_path), n,
                                 round(t * 1e9))
    ticks = counts[T.JOINT_STATES]
    assert abs(ticks - (round(t * 1000) + 1)) <= 1        # 1 kHz from t = 0
    # whole ticks (the viewer's topics aside: /tf and /x_error at 100 Hz, the description once)
    assert all(ticks - 1 <= c <= ticks for topic, c in counts.items()
               if topic not in ('/tf', '/tf_static', T.ROBOT_DESCRIPTION, T.X_ERROR)), counts
    print(f'stopped at t={t} s ({n} messages, {size} bytes) after {wall:.1f} s: {lines[-1]}')


# ---------------------------------------------------------------------------- the writer
class FullDisk(io.FileIO):
    """A file on a disk with ``room`` bytes: a short write, then ENOSPC (as Linux does)."""

    room = 0

    def write(self, data):
        free = self.room - self.tell()
        if free <= 0:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return super().write(bytes(data)[:free])


@pytest.fixture
def disk(monkeypatch):
    """Return the FullDisk class the run writer's files are opened as (set ``room``)."""
    class Disk(FullDisk):
        room = 10 ** 9
    monkeypatch.setattr(writer_module, '_open_file', lambda path: Disk(path, 'wb'))
    return Disk


def _tick(writer, k):
    """Write tick k (at k ms) of two topics."""
    writer.write_joint_state(T.JOINT_STATES, k * 1_000_000, JOINTS, np.full(5, k),
                             np.zeros(5), np.zeros(5))
    writer.write_point(T.EE_POSITION, k * 1_000_000, T.BASE_FRAME, [k, 0.0, 0.0])


def _alone(err):
    """Tell whether err is reported alone: no second error, no 'During handling' chain."""
    text = ''.join(traceback.format_exception(err))
    return text.count('Traceback') == 1 and 'During handling' not in text and \
        'direct cause' not in text


def _write_ticks(writer, ticks):
    """Write ticks 0..ticks-1."""
    for k in range(ticks):
        _tick(writer, k)


def test_writer_raises_one_clear_error_from_the_first_failed_write(tmp_path, disk):
    disk.room = 60_000
    path = tmp_path / 'run'
    ticks = 0
    with pytest.raises(RunWriteError) as info:
        with RunWriter(path, metadata={T.RUN_METADATA: {'seed': '1'}},
                       chunk_size=8192) as writer:
            while ticks < 100_000:
                _tick(writer, ticks)
                ticks += 1
    err = info.value
    assert _alone(err)                                  # close() added nothing
    assert isinstance(err, OSError) and err.errno == errno.ENOSPC
    assert err.filename == str(path / 'run_0.mcap') and err.run_dir == path
    assert err.bytes_written == os.path.getsize(path / 'run_0.mcap') == disk.room
    assert err.recover_command == f'robot_vib_ctrl recover {path} --out {path}-recovered'
    assert str(err) == (
        f'cannot write the run file {path / "run_0.mcap"}: No space left on device (ENOSPC) '
        f'after {disk.room} bytes; the messages up to t={err.last_time_ns * 1e-9:.3f} s of '
        f'simulation time ({err.messages} messages) are complete; salvage them with: '
        f'{err.recover_command}')
    assert '\n' not in str(err)
    assert 0 < err.last_time_ns <= ticks * 1_000_000 and err.messages <= 2 * ticks + 2
    assert writer.closed and writer.error is err
    assert not (path / 'metadata.yaml').exists()       # the file is not a complete run
    with pytest.raises(ValueError, match='closed'):
        writer.write_point(T.EE_POSITION, 0, T.BASE_FRAME, [0, 0, 0])
    writer.close()                                     # idempotent, silent
    copy = pickle.loads(pickle.dumps(err))             # crosses process pools whole
    assert (str(copy), copy.errno, copy.messages, copy.recover_command) == (
        str(err), err.errno, err.messages, err.recover_command)
    # what the message says is what recover gets: every message up to last_time_ns
    rep = recover(path, tmp_path / 'recovered')
    assert rep.messages == err.messages and not rep.complete
    run = read_run(tmp_path / 'recovered')
    assert max(int(td.t_ns[-1]) for td in run.topics.values()) == err.last_time_ns
    x = run.get(T.EE_POSITION)['data'][:, 0]
    assert np.array_equal(x, np.arange(len(x)))
    assert run.metadata[T.RUN_METADATA] == {'seed': '1'}


def test_recover_onto_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, disk):
    source = tmp_path / 'run'
    with RunWriter(source, chunk_size=8192) as writer:
        _write_ticks(writer, 2000)
    before = (source / 'run_0.mcap').read_bytes()
    disk.room = 20_000                                  # the copy does not fit
    out = tmp_path / 'recovered'
    with pytest.raises(RunWriteError) as info:
        recover(source, out)
    err = info.value
    assert _alone(err) and err.errno == errno.ENOSPC and err.recover_command is None
    assert str(err) == (f'cannot write the recovered run {out}: No space left on device '
                        f'(ENOSPC); nothing was kept, {source / "run_0.mcap"} is as it was: '
                        'make room, then run recover again')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['run']     # no staging dir left
    assert (source / 'run_0.mcap').read_bytes() == before
    disk.room = 10 ** 9                                 # room made: the same call works
    assert recover(source, out).complete


def test_writer_after_a_failure_raises_the_same_error_and_close_stays_quiet(tmp_path, disk):
    disk.room = 30_000
    writer = RunWriter(tmp_path / 'run', chunk_size=4096)
    with pytest.raises(RunWriteError) as info:
        _write_ticks(writer, 10_000)
    for again in (lambda: _write_ticks(writer, 1),
                  lambda: writer.write_string(T.ROBOT_MODE, 0, 'RUNNING'),    # a new channel
                  lambda: writer.add_metadata('late', {'a': 'b'})):
        with pytest.raises(RunWriteError) as later:
            again()
        assert later.value is info.value
    writer.close()
    writer.close()
    assert os.path.getsize(tmp_path / 'run' / 'run_0.mcap') == disk.room   # nothing added


@pytest.mark.parametrize('room', [0, 8, 200])
def test_writer_failing_before_any_message_has_nothing_to_salvage(tmp_path, disk, room):
    disk.room = room
    with pytest.raises(RunWriteError, match='no message was complete yet: nothing to salvage'
                       ) as info:
        with RunWriter(tmp_path / 'run', metadata={'big': {'x': 'y' * 1000}}) as writer:
            _write_ticks(writer, 10)
    assert info.value.recover_command is None and info.value.messages == 0
    assert info.value.last_time_ns is None


def test_writer_failing_in_close_raises_one_error(tmp_path, disk):
    path = tmp_path / 'run'
    with RunWriter(tmp_path / 'whole', chunk_size=4096) as w:
        _write_ticks(w, 1000)
    whole = os.path.getsize(tmp_path / 'whole' / 'whole_0.mcap')
    disk.room = whole - 200                     # every chunk fits, the summary does not
    writer = RunWriter(path, chunk_size=4096)
    _write_ticks(writer, 1000)
    with pytest.raises(RunWriteError, match='ENOSPC') as info:
        writer.close()
    err = info.value
    assert _alone(err)
    assert writer.closed and not (path / 'metadata.yaml').exists()
    writer.close()
    assert err.messages == 2000 and err.last_time_ns == 999_000_000
    rep = recover(path, tmp_path / 'recovered')
    assert rep.messages == 2000


def test_writer_failing_on_metadata_yaml_keeps_the_complete_mcap(tmp_path, monkeypatch):
    path = tmp_path / 'run'
    real = Path.write_text

    def full(self, *args, **kwargs):
        if self.name == 'metadata.yaml':
            real(self, 'rosbag2_bagfile_inf')        # half written, then the disk is full
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(self, *args, **kwargs)
    monkeypatch.setattr(Path, 'write_text', full)
    with pytest.raises(RunWriteError) as info:
        with RunWriter(path) as writer:
            _write_ticks(writer, 100)
    err = info.value
    assert _alone(err)
    assert str(err) == (
        f'cannot write {path / "metadata.yaml"}: No space left on device (ENOSPC); the MCAP '
        'file is complete (200 messages up to t=0.099 s of simulation time); make a whole run '
        f'directory of it with: robot_vib_ctrl recover {path} --out {path}-recovered')
    assert not (path / 'metadata.yaml').exists()     # no half-written YAML left
    monkeypatch.undo()
    assert len(read_run(path).get(T.JOINT_STATES)) == 100     # the MCAP file is whole
    rep = recover(path, tmp_path / 'recovered')
    assert rep.complete and rep.messages == 200
    assert (tmp_path / 'recovered' / 'metadata.yaml').exists()


def test_writer_that_cannot_create_its_file_says_so(tmp_path, monkeypatch):
    def refuse(path):
        raise PermissionError(errno.EACCES, os.strerror(errno.EACCES), str(path))
    monkeypatch.setattr(writer_module, '_open_file', refuse)
    with pytest.raises(RunWriteError, match=r'cannot create the run file .*run_0\.mcap: '
                                            r'Permission denied \(EACCES\)$') as info:
        RunWriter(tmp_path / 'run')
    assert info.value.errno == errno.EACCES and info.value.recover_command is None


# ----------------------------------------------------------------------------------- ROS
def _domain_id():
    """Return a ROS_DOMAIN_ID of this test's own (200..229, beside test/ros's 120..199)."""
    return 200 + os.getpid() % 30


def _stop(proc):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def test_recorder_node_over_the_file_size_limit_exits_with_one_fatal_line(tmp_path):
    from robot_vib_ctrl.ros.launcher import node_env
    env = node_env(_domain_id(), tmp_path)
    run_dir = tmp_path / 'run'
    procs = []

    def start(name, argv):
        with open(tmp_path / f'{name}.log', 'wb') as out:
            procs.append(subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT,
                                          stdin=subprocess.DEVNULL, env=env, cwd=tmp_path,
                                          start_new_session=True))
        return procs[-1]
    try:
        # realtime, no controller (the watchdog is armed by a first command only): the sim
        # publishes until stopped; tick 0 waits for the recorder
        sim = start('sim_robot', [sys.executable, '-m', 'robot_vib_ctrl.ros.sim_robot_node',
                                  '--ros-args', '-p', 'mode:=realtime', '-p', 'duration:=0.0',
                                  '-p', 'min_subscribers:=1'])
        rec = start('recorder', _limited(
            'robot_vib_ctrl.ros.recorder_node', '--ros-args', '-p', f'output:={run_dir}',
            '-p', f'topics:=[{T.JOINT_STATES},{T.EE_POSITION}]', '-p', 'lockstep:=false',
            '-p', 'scenario:=ros'))
        code = rec.wait(timeout=60)
        log = (tmp_path / 'recorder.log').read_text(errors='replace')
        assert code == 1, log[-3000:]
        assert sim.poll() is None, (tmp_path / 'sim_robot.log').read_text()[-2000:]
    finally:
        for proc in procs:
            _stop(proc)
    assert 'Traceback' not in log, log[-3000:]
    last = log.strip().splitlines()[-1]
    assert '[FATAL]' in last and '[recorder]' in last, log[-3000:]
    assert log.count('cannot write the run file') == 1
    m = LINE.search(last)
    assert m, last
    assert m['file'] == str(run_dir / 'run_0.mcap') and m['reason'] == 'File too large (EFBIG)'
    assert m['command'] == f'robot_vib_ctrl recover {run_dir} --out {run_dir}-recovered'
    assert int(m['bytes']) == os.path.getsize(run_dir / 'run_0.mcap') == LIMIT
    assert not (run_dir / 'metadata.yaml').exists()
    n, t = int(m['n']), float(m['t'])
    run, counts = _check_recovered(_recover_as_told(m['command'], tmp_path), n,
                                   round(t * 1e9))
    viewer = {'/tf', '/tf_static', T.ROBOT_DESCRIPTION}            # the transforms beside
    assert set(counts) - viewer == {T.JOINT_STATES, T.EE_POSITION} and n > 1000, counts
    print(f'recorder stopped at t={t} s ({n} messages): {last}')
