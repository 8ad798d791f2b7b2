"""
Node ``recorder``: writes what goes over DDS into a run file (:class:`RunWriter`), raw CDR.

A passive observer: it subscribes to its ``topics`` (reliable, volatile, deep queue) without
deserialising, and writes every message as received.  Log times follow the offline run files
(:mod:`robot_vib_ctrl.offline`): a stamped message is logged at its header stamp; an unstamped
one (commands, adaptive state) at the stamp of the ``/joint_states`` it answers, i.e. in
lockstep the i-th message at the i-th joint-state stamp (docs/interfaces.md), in realtime at
the latest joint-state stamp.  So :func:`robot_vib_ctrl.recording.read_run` reads a ROS run
exactly like an offline one.  A ``/sim_robot/tick_stats`` batch (realtime only) is logged at
the simulation time of its last tick (its last ``t``); ``/sim_robot/robot_mode`` (latched,
read transient-local) at the newest joint-state stamp when it arrives (0 before the first).

On SIGINT/SIGTERM it first takes what DDS already delivered to its readers (the sim's last
tick-statistics batch, the last mode), then closes the run file.

A write that fails (a full disk, a file-size limit) ends the recording: the node logs one
fatal line (the file, how far it got, the ``robot_vib_ctrl recover`` command) and exits with
status 1, the file kept as it is for ``recover``.

Start-up: it subscribes to ``/joint_states`` last, once every other topic (``OPTIONAL`` ones
aside) has a publisher (or after ``discovery_timeout``); with the sim's ``min_subscribers``
counting it, tick 0 is not published before the recorder listens.  With ``stop_after`` > 0
it exits by itself once every topic has reached that simulation time (``grace`` s at most
after ``/joint_states`` did).

Transforms (``transforms``, on by default): the recorder also reads the robot's
``/robot_description`` (latched; waited for at start like a topic) and records what a 3D viewer
needs (:class:`robot_vib_ctrl.recording.RunTransforms`): the URDF with primitives for meshes,
``/tf_static`` at the first joint state, and ``/tf`` at ``tf_rate`` Hz of simulation time (the
joints, from the joint state's positions with Pinocchio, and the frame ``x_des``, each stamped
with its sample's stamp).  Only the kept joint states are deserialised.  An x_des transform is
written once the joint state of its stamp is in, after that joint state's transforms, so two
runs of one seed write identical files.

With x and x_des recorded, it also writes ``/x_error`` (x - x_des at x's stamps, with the
newest x_des not after x, at ``tf_rate``: :class:`robot_vib_ctrl.recording.TrackingError`),
what the shipped layout's error plot reads.

Live view (``live``): the same messages go to a foxglove-sdk WebSocket server on
``live_host:live_port`` (:class:`robot_vib_ctrl.ros.live.LiveView`), and with
``live_compat_port`` >= 0 to viewers of the older subprotocol on that port; the URLs are logged.
"""

from collections import deque
import importlib
import json
import struct
import sys
import time

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from .. import topics as T
from ..core import load_scenario, run_metadata
from ..recording import RunTransforms, RunWriteError, RunWriter, TF, TrackingError
from ..stamps import NS_PER_S, seconds_to_ns
from . import conversions as cv
from .runtime import LATCHED_QOS, NodeError, PackageNode, POLL_PERIOD, run, STATUS_SUB_QOS
from .wire import JointStateReader, XyzStampedReader

DEFAULT_TOPICS = [T.JOINT_STATES, T.EE_POSITION, T.X_DES, T.XD_DES, T.COMMANDS,
                  T.ADAPTIVE_STATE, T.TICK_STATS, T.ROBOT_MODE]
#: recorded when published, not waited for at start (only a realtime sim publishes tick
#: statistics; a real robot's driver has no /sim_robot/robot_mode), nor at the end
OPTIONAL = {T.TICK_STATS, T.ROBOT_MODE}
#: message types with a std_msgs/Header first (stamp right after the CDR header)
STAMPED = {'sensor_msgs/msg/JointState', 'geometry_msgs/msg/PointStamped',
           'geometry_msgs/msg/Vector3Stamped'}
_STAMP = {1: struct.Struct('<iI'), 0: struct.Struct('>iI')}    # by CDR endianness byte
#: a stamp within this of stop_after counts as the last tick [ns]
STAMP_TOLERANCE_NS = 1000
RECORDER_METADATA = 'robot_vib_ctrl.recorder'
#: once every topic has a publisher, wait this long for a /robot_description that has none
#: yet [s] (it is discovered with the robot's other topics)
DESCRIPTION_WAIT = 2.0
#: the recorder's readers: reliable, transient local (the run's writers are: a reader that a
#: writer matches only after the first ticks still gets them from its history), and a deep
#: reader history: DDS acknowledges a sample once it is in this history, so the writers (depth
#: 1000) may drop it; a recorder whose Python side falls behind (a busy machine, loop nodes
#: at SCHED_FIFO) then buffers up to this many messages per topic instead of losing them
RECORDER_DEPTH = 200_000
RECORDER_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECORDER_DEPTH,
                          reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: ... for the ``volatile_topics``: any reliable writer matches it
RECORDER_VOLATILE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=RECORDER_DEPTH,
                                   reliability=ReliabilityPolicy.RELIABLE,
                                   durability=DurabilityPolicy.VOLATILE)


def message_class(msgtype: str):
    """Return the Python class of a type name such as 'sensor_msgs/msg/JointState'."""
    package, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.{kind}'), name)


def cdr_stamp_ns(data: bytes) -> int:
    """Header stamp [ns] of a serialized stamped message (CDR, either endianness)."""
    sec, nanosec = _STAMP[data[1] & 1].unpack_from(data, 4)
    return sec * NS_PER_S + nanosec


def tick_stats_time_ns(data: bytes) -> int:
    """
    Return the log time [ns] of a serialized ``/sim_robot/tick_stats`` batch.

    The log time is the simulation time of its last tick (the last value of segment ``t``).
    Raise ValueError if it has no such value.
    """
    try:
        msg = deserialize_message(data, Float64MultiArray)   # ~1 per 100 ticks: cheap
    except RuntimeError as exc:
        raise ValueError(str(exc)) from None
    labels = cv.float64_array_labels(msg)
    values = cv.float64_array_data(msg)
    offset = 0
    for label, size in labels:
        if label == 't' and size > 0 and offset + size <= len(values):
            return seconds_to_ns(float(values[offset + size - 1]))
        offset += size
    raise ValueError(f'no values in segment t (labels {labels}, {len(values)} values)')


class RecorderNode(PackageNode):
    """Records raw messages to a rosbag2/MCAP run directory."""

    def __init__(self, **kwargs):
        super().__init__('recorder', **kwargs)
        output = self.declare_own('output')
        topics = self.declare_own('topics', DEFAULT_TOPICS)
        self.lockstep = self.declare_own('lockstep')
        self.stop_after = self.declare_own('stop_after')
        self.grace = self.declare_own('grace')
        read_period = self.declare_own('read_period')
        self.batch_period = read_period if self.lockstep else None
        self.wait_for = self.declare_own('wait_for')
        self.discovery_timeout = self.declare_own('discovery_timeout')
        self.volatile = set(self.declare_own('volatile_topics'))
        unknown = [t for t in topics if t not in T.TYPES]
        if unknown:
            raise NodeError(f'parameter topics: no known type for {unknown} '
                            f'(known: {sorted(T.TYPES)})')
        if T.JOINT_STATES not in topics:
            raise NodeError(f'parameter topics must include {T.JOINT_STATES}')
        if set(self.wait_for) - set(topics):
            raise NodeError(f'parameter wait_for names topics not recorded: '
                            f'{sorted(set(self.wait_for) - set(topics))}')
        self._types = {t: T.TYPES[t] for t in topics}
        self._setup_transforms()                 # a busy live port: before the run file
        metadata = self._run_metadata()
        self._write_error = None                 # the RunWriteError that ended the recording
        try:
            self._writer = RunWriter(output, metadata=metadata)
        except (ValueError, RunWriteError) as exc:
            raise NodeError(str(exc)) from None
        self._error = None                       # /x_error, from the raw x and x_des
        if (self.transforms or self.live is not None) and {T.EE_POSITION, T.X_DES} <= set(topics):
            self._error = TrackingError(self._writer if self.transforms else None, self.tf_rate,
                                        read=lambda raw: self._read_point(raw)[1])
        self._end_ns = seconds_to_ns(self.stop_after) if self.stop_after > 0 else None
        self._msg_classes = {t: message_class(ty) for t, ty in self._types.items()}
        self._subs = {}
        self._js_stamps: list[int] = []
        self.lost_ticks = 0                      # joint states missing between the stamps
        self._count = dict.fromkeys(topics, 0)
        self._last_stamp = dict.fromkeys(topics, -1)
        self._queued = {t: [] for t in topics
                        if self._types[t] not in STAMPED and t not in OPTIONAL}
        self._wall = [None, None]                # receipt of the first and last joint state
        self._grace_timer = None
        for topic in topics:
            if topic != T.JOINT_STATES:
                self._subscribe(topic)
        self._t0 = time.monotonic()
        self._gate = self.create_wall_timer(POLL_PERIOD, self._poll_publishers)
        self.get_logger().info(f'recording {topics} to {output}')

    def _setup_transforms(self) -> None:
        """Declare the transform and live parameters; read /robot_description if they need it."""
        self.transforms = self.declare_own('transforms')
        self.tf_rate = self.declare_own('tf_rate')
        live = self.declare_own('live')
        host, port = self.declare_own('live_host'), self.declare_own('live_port')
        live_rate = self.declare_own('live_rate')
        compat_port = self.declare_own('live_compat_port')
        self._description = None                 # the robot's URDF, once received
        self._others_ready = None                # when every topic had a publisher (monotonic)
        self._tf = None                          # RunTransforms, from the first joint state
        self._tf_failed = False
        self._x_des_pending = deque()            # (stamp, x_des CDR) awaiting its joint state
        self._read_js = None                     # JointStateReader, with the transforms
        self._read_point = XyzStampedReader()
        self.live = None
        if live:
            from .live import LiveError, LiveView
            try:
                self.live = LiveView(self._types, host, port, live_rate,
                                     compat_port=compat_port if compat_port >= 0 else None)
            except LiveError as exc:
                raise NodeError(str(exc)) from None
            self.get_logger().info(self.live.describe())
        if self.transforms or live:
            self._description_sub = self.create_subscription(
                String, T.ROBOT_DESCRIPTION, self._on_description, LATCHED_QOS)

    def _on_description(self, msg) -> None:
        if self._description is None:
            self._description = msg.data

    def _subscribe(self, topic: str) -> None:
        self._subs[topic] = self.create_subscription(
            self._msg_classes[topic], topic, lambda data, t=topic: self._on_message(t, data),
            STATUS_SUB_QOS if topic == T.ROBOT_MODE else
            RECORDER_VOLATILE_QOS if topic in self.volatile else RECORDER_QOS, raw=True)

    def _poll_publishers(self) -> None:
        missing = [t for t, s in self._subs.items()
                   if s.get_publisher_count() < 1 and t not in OPTIONAL]
        missing += [t for t in self.wait_for if self._count[t] == 0 and t not in missing]
        if self._description is None and (self.transforms or self.live) and not missing:
            # a robot without /robot_description (a driver) delays the start by this much
            now = time.monotonic()
            self._others_ready = self._others_ready or now
            if (self._description_sub.get_publisher_count() > 0
                    or now - self._others_ready < DESCRIPTION_WAIT):
                missing.append(T.ROBOT_DESCRIPTION)
        timed_out = time.monotonic() - self._t0 > self.discovery_timeout
        if missing and not timed_out:
            return
        if missing:
            self.get_logger().warn(f'no publisher on {missing} after {self.discovery_timeout:g} '
                                   's: recording starts without them (they are recorded if '
                                   'they appear later)')
        self.destroy_timer(self._gate)
        self._gate = None
        self._subscribe(T.JOINT_STATES)

    # --------------------------------------------------------------------------- messages
    def _on_message(self, topic: str, data: bytes) -> None:
        if self._write_error is not None:
            return                          # the run file failed: nothing more is recorded
        try:
            self._record(topic, data)
        except RunWriteError as exc:
            self._write_failed(exc)

    def _write_failed(self, exc: RunWriteError) -> None:
        """Log the failed write (one fatal line) and stop the node with exit status 1."""
        self._write_error = exc
        self.get_logger().fatal(str(exc))
        if self._grace_timer is not None:
            self.destroy_timer(self._grace_timer)
            self._grace_timer = None
        self.finish(1)

    def _record(self, topic: str, data: bytes) -> None:
        self._count[topic] += 1
        msgtype = self._types[topic]
        if msgtype in STAMPED:
            ns = cdr_stamp_ns(data)
            if self._end_ns is not None and ns > self._end_ns + STAMP_TOLERANCE_NS:
                return              # past the end (the lockstep reference runs one tick ahead)
            self._last_stamp[topic] = ns
            self._put(topic, ns, data)
            if topic == T.JOINT_STATES:
                self._check_gap(ns)
                self._js_stamps.append(ns)
                now = time.perf_counter()
                self._wall = [self._wall[0] or now, now]
                self._joint_transforms(ns, data)
                self._flush_queues()
            elif topic == T.X_DES and (self.transforms or self.live):
                self._x_des_pending.append((ns, data))
                self._x_des_transforms()
                if self._error is not None:
                    self._send_errors(self._error.x_des(ns, data))
            elif topic == T.EE_POSITION and self._error is not None:
                self._send_errors(self._error.x(ns, data))
        elif topic == T.TICK_STATS:
            try:
                ns = tick_stats_time_ns(data)
            except ValueError as exc:
                self.get_logger().warn(f'{topic}: malformed batch ({exc}): not recorded')
                return
            self._last_stamp[topic] = ns
            self._put(topic, ns, data)
        elif topic == T.ROBOT_MODE:
            ns = self._js_stamps[-1] if self._js_stamps else 0
            self._last_stamp[topic] = ns
            self._put(topic, ns, data)
        else:
            self._queued[topic].append(data)
            self._flush_queues()
        if self._end_ns is not None:
            self._check_done()

    def _put(self, topic: str, ns: int, data: bytes) -> None:
        """Write a recorded message, and serve it live."""
        self._writer.write(topic, self._types[topic], ns, data)
        if self.live is not None:
            self.live.send(topic, ns, data)

    def _joint_transforms(self, ns: int, data: bytes) -> None:
        """Write /robot_description and /tf_static once, then the joints' /tf at its rate."""
        tf = self._tf
        if tf is None:
            if self._tf_failed or self._description is None:
                return
            names = deserialize_message(data, JointState).name
            try:
                tf = self._tf = RunTransforms(
                    self._description, names, self._writer if self.transforms else None,
                    self.tf_rate)
            except ValueError as exc:
                self._tf_failed = True
                self.get_logger().error(f'no transforms: {exc}')
                return
            self._read_js = JointStateReader(names)
            for topic, _, cdr in tf.start(ns):
                if self.live is not None:
                    self.live.send(topic, ns, cdr)
        if tf.joint_state_due(ns):
            try:
                _, q, _ = self._read_js(data)
            except ValueError as exc:                # other joints mid-run: no transforms
                self.get_logger().error(f'/tf: {exc}', throttle_duration_sec=5.0)
                return
            cdr = tf.joint_state(ns, q)
            if self.live is not None:
                self.live.send(TF, ns, cdr)
        self._x_des_transforms()

    def _x_des_transforms(self, last: bool = False) -> None:
        """
        Write the x_des /tf of each x_des whose joint state is in (``last``: of every one).

        So an x_des transform always follows the joint transforms of its stamp in the file.
        """
        tf, pending = self._tf, self._x_des_pending
        if tf is None:
            if self._tf_failed or last:
                pending.clear()
            return
        newest = self._js_stamps[-1] if self._js_stamps else -1
        while pending and (last or pending[0][0] <= newest):
            ns, data = pending.popleft()
            if tf.x_des_due(ns):
                cdr = tf.x_des(ns, self._read_point(data)[1])
                if self.live is not None:
                    self.live.send(TF, ns, cdr)

    def _send_errors(self, errors) -> None:
        """Serve the /x_error messages just written (or only derived, without transforms)."""
        if self.live is not None:
            for ns, cdr in errors:
                self.live.send(T.X_ERROR, ns, cdr)

    def _check_gap(self, ns: int) -> None:
        """
        Count and log the joint states lost on the way (a starved recorder).

        Ticks are k T: a jump of the joint-state stamp by more than one period (the first
        spacing) means joint states were lost on the way.
        """
        stamps = self._js_stamps
        if len(stamps) < 2:
            return
        period = stamps[1] - stamps[0]
        lost = int(round((ns - stamps[-1]) / period)) - 1 if period > 0 else 0
        if lost > 0:
            self.lost_ticks += lost
            self.get_logger().error(
                f'{self.lost_ticks} joint state(s) lost so far (t={ns * 1e-9:.3f} s): the '
                'recorder cannot keep up; the run file has gaps',
                throttle_duration_sec=1.0)

    def _flush_queues(self) -> None:
        stamps = self._js_stamps
        for topic, queue in self._queued.items():
            while queue:
                i = self._count[topic] - len(queue)      # index of the oldest queued message
                if self.lockstep:
                    if i >= len(stamps):
                        break
                    ns = stamps[i]
                elif stamps:
                    ns = stamps[-1]
                else:
                    break
                self._put(topic, ns, queue.pop(0))
                self._last_stamp[topic] = ns

    def _check_done(self) -> None:
        end = self._end_ns - STAMP_TOLERANCE_NS
        if self._last_stamp[T.JOINT_STATES] < end:
            return
        pending = [t for t, s in self._subs.items() if s.get_publisher_count() > 0
                   and self._last_stamp[t] < end and t != T.ROBOT_MODE]
        if not pending:
            self.finish(0)
        elif self._grace_timer is None:
            self._grace_timer = self.create_wall_timer(self.grace, self._on_grace)

    def _on_grace(self) -> None:
        late = [t for t in self._subs if t != T.ROBOT_MODE
                and self._last_stamp[t] < self._end_ns - STAMP_TOLERANCE_NS]
        self.get_logger().warn(f'{late} did not reach t={self.stop_after} s within '
                               f'{self.grace} s: closing the run anyway')
        self.finish(0)

    def _run_metadata(self) -> dict:
        """
        Return the run's configuration as offline run files hold it.

        It comes from the node's parameters ``scenario`` and ``overrides``; none is recorded
        when ``scenario`` is empty.
        """
        name = self.declare_own('scenario')
        overrides = self.declare_own('overrides')
        if not name:
            return {}
        try:
            return {T.RUN_METADATA: run_metadata(load_scenario(name, list(overrides)), None)}
        except (ValueError, FileNotFoundError) as exc:
            raise NodeError(f'cannot load scenario {name!r}: {exc}') from None

    # ------------------------------------------------------------------------------ close
    def on_exit(self) -> None:
        """
        Take what DDS already delivered, then close the file.

        Called once stopped (signal or done); a write that fails here too gives exit status 1.
        """
        if self._write_error is None:
            for topic, sub in list(self._subs.items()):
                while True:
                    info = sub.handle.take_message(sub.msg_type, sub.raw)
                    if info is None:
                        break
                    self._on_message(topic, info[0])
        self._close_run()

    def _close_run(self) -> None:
        """Close the run file (flush what is queued at the latest stamp); only once."""
        writer = getattr(self, '_writer', None)
        if writer is None or writer.closed:
            return
        try:
            if self._write_error is None:
                self._write_last(writer)
            writer.close()
        except RunWriteError as exc:
            self._write_failed(exc)
            writer.close()                   # after a failed write: only marks it closed

    def _write_last(self, writer: RunWriter) -> None:
        stamps = self._js_stamps
        for topic, queue in self._queued.items():
            for data in queue:
                writer.write(topic, self._types[topic], stamps[-1] if stamps else 0, data)
            queue.clear()
        self._x_des_transforms(last=True)
        if self._error is not None:
            self._send_errors(self._error.finish())
        w0, w1 = self._wall
        sim = ((stamps[-1] - stamps[0]) * 1e-9) if len(stamps) > 1 else 0.0
        wall = (w1 - w0) if w0 is not None else 0.0
        writer.add_metadata(RECORDER_METADATA, {
            'topics': json.dumps(self._types), 'counts': json.dumps(self._count),
            'lockstep': str(self.lockstep), 'ticks': str(len(stamps)),
            'lost_ticks': str(self.lost_ticks),
            'sim_time': repr(sim), 'wall_time': repr(wall),
            'real_time_factor': repr(sim / wall) if wall > 0 else 'nan'})

    def destroy_node(self):
        """Close the run file (if :meth:`on_exit` did not) and the live view, then the node."""
        self._close_run()
        if getattr(self, 'live', None) is not None:
            self.live.close()
        return super().destroy_node()


def main(args=None) -> int:
    """Console script ``recorder``."""
    return run(RecorderNode, args)


if __name__ == '__main__':
    sys.exit(main())
