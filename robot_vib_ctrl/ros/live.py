"""
The recorder's live view: the run served to Foxglove / Lichtblick over foxglove-sdk's WebSocket.

:class:`LiveView` forwards the CDR bytes the recorder writes (no re-encoding) on channels with
the rosbag2 ``ros2msg`` schemas, with the recorder's ``/x_error``
(:class:`robot_vib_ctrl.recording.TrackingError`) among them.  The loop's topics
(:data:`DECIMATED`) go out at ``rate`` Hz of simulation time at most; the rest (robot mode, tick
statistics, transforms) as they come.  The server does not latch: ``/robot_description`` and
``/tf_static`` are sent again whenever a client subscribes to them.  It advertises the ``time``
capability and broadcasts the simulation time, so the viewer's clock is the run's.

Without a client nothing is sent, and a log costs about a microsecond (bench/bench_live.py).
"""

import threading

from .. import topics as T
from ..recording import (
    Decimator,
    message_definition,
    TF,
    TF_MESSAGE,
    TF_STATIC,
    TrackingError,
)

#: the loop's topics, sent at the live rate at most
DECIMATED = {T.JOINT_STATES, T.EE_POSITION, T.X_DES, T.XD_DES, T.COMMANDS, T.ADAPTIVE_STATE,
             T.GT_EE_POSITION, T.GT_BASE_ACCELERATION, T.X_ERROR}
#: sent again to each new subscriber (the server keeps nothing)
LATCHED = (T.ROBOT_DESCRIPTION, TF_STATIC)
class LiveError(RuntimeError):
    """The live view cannot start (a busy port, a bad host): one line."""


class LiveView:
    """
    A foxglove-sdk WebSocket server for the recorder's messages.

    Parameters
    ----------
    types : dict[str, str]
        Recorded topic -> message type; each gets a channel, beside /tf, /tf_static,
        /robot_description and /x_error.
    host : str
        Address to bind (the default 127.0.0.1: this machine only).
    port : int
        TCP port; 0: any free one (:attr:`port` tells which).
    rate : float
        At most this many messages per second of simulation time on each loop topic [Hz];
        0: every message.
    name : str
        Server name the viewer shows.

    Raises
    ------
    LiveError
        The server cannot start (the port is busy, the host is not an address of this
        machine).

    """

    def __init__(self, types, host='127.0.0.1', port=8765, rate=100.0, name='robot_vib_ctrl'):
        try:
            import foxglove
            from foxglove.websocket import Capability, ServerListener
        except ImportError:
            raise LiveError('live view: foxglove-sdk is not installed (pip install '
                            'foxglove-sdk==0.30.3, as requirements.txt)') from None

        view = self

        class Listener(ServerListener):
            """Re-sends the latched messages to a new subscriber."""

            def on_subscribe(self, client, channel):
                view._resend(channel.topic)

        self._lock = threading.Lock()
        self._latched = {}                     # topic -> CDR of the last latched message
        self._now = 0                          # newest simulation time seen [ns]
        self._rate = rate
        self._due = {}
        self._time_due = Decimator(rate)
        self._context = foxglove.Context()
        channels = dict(types)
        channels.update({TF: TF_MESSAGE, TF_STATIC: TF_MESSAGE,
                         T.ROBOT_DESCRIPTION: 'std_msgs/msg/String',
                         T.X_ERROR: TrackingError.msgtype})
        self._channels = {
            topic: foxglove.Channel(
                topic, message_encoding='cdr', context=self._context,
                schema=foxglove.Schema(name=msgtype, encoding='ros2msg',
                                       data=message_definition(msgtype).encode()))
            for topic, msgtype in channels.items()}
        try:
            self.server = foxglove.start_server(
                name=name, host=host, port=int(port), capabilities=[Capability.Time],
                server_listener=Listener(), context=self._context)
        except (RuntimeError, OSError, ValueError) as exc:
            raise LiveError(f'live view: cannot serve on {host}:{port} ({exc}); the port is '
                            'busy or the address is not this machine: choose another with '
                            'live_port (--live-port), 0 for any free one') from None
        self.host, self.port = host, self.server.port
        self.closed = False

    @property
    def url(self) -> str:
        """The WebSocket URL a viewer opens."""
        return f'ws://{self.host}:{self.port}'

    def app_url(self) -> str:
        """Return the Foxglove app URL that opens this server."""
        return self.server.app_url() or ''

    def send(self, topic: str, ns: int, data: bytes) -> None:
        """
        Send one message recorded at ``ns`` [ns of simulation time] (the loop's at the rate).

        A joint state moves the viewer's clock.
        """
        if self.closed:
            return
        if topic in DECIMATED:
            due = self._due.get(topic)
            if due is None:
                due = self._due[topic] = Decimator(self._rate)
            if not due.due(ns):
                return
        if ns > self._now:
            self._now = ns
        channel = self._channels.get(topic)
        if channel is not None:
            channel.log(data, log_time=ns)
        if topic == T.JOINT_STATES and self._time_due.due(ns):
            self.server.broadcast_time(ns)

    def latch(self, topic: str, ns: int, data: bytes) -> None:
        """Send a latched message (/robot_description, /tf_static) and keep it for new clients."""
        with self._lock:
            self._latched[topic] = data
        self.send(topic, ns, data)

    def _resend(self, topic: str) -> None:
        with self._lock:
            data = self._latched.get(topic)
        if data is not None and not self.closed:
            self._channels[topic].log(data, log_time=self._now)

    def close(self) -> None:
        """Stop the server; idempotent."""
        if not self.closed:
            self.closed = True
            self.server.stop()
