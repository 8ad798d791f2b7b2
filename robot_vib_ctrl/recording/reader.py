"""
read_run: load a run (rosbag2 directory or .mcap file) into numpy arrays.

Messages are selected through the MCAP index (chunk index by topic and time),
so only the chunks that hold the requested topics and time range are read.
The fixed types are decoded in bulk (:mod:`robot_vib_ctrl.recording.decoders`);
any other type is decoded message by message with mcap_ros2.
"""

from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
import numpy as np

from .decoders import decode_fixed, has_fast_decoder
from .encoders import NS_PER_S

_NO_SUMMARY = ('no MCAP summary/index (the file is truncated or its writer did not close it; '
               '`robot_vib_ctrl recover RUN --out NEW` salvages its complete chunks)')


class RunFileError(Exception):
    """A run path is missing, not an MCAP file, truncated or corrupt."""


@dataclass
class TopicData:
    """
    Messages of one topic, in log-time order.

    Attributes
    ----------
    msgtype : str
        Message type, e.g. 'sensor_msgs/msg/JointState'.
    t_ns : numpy.ndarray
        Log times, int64 [ns], shape (N,).
    t : numpy.ndarray
        Log times, float64 [s], shape (N,).
    stamp : numpy.ndarray
        Header stamps, float64 [s], shape (N,); equal to ``t`` for types
        without a header.
    fields : dict[str, numpy.ndarray]
        Values of the fixed types, float64: JointState -> 'position',
        'velocity', 'effort', each (N, n); Float64MultiArray -> 'data' (N, k);
        PointStamped / Vector3Stamped -> 'data' (N, 3). Empty otherwise.
    names : list[str]
        JointState joint names, shape (n,); empty for other types.
    labels : list[tuple[str, int]]
        Float64MultiArray ``layout.dim`` as (label, size); by the project
        convention, labelled segments are concatenated in 'data'.
    frame_id : str or None
        Header frame id of the fixed stamped types.
    messages : list or None
        mcap_ros2 decoded messages, shape (N,), for other types, or for a
        fixed type whose layout changes within the run (joint names, frame
        id, array lengths), in which case ``fields`` is empty. None when
        ``fields`` holds the data.

    """

    msgtype: str
    t_ns: np.ndarray
    t: np.ndarray
    stamp: np.ndarray
    fields: dict = field(default_factory=dict)
    names: list = field(default_factory=list)
    labels: list = field(default_factory=list)
    frame_id: str | None = None
    messages: list | None = None

    def __len__(self):
        return len(self.t_ns)

    def __getitem__(self, name):
        """Return ``fields[name]``; KeyError lists the available fields."""
        try:
            return self.fields[name]
        except KeyError:
            raise KeyError(
                f'no field {name!r} for {self.msgtype}; fields: {sorted(self.fields)}'
            ) from None

    def segment(self, label):
        """
        Return one labelled segment of a Float64MultiArray topic.

        Parameters
        ----------
        label : str
            Segment label, e.g. 'theta_hat'.

        Returns
        -------
        numpy.ndarray
            Columns of ``fields['data']`` of that segment, shape (N, size).

        """
        offset = 0
        for name, size in self.labels:
            if name == label:
                return self['data'][:, offset:offset + size]
            offset += size
        raise KeyError(f'no segment {label!r}; labels: {[name for name, _ in self.labels]}')


@dataclass
class Run:
    """
    A run loaded by :func:`read_run`.

    Attributes
    ----------
    path : pathlib.Path
        The MCAP file read.
    metadata : dict[str, dict[str, str]]
        MCAP metadata records, name -> key/value strings.
    topics : dict[str, TopicData]
        Topic name -> data (only the selected topics).

    """

    path: Path
    metadata: dict
    topics: dict

    def get(self, topic):
        """Return the data of a topic; KeyError lists the available topics."""
        try:
            return self.topics[topic]
        except KeyError:
            raise KeyError(
                f'topic {topic!r} not in run {str(self.path)!r}; topics: {sorted(self.topics)}'
            ) from None


def find_mcap(path):
    """
    Return the MCAP file of a run.

    Parameters
    ----------
    path : str or os.PathLike
        Run directory (holding exactly one .mcap file) or .mcap file.

    Raises
    ------
    RunFileError
        If the path is missing or the directory does not hold one .mcap file.

    """
    path = Path(path)
    if not path.exists():
        raise RunFileError(f'{str(path)!r}: no such run file or directory')
    if not path.is_dir():
        return path
    files = sorted(path.glob('*.mcap'))
    if len(files) != 1:
        raise RunFileError(
            f'{str(path)!r}: a run directory holds one .mcap file, found {len(files)}')
    return files[0]


@contextmanager
def _file_errors(path, action):
    """Turn any error of the mcap library while doing action into a RunFileError."""
    try:
        yield
    except Exception as err:  # noqa: B902 (mcap raises many types on corrupt input)
        raise RunFileError(f'{str(path)!r}: {action} ({type(err).__name__}: {err})') from None


def read_run(path, topics=None, start_ns=None, end_ns=None, progress=None):
    """
    Read a run.

    Parameters
    ----------
    path : str or os.PathLike
        Run directory or .mcap file.
    topics : str or iterable of str, optional
        Topics to read; all by default.
    start_ns, end_ns : int, optional
        Log-time range [ns], half-open: ``start_ns <= t < end_ns``.
    progress : callable, optional
        ``progress(read, total)`` every 20000 messages and at the end; ``total`` is the
        number of messages of the selected topics in the file (from the summary; with a
        time range, scaled to the range).

    Returns
    -------
    Run
        Metadata and per-topic data; every selected topic is present, with
        N = 0 if it has no message in the range.

    Raises
    ------
    RunFileError
        If the path is missing, not MCAP, truncated (no summary: the writer
        did not close it) or corrupt.
    KeyError
        If a requested topic is not in the run.

    """
    mcap_path = find_mcap(path)
    with open(mcap_path, 'rb') as stream:
        with _file_errors(mcap_path, 'not an MCAP file'):
            reader = make_reader(stream)
        with _file_errors(mcap_path, _NO_SUMMARY):
            summary = reader.get_summary()
        if summary is None:
            raise RunFileError(f'{str(mcap_path)!r}: {_NO_SUMMARY}')
        channels = _select_channels(mcap_path, summary, topics)
        with _file_errors(mcap_path, 'cannot read messages'):
            metadata = {record.name: dict(record.metadata) for record in reader.iter_metadata()}
            raw = {topic: ([], []) for topic in channels}
            counts = summary.statistics.channel_message_counts if summary.statistics else {}
            total = sum(n for cid, n in counts.items()
                        if summary.channels[cid].topic in channels)
            st = summary.statistics
            if st is not None and (start_ns is not None or end_ns is not None) \
                    and st.message_end_time > st.message_start_time:
                lo = max(st.message_start_time, start_ns or 0)
                hi = min(st.message_end_time, end_ns if end_ns is not None else 1 << 62)
                total = int(total * max(0, hi - lo) /
                            (st.message_end_time - st.message_start_time))  # an estimate
            read = 0
            for _, channel, message in reader.iter_messages(
                    topics=set(channels), starting_at=start_ns, ending_before=end_ns,
                    log_time_order=False):
                datas, times = raw[channel.topic]
                datas.append(message.data)
                times.append(message.log_time)
                read += 1
                if progress is not None and read % 20000 == 0:
                    progress(read, total)
            if progress is not None:
                progress(read, total)
    with _file_errors(mcap_path, 'cannot decode messages'):
        data = {topic: _decode(schema, *raw[topic]) for topic, schema in channels.items()}
    return Run(mcap_path, metadata, data)


def _select_channels(path, summary, topics):
    """Return topic -> schema of the selected topics, in file order."""
    channels = {}
    for channel in summary.channels.values():
        schema = summary.schemas.get(channel.schema_id)
        if schema is None or channel.message_encoding != 'cdr':
            raise RunFileError(f'{str(path)!r}: topic {channel.topic!r} is not ROS 2 CDR')
        if channels.setdefault(channel.topic, schema).name != schema.name:
            raise RunFileError(f'{str(path)!r}: topic {channel.topic!r} has several types')
    if topics is None:
        return channels
    topics = [topics] if isinstance(topics, str) else list(topics)
    missing = [topic for topic in topics if topic not in channels]
    if missing:
        raise KeyError(f'topics {missing} not in run {str(path)!r}; topics: {sorted(channels)}')
    return {topic: channels[topic] for topic in topics}


def _decode(schema, datas, times):
    t_ns = np.array(times, np.int64)
    order = np.argsort(t_ns, kind='stable')
    if np.any(order != np.arange(len(order))):
        t_ns = t_ns[order]
        datas = [datas[i] for i in order]
    t = t_ns / NS_PER_S
    fixed = decode_fixed(schema.name, datas) if has_fast_decoder(schema.name) else None
    if fixed is not None:
        stamp_ns, fields, info = fixed
        stamp = t if stamp_ns is None else stamp_ns / NS_PER_S
        return TopicData(schema.name, t_ns, t, stamp, fields, **info)
    decoder = DecoderFactory().decoder_for('cdr', schema)
    messages = [decoder(d) for d in datas]
    try:
        stamp = np.array(
            [m.header.stamp.sec * NS_PER_S + m.header.stamp.nanosec for m in messages],
            np.int64) / NS_PER_S
    except AttributeError:
        stamp = t
    return TopicData(schema.name, t_ns, t, stamp, messages=messages)
