"""
The recorder's live view: the run served to Foxglove / Lichtblick over foxglove-sdk's WebSocket.

:class:`LiveView` forwards the CDR bytes the recorder writes (no re-encoding) on channels with
the rosbag2 ``ros2msg`` schemas, with the recorder's ``/x_error``
(:class:`robot_vib_ctrl.recording.TrackingError`) among them.  The loop's topics
(:data:`DECIMATED`) go out at ``rate`` Hz of simulation time at most; the rest (robot mode, tick
statistics, transforms) as they come.  The server does not latch: the newest
``/robot_description``, ``/tf_static`` and robot mode (:data:`LATCHED`) are sent again whenever
a client subscribes to them.  It advertises the ``time``
capability and broadcasts the simulation time, so the viewer's clock is the run's.

Without a client nothing is sent, and a log costs about a microsecond (bench/bench_live.py).

Viewers that offer only the older subprotocol ``foxglove.websocket.v1`` (Foxglove Studio 1.48,
checked; Lichtblick up to 1.21), which the SDK's server refuses, connect through
:class:`CompatBridge` (``compat_port``): it relays each of their connections, frame for frame,
to the live server.
"""

import asyncio
import concurrent.futures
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
#: the newest is sent again to each new subscriber (the server keeps nothing)
LATCHED = frozenset({T.ROBOT_DESCRIPTION, TF_STATIC, T.ROBOT_MODE})
#: the subprotocol of foxglove-sdk 0.30.3's server, the only one it accepts
SDK_PROTOCOL = 'foxglove.sdk.v1'
#: the older name of the same protocol, all that Foxglove Studio 1.48 and Lichtblick <= 1.21 offer
COMPAT_PROTOCOL = 'foxglove.websocket.v1'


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
    compat_port : int or None
        Also serve viewers of ``foxglove.websocket.v1`` on this port (0: any free one;
        None: not), through a :class:`CompatBridge` on ``host``.

    Raises
    ------
    LiveError
        The server cannot start (the port is busy, the host is not an address of this
        machine).

    """

    def __init__(self, types, host='127.0.0.1', port=8765, rate=100.0, name='robot_vib_ctrl',
                 compat_port=None):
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
        self.compat = None
        if compat_port is not None:
            try:
                self.compat = CompatBridge(self.url, host, compat_port)
            except LiveError:
                self.server.stop()
                raise

    def describe(self) -> str:
        """Return where viewers connect, in one line (what the recorder logs)."""
        text = (f'live view: {self.url} (Foxglove: open connection > Foxglove WebSocket; '
                f'{self.app_url()})')
        if self.compat is not None:
            text += (f'; viewers of {COMPAT_PROTOCOL} (Foxglove Studio 1.48, Lichtblick <= '
                     f'1.21): {self.compat.url}')
        return text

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

        A joint state moves the viewer's clock; a :data:`LATCHED` topic's newest message is kept
        for the clients that subscribe later.
        """
        if self.closed:
            return
        if topic in LATCHED:
            with self._lock:
                self._latched[topic] = data
        elif topic in DECIMATED:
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

    def _resend(self, topic: str) -> None:
        with self._lock:
            data = self._latched.get(topic)
        if data is not None and not self.closed:
            self._channels[topic].log(data, log_time=self._now)

    def close(self) -> None:
        """Stop the server (and the bridge); idempotent."""
        if not self.closed:
            self.closed = True
            if self.compat is not None:
                self.compat.close()
            self.server.stop()


class CompatBridge:
    """
    A WebSocket server for viewers that offer only ``foxglove.websocket.v1``.

    Each connection is relayed, frame for frame and both ways, to the live server at
    ``upstream`` under ``foxglove.sdk.v1``: the two are the same protocol under two names
    (Lichtblick's PR #819, which adds the new name, says so).  It runs an asyncio loop on its
    own daemon thread of the recorder.  A slow viewer slows only its own relay; the live server
    then drops that connection's oldest messages, as it does for a direct client.

    Parameters
    ----------
    upstream : str
        The live server's URL.
    host : str
        Address to bind.
    port : int
        TCP port; 0: any free one (:attr:`port` tells which).

    Raises
    ------
    LiveError
        The port is busy or the host is not an address of this machine.

    """

    def __init__(self, upstream: str, host: str, port: int):
        try:
            from websockets.asyncio.client import connect
            from websockets.asyncio.server import serve
        except ImportError:
            raise LiveError('live view: websockets is not installed (pip install websockets, '
                            'as requirements.txt)') from None
        self.upstream, self.host = upstream, host
        self._connect, self._serve = connect, serve
        self._loop = asyncio.new_event_loop()
        self._stop = None
        started = concurrent.futures.Future()
        self._thread = threading.Thread(target=self._run, args=(port, started), daemon=True,
                                        name='live-compat')
        self._thread.start()
        try:
            self.port = started.result(timeout=10.0)
        except (OSError, concurrent.futures.TimeoutError) as exc:
            raise LiveError(f'live view: cannot serve {COMPAT_PROTOCOL} viewers on {host}:'
                            f'{port} ({exc}): choose another port with live_compat_port '
                            '(--live-compat-port), 0 for any free one') from None

    @property
    def url(self) -> str:
        """The WebSocket URL an older viewer opens."""
        return f'ws://{self.host}:{self.port}'

    def _run(self, port, started):
        asyncio.set_event_loop(self._loop)
        self._loop.run_until_complete(self._main(port, started))
        self._loop.close()

    async def _main(self, port, started):
        self._stop = asyncio.Event()
        try:
            server = await self._serve(self._relay, self.host, int(port),
                                       subprotocols=[COMPAT_PROTOCOL], max_size=None,
                                       compression=None)
        except OSError as exc:
            started.set_exception(exc)
            return
        started.set_result(server.sockets[0].getsockname()[1])
        await self._stop.wait()
        server.close()
        await server.wait_closed()

    async def _relay(self, viewer):
        from websockets.exceptions import WebSocketException
        try:
            async with self._connect(self.upstream, subprotocols=[SDK_PROTOCOL], proxy=None,
                                     max_size=None, compression=None, open_timeout=10) as up:
                pumps = [asyncio.ensure_future(_pump(viewer, up)),
                         asyncio.ensure_future(_pump(up, viewer))]
                _, pending = await asyncio.wait(pumps, return_when=asyncio.FIRST_COMPLETED)
                for task in pending:
                    task.cancel()
        except (OSError, asyncio.TimeoutError, WebSocketException):
            pass                                   # either side went away: the relay ends

    def close(self) -> None:
        """Stop serving and end every relay; idempotent."""
        if self._stop is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._stop.set)
            self._thread.join(5.0)


async def _pump(source, sink):
    """Send every frame of ``source`` on to ``sink`` until one of them closes."""
    from websockets.exceptions import ConnectionClosed
    try:
        async for frame in source:
            await sink.send(frame)
    except ConnectionClosed:
        pass
