"""
RunWriter: record a run as a rosbag2 directory holding one MCAP file.

Layout of a run directory ``<path>``::

    <path>/<basename>_0.mcap   MCAP, profile 'ros2', schemas 'ros2msg', messages 'cdr'
    <path>/metadata.yaml       rosbag2 metadata (version 9), written by close()

so ``ros2 bag info``, Foxglove and ``rosbags`` open it. Run configuration goes
into MCAP metadata records (:meth:`RunWriter.add_metadata`).

A write that fails (a full disk, ENOSPC; a file-size limit, EFBIG) ends the recording with a
:class:`RunWriteError`: one line naming the file, how far it got and the ``robot_vib_ctrl
recover`` command that salvages its complete chunks.
"""

from errno import EIO, errorcode
from functools import lru_cache
import io
import os
from pathlib import Path
import shlex

from mcap.writer import CompressionType, Writer
from rosbags.typesys import get_typestore, Stores
from rosbags.typesys.base import TypesysError
import yaml

from .encoders import (
    Float64ArrayEncoder,
    JointStateEncoder,
    PointStampedEncoder,
    STRING,
    Vector3StampedEncoder,
)

ROSBAG2_METADATA_VERSION = 9

# 128 KiB of uncompressed chunk data is ~0.09 s of a real-time run (7000 msg/s of ~200 B
# records incl. MCAP overhead = 1.4 MB/s). The file is unbuffered, so every finished chunk is
# already in the OS: a SIGKILL loses at most the open chunk.
DEFAULT_CHUNK_SIZE = 128 * 1024
LIBRARY = 'robot_vib_ctrl.recording'
#: first byte of an MCAP chunk record: once one is written whole, every message so far is in
#: the file (each record goes to the file in one write; a message joins the open chunk)
_CHUNK_OPCODE = b'\x06'


class RunWriteError(OSError):
    """
    Writing a run failed (a full disk, a file-size limit...): the recording ends there.

    Its message is one line: the file, how far it got, and the command that salvages it.

    Attributes
    ----------
    errno : int or None
        Of the failed call (``errno.ENOSPC``, ``errno.EFBIG``...).
    strerror : str or None
        Its text.
    filename : str
        The file that could not be written (or created).
    run_dir : pathlib.Path
        The run directory.
    bytes_written : int
        Size of the MCAP file when the write failed [bytes].
    messages : int
        Messages in the complete chunks of the file: what ``recover`` gets back.
    last_time_ns : int or None
        Log time (simulation time) of the newest of them [ns]; None without any.
    recover_command : str or None
        The command line that salvages the run (None: nothing to salvage).

    """

    def __init__(self, message, *, errno=None, strerror=None, filename=None, run_dir=None,
                 bytes_written=0, messages=0, last_time_ns=None, recover_command=None):
        super().__init__(message)
        self.errno, self.strerror, self.filename = errno, strerror, filename
        self.run_dir = None if run_dir is None else Path(run_dir)
        self.bytes_written, self.messages = bytes_written, messages
        self.last_time_ns, self.recover_command = last_time_ns, recover_command

    def __str__(self):
        return self.args[0]

    def __reduce__(self):
        state = dict(self.__dict__, errno=self.errno, strerror=self.strerror,
                     filename=self.filename)
        return type(self), (self.args[0],), state


def recover_command(run_dir):
    """
    Return the command line that salvages the run in ``run_dir`` into ``<run_dir>-recovered``.

    Parameters
    ----------
    run_dir : str or os.PathLike
        Run directory.

    Returns
    -------
    str
        ``robot_vib_ctrl recover <run_dir> --out <run_dir>-recovered``, shell-quoted.

    """
    run_dir = Path(run_dir)
    if not run_dir.name:                       # '.', '/'
        run_dir = run_dir.resolve()
    out = run_dir.with_name(run_dir.name + '-recovered')
    return f'robot_vib_ctrl recover {shlex.quote(str(run_dir))} --out {shlex.quote(str(out))}'


def string_cdr(text: str) -> bytes:
    """Serialise a std_msgs/msg/String (rare messages: by rosbags)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    return bytes(store.serialize_cdr(store.types[STRING](data=str(text)), STRING))


def os_error_reason(exc: OSError) -> str:
    """Return an OSError in a few words: ``No space left on device (ENOSPC)``."""
    if isinstance(exc.errno, int) and exc.errno:
        return f'{os.strerror(exc.errno)} ({errorcode.get(exc.errno, exc.errno)})'
    return (str(exc).splitlines() or [type(exc).__name__])[0]


def _open_file(path):
    """Create the raw MCAP file (a test replaces this to fake a full disk)."""
    return io.FileIO(path, 'wb')


class _RunFile:
    """
    The MCAP file, unbuffered: every write reaches the OS whole, or raises.

    A short write is continued (a full disk or a file-size limit gives one before the error).
    It counts the bytes written and calls ``on_chunk()`` after each complete chunk record.
    """

    def __init__(self, raw, on_chunk):
        self.raw, self.on_chunk, self.bytes = raw, on_chunk, 0

    def write(self, data):
        view = memoryview(data)
        done = 0
        while done < len(view):
            n = self.raw.write(view[done:])
            if not n:
                raise OSError(EIO, 'the file took no bytes')
            done += n
            self.bytes += n
        if view[:1] == _CHUNK_OPCODE:
            self.on_chunk()
        return done

    def tell(self):
        return self.bytes

    def flush(self):
        pass

    def close(self):
        self.raw.close()


class _Failed:
    """Stands in for the mcap writer after a failed write: every call raises that error."""

    def __init__(self, error):
        self.error = error

    def __getattr__(self, name):
        def fail(*args, **kwargs):
            raise self.error.with_traceback(None)
        return fail


@lru_cache(maxsize=None)
def message_definition(msgtype):
    r"""
    Return the rosbag2 'ros2msg' schema text of a message type.

    Parameters
    ----------
    msgtype : str
        Type name such as 'sensor_msgs/msg/JointState'.

    Returns
    -------
    str
        Definition with dependencies concatenated in rosbag2's
        '=====\\nMSG: ' format.

    Raises
    ------
    ValueError
        If the type is not in the ROS 2 Jazzy type store.

    """
    try:
        text, _ = get_typestore(Stores.ROS2_JAZZY).generate_msgdef(msgtype, ros_version=2)
    except TypesysError as err:
        raise ValueError(f'cannot record {msgtype!r}: {err}') from None
    return text


def check_run_dir(path, overwrite=False):
    """
    Raise ValueError unless ``path`` can hold a new run (absent, empty, or ``overwrite``).

    Nothing is changed on disk.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f'run path {str(path)!r} exists and is not a directory')
    if path.is_dir() and any(path.iterdir()) and not overwrite:
        raise ValueError(f'run directory {str(path)!r} is not empty: choose another, or '
                         'replace the run in it (--overwrite; overwrite=True in Python)')


def _check_metadata(name, data):
    if not (isinstance(name, str) and isinstance(data, dict) and all(
            isinstance(k, str) and isinstance(v, str) for k, v in data.items())):
        raise TypeError(f'metadata {name!r} must map str to str, got {data!r}')


class RunWriter:
    """
    Write a run (rosbag2 directory with one MCAP file).

    Parameters
    ----------
    path : str or os.PathLike
        Run (bag) directory; created if missing.
    metadata : dict[str, dict[str, str]], optional
        MCAP metadata records written at start, name -> key/value strings.
    overwrite : bool
        Allow an existing non-empty directory: its ``metadata.yaml`` and
        ``*.mcap`` files are deleted, other files are kept.
    chunk_size : int
        Uncompressed MCAP chunk size [bytes]; see ``DEFAULT_CHUNK_SIZE``.

    Raises
    ------
    ValueError
        If ``path`` is a file, or a non-empty directory and not ``overwrite``.

    Notes
    -----
    Chunks are zstd-compressed (the mcap default): ~0.3 us/msg dearer than
    lz4 but ~20 % smaller files; read by Foxglove, rosbag2 and rosbags.
    Times are int nanoseconds. The writer is a context manager; close()
    is idempotent and leaves a complete, indexed file and metadata.yaml.

    A write that fails (OSError: ENOSPC, EFBIG...) raises :class:`RunWriteError`
    from the call that met it (a write, add_metadata, close) or from the
    constructor; the file is closed then, with the chunks completed so far
    (``recover`` salvages them), and without metadata.yaml. Until close(),
    every later write raises the same error; close() then only marks the
    writer closed, it raises nothing more.

    """

    def __init__(self, path, *, metadata=None, overwrite=False,
                 chunk_size=DEFAULT_CHUNK_SIZE):
        metadata = metadata or {}
        for name, data in metadata.items():
            _check_metadata(name, data)
        self.path = Path(path)
        self.mcap_path = self.path / f'{self.path.name}_0.mcap'
        try:
            self._prepare_dir(overwrite)
            raw = _open_file(self.mcap_path)
        except OSError as exc:
            raise RunWriteError(
                f'cannot create the run file {self.mcap_path}: {os_error_reason(exc)}',
                errno=exc.errno, strerror=exc.strerror, filename=str(self.mcap_path),
                run_dir=self.path) from None
        # Unbuffered: every finished chunk reaches the OS when it is written.
        self._file = _RunFile(raw, self._chunk_written)
        self._mcap = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._schemas = {}
        self._channels = {}  # topic -> (channel id, msgtype)
        self._counts = {}  # channel id -> message count
        self._encoders = {}  # topic -> (encoder class, key, encoder, channel id)
        self._t_min = None
        self._t_max = None
        self._complete = (0, None)  # messages in complete chunks, the newest log time
        self.error = None  # the RunWriteError that ended the recording
        self.closed = False
        try:
            self._mcap.start(profile='ros2', library=LIBRARY)
            for name, data in metadata.items():
                self._mcap.add_metadata(name, dict(data))
        except OSError as exc:
            raise self._failed(exc) from None

    def _prepare_dir(self, overwrite):
        check_run_dir(self.path, overwrite)
        if self.path.is_dir():
            for old in [self.path / 'metadata.yaml', *self.path.glob('*.mcap')]:
                old.unlink(missing_ok=True)
        self.path.mkdir(parents=True, exist_ok=True)

    def _chunk_written(self):
        """Note that every message so far is in the file (a chunk record was written)."""
        self._complete = (sum(self._counts.values()), self._t_max)

    def _failed(self, exc):
        """
        Return the RunWriteError of the failed ``exc``, once: close the file, stop writing.

        Nothing more is written to the file: it ends with the chunks completed so far (perhaps
        followed by part of a record), which ``recover`` salvages.
        """
        if self.error is not None:
            return self.error
        messages, last_ns = self._complete
        size = self._file.bytes
        if messages:
            command = recover_command(self.path)
            progress = (f'the messages up to t={last_ns * 1e-9:.3f} s of simulation time '
                        f'({messages} messages) are complete; salvage them with: {command}')
        else:
            command = None
            progress = 'no message was complete yet: nothing to salvage'
        self.error = RunWriteError(
            f'cannot write the run file {self.mcap_path}: {os_error_reason(exc)} after {size} '
            f'bytes; {progress}', errno=exc.errno, strerror=exc.strerror,
            filename=str(self.mcap_path), run_dir=self.path, bytes_written=size,
            messages=messages, last_time_ns=last_ns, recover_command=command)
        self._mcap = _Failed(self.error)
        try:
            self._file.close()
        except OSError:
            pass                        # closing what could not be written: nothing to add
        return self.error

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def add_metadata(self, name, data):
        """
        Add an MCAP metadata record.

        Parameters
        ----------
        name : str
            Record name, e.g. 'robot_vib_ctrl.run'.
        data : dict[str, str]
            Key/value strings.

        """
        self._check_open()
        _check_metadata(name, data)
        try:
            self._mcap.add_metadata(name, dict(data))
        except OSError as exc:
            raise self._failed(exc) from None

    def _check_open(self):
        if self.closed:
            raise ValueError(f'RunWriter for {str(self.path)!r} is closed')

    def _channel(self, topic, msgtype):
        """Return the channel id of topic, registering schema and channel on first use."""
        self._check_open()
        known = self._channels.get(topic)
        if known is not None:
            if known[1] != msgtype:
                raise ValueError(f'topic {topic!r} has type {known[1]!r}, not {msgtype!r}')
            return known[0]
        schema_id = self._schemas.get(msgtype)
        try:
            if schema_id is None:
                text = message_definition(msgtype)
                schema_id = self._mcap.register_schema(msgtype, 'ros2msg', text.encode())
                self._schemas[msgtype] = schema_id
            channel_id = self._mcap.register_channel(
                topic, 'cdr', schema_id, {'offered_qos_profiles': ''})
        except OSError as exc:
            raise self._failed(exc) from None
        self._channels[topic] = (channel_id, msgtype)
        self._counts[channel_id] = 0
        return channel_id

    def _add(self, channel_id, log_time_ns, data, publish_time_ns):
        self._check_open()
        if self._t_min is None:
            self._t_min = self._t_max = log_time_ns
        elif log_time_ns < self._t_min:
            self._t_min = log_time_ns
        elif log_time_ns > self._t_max:
            self._t_max = log_time_ns
        self._counts[channel_id] += 1
        try:
            self._mcap.add_message(channel_id, log_time_ns, data, publish_time_ns)
        except OSError as exc:
            raise self._failed(exc) from None

    def write(self, topic, msgtype, log_time_ns, cdr_bytes, publish_time_ns=None):
        """
        Write an already serialized message of any type.

        Parameters
        ----------
        topic : str
            Topic name.
        msgtype : str
            Type name, e.g. 'std_msgs/msg/String' (must be in the Jazzy type store).
        log_time_ns : int
            Receive/log time [ns].
        cdr_bytes : bytes
            CDR message including the 4-byte encapsulation header.
        publish_time_ns : int, optional
            Publish time [ns]; defaults to ``log_time_ns``.

        """
        channel_id = self._channel(topic, msgtype)
        self._add(channel_id, log_time_ns, cdr_bytes,
                  log_time_ns if publish_time_ns is None else publish_time_ns)

    def _encoder(self, topic, encoder_cls, key):
        """Return (encoder, channel id) for topic, (re)building it when key changes."""
        entry = self._encoders.get(topic)
        if entry is None or entry[1] != key or entry[0] is not encoder_cls:
            channel_id = self._channel(topic, encoder_cls.msgtype)
            entry = (encoder_cls, key, encoder_cls(key), channel_id)
            self._encoders[topic] = entry
        return entry[2], entry[3]

    def write_string(self, topic, log_time_ns, text):
        """
        Write a std_msgs/msg/String (rare messages, e.g. the robot mode: serialised by rosbags).

        Parameters
        ----------
        topic : str
            Topic name.
        log_time_ns : int
            Log time [ns].
        text : str
            The ``data`` field.

        """
        self.write(topic, STRING, log_time_ns, string_cdr(text))

    def write_joint_state(self, topic, stamp_ns, names, position, velocity, effort):
        """
        Write a sensor_msgs/msg/JointState (frame_id '', log time = stamp).

        Parameters
        ----------
        topic : str
            Topic name.
        stamp_ns : int
            Header stamp [ns].
        names : sequence of str
            Joint names, shape (n,).
        position, velocity, effort : sequence of float
            Each shape (n,) or empty; rad, rad/s, N m.

        """
        encoder, channel_id = self._encoder(topic, JointStateEncoder, tuple(names))
        self._add(channel_id, stamp_ns, encoder.encode(stamp_ns, position, velocity, effort),
                  stamp_ns)

    def write_float64_array(self, topic, log_time_ns, data, labels=None):
        """
        Write a std_msgs/msg/Float64MultiArray.

        Parameters
        ----------
        topic : str
            Topic name.
        log_time_ns : int
            Log time [ns].
        data : sequence of float
            Values, shape (k,).
        labels : sequence of (str, int), optional
            Labelled segments concatenated in data (see Float64ArrayEncoder).

        """
        encoder, channel_id = self._encoder(
            topic, Float64ArrayEncoder, () if labels is None else tuple(labels))
        self._add(channel_id, log_time_ns, encoder.encode(data), log_time_ns)

    def write_point(self, topic, stamp_ns, frame_id, xyz):
        """
        Write a geometry_msgs/msg/PointStamped (log time = stamp).

        Parameters
        ----------
        topic : str
            Topic name.
        stamp_ns : int
            Header stamp [ns].
        frame_id : str
            Header frame id.
        xyz : sequence of float
            Point, shape (3,) [m].

        """
        self._write_xyz(PointStampedEncoder, topic, stamp_ns, frame_id, xyz)

    def write_vector3(self, topic, stamp_ns, frame_id, xyz):
        """Write a geometry_msgs/msg/Vector3Stamped; arguments as :meth:`write_point`."""
        self._write_xyz(Vector3StampedEncoder, topic, stamp_ns, frame_id, xyz)

    def _write_xyz(self, encoder_cls, topic, stamp_ns, frame_id, xyz):
        encoder, channel_id = self._encoder(topic, encoder_cls, frame_id)
        self._add(channel_id, stamp_ns, encoder.encode(stamp_ns, xyz), stamp_ns)

    def close(self):
        """
        Finish the MCAP file (summary, indexes) and write metadata.yaml; idempotent.

        Raises
        ------
        RunWriteError
            If this is where writing fails (the last chunk, the summary, metadata.yaml);
            not after a write that failed before (that raised already).

        """
        if self.closed:
            return
        self.closed = True
        if self.error is not None:
            return
        try:
            self._mcap.finish()
            self._file.close()
        except OSError as exc:
            raise self._failed(exc) from None
        except BaseException:
            self._file.close()             # an interrupt: the file is closed all the same
            raise
        try:
            self._write_rosbag2_metadata()
        except OSError as exc:
            raise self._metadata_failed(exc) from None

    def _metadata_failed(self, exc):
        """Return the RunWriteError of a failed metadata.yaml (the MCAP file is complete)."""
        target = self.path / 'metadata.yaml'
        try:
            target.unlink(missing_ok=True)  # no half-written YAML for ros2 bag to choke on
        except OSError:
            pass
        messages, last_ns = self._complete
        when = f' up to t={last_ns * 1e-9:.3f} s of simulation time' if messages else ''
        command = recover_command(self.path)
        self.error = RunWriteError(
            f'cannot write {target}: {os_error_reason(exc)}; the MCAP file is complete '
            f'({messages} messages{when}); make a whole run directory of it with: {command}',
            errno=exc.errno, strerror=exc.strerror, filename=str(target), run_dir=self.path,
            bytes_written=self._file.bytes, messages=messages, last_time_ns=last_ns,
            recover_command=command)
        return self.error

    def _write_rosbag2_metadata(self):
        count = sum(self._counts.values())
        start = self._t_min if count else 0
        duration = self._t_max - self._t_min if count else 0
        info = {
            'version': ROSBAG2_METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': count,
            'topics_with_message_count': [
                {
                    'topic_metadata': {
                        'name': topic,
                        'type': msgtype,
                        'serialization_format': 'cdr',
                        # Version 9 stores the QoS profiles as a YAML list.
                        'offered_qos_profiles': [],
                        'type_description_hash': '',
                    },
                    'message_count': self._counts[channel_id],
                }
                for topic, (channel_id, msgtype) in self._channels.items()
            ],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [self.mcap_path.name],
            'files': [{
                'path': self.mcap_path.name,
                'starting_time': {'nanoseconds_since_epoch': start},
                'duration': {'nanoseconds': duration},
                'message_count': count,
            }],
            'custom_data': {},
            'ros_distro': 'jazzy',
        }
        text = yaml.safe_dump({'rosbag2_bagfile_information': info}, sort_keys=False)
        (self.path / 'metadata.yaml').write_text(text)
