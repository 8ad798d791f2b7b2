"""
A lean single-threaded executor for one node whose callbacks are plain functions.

Why: rclpy's ``SingleThreadedExecutor`` (Jazzy) rebuilds its wait set on every wake-up, wraps
each callback in a ``Task`` coroutine and triggers its own guard condition twice per
callback, which wakes the next wait at once for an empty round: a large share of each
node's CPU per tick at 1 kHz (measured by bench/bench_ros.py ``--executor rclpy``; the figures
are in docs/interfaces.md, Speed).

This executor keeps one ``rcl`` wait set per set of entities (rebuilt only when the node
creates or destroys one), waits on it, and calls the ready callbacks directly, in the order
subscriptions (one message each; inputs before a timer-driven tick that became ready in the
same wake-up, so a command that arrived in time counts as fresh), timers, services, clients,
guard conditions, waitables (QoS event handlers, the time-source machinery).  Semantics it keeps:
one callback at a time, messages taken one per wake-up per subscription (so no subscription
starves another), timers checked with ``is_timer_ready`` and reset by ``call_timer``,
service responses sent by the executor, exceptions from a callback propagate out of
:meth:`spin`.  What it does not support: ``async`` callbacks and futures
(``spin_until_future_complete``), several nodes, callback groups (everything is mutually
exclusive, as in a single-threaded executor).  The nodes of this package need none of these.

Per wake-up it does as little Python as it can (docs/realtime.md): the entity lists are
collected again only after the node said they changed (rclpy calls ``executor.wake()`` on every
create/destroy, so the executor registers itself as the node's executor); the QoS event
handlers (one or two per publisher and subscription, a dozen or more per node, which only log
incompatible-QoS warnings) join the wait set at most every :data:`EVENT_POLL_PERIOD` s instead of
on every wake-up, so such a warning comes up to that much later.

With ``batch_period`` (a passive node such as the recorder) it waits at least that long between
two wake-ups and then takes *every* message that arrived: one wake-up for many messages.  A
wake-up costs far more CPU than a message (bench/bench_dds.py), and a passive observer does not
need low latency; the messages wait in the DDS reader history meanwhile.
"""

from itertools import chain
import threading
import time

from rclpy.event_handler import EventHandler
from rclpy.guard_condition import GuardCondition
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription

#: QoS event handlers are waited on at most this often [s] (and the wait never blocks longer)
EVENT_POLL_PERIOD = 0.1


def _run_coroutine(result) -> None:
    """Drive a coroutine (a waitable's ``execute``) that never really awaits."""
    if result is None or not hasattr(result, 'send'):
        return
    try:
        while True:
            result.send(None)
    except StopIteration:
        pass


class LeanExecutor:
    """``add_node``/``spin``/``spin_once``/``shutdown`` for one node (see module docstring)."""

    def __init__(self, context=None, batch_period: float | None = None):
        self.batch_period = batch_period or None
        self._node = None
        self._context = context
        self._stop = threading.Event()
        self._wake = None
        self._key = None
        self._ws = None
        self._entities: dict = {}
        self._dirty = True                      # the node's entities changed: collect again
        self._events_due = 0.0                  # monotonic time the QoS events are due

    def add_node(self, node) -> bool:
        if self._node is node:
            return True
        if self._node is not None:
            raise ValueError('LeanExecutor runs exactly one node')
        self._node = node
        self._context = node.context
        self._wake = GuardCondition(None, None, context=self._context)
        self._dirty = True
        node.executor = self                    # so the node calls wake() when it changes
        return True

    def remove_node(self, node) -> None:
        """Forget ``node`` (rclpy calls it when the node moves to another executor)."""
        if node is self._node:
            self._node = None
            self._dirty = True

    def wake(self) -> None:
        """Collect the node's entities again before the next wait (rclpy calls it on changes)."""
        self._dirty = True
        if self._wake is not None:
            try:
                self._wake.trigger()
            except Exception:  # noqa: BLE001 - already destroyed: spin is over anyway
                pass

    def shutdown(self, timeout_sec: float | None = None) -> bool:  # noqa: ARG002 - API
        """Stop :meth:`spin` (callable from any thread)."""
        self._stop.set()
        if self._wake is not None:
            try:
                self._wake.trigger()
            except Exception:  # noqa: BLE001 - already destroyed: spin is over anyway
                pass
        return True

    # ------------------------------------------------------------------------- wait set
    def _collect(self):
        if not self._dirty:
            return self._lists
        self._dirty = False
        n = self._node
        subs, timers = list(n.subscriptions), list(n.timers)
        services, clients = list(n.services), list(n.clients)
        guards, waitables = list(n.guards), list(n.waitables)
        key = tuple(map(id, chain(subs, timers, services, clients, guards, waitables)))
        if key != self._key:
            n_events = sum(w.get_num_entities().num_events for w in waitables)
            counts = [len(subs), len(guards) + 1, len(timers), len(clients), len(services),
                      n_events]
            for w in waitables:
                c = w.get_num_entities()
                counts[0] += c.num_subscriptions
                counts[1] += c.num_guard_conditions
                counts[2] += c.num_timers
                counts[3] += c.num_clients
                counts[4] += c.num_services
            self._ws = _rclpy.WaitSet(*counts, self._context.handle)
            self._key = key
            self._entities = {
                'subscription': {s.handle.pointer: s for s in subs},
                'timer': {t.handle.pointer: t for t in timers},
                'service': {s.handle.pointer: s for s in services},
                'client': {c.handle.pointer: c for c in clients},
                'guard_condition': {g.handle.pointer: g for g in guards},
            }
            events = [w for w in waitables if isinstance(w, EventHandler)]
            others = [w for w in waitables if not isinstance(w, EventHandler)]
            self._lists = (subs, timers, services, clients, guards, others, events)
        return self._lists

    def _ready(self, ws, kind: str):
        """Yield the entities of ``kind`` that ``ws`` reports ready (and the node still has)."""
        table = self._entities[kind]
        for pointer in ws.get_ready_entities(kind):
            entity = table.get(pointer)
            if entity is not None:
                yield entity

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait (``None``: forever) and run every callback that is ready."""
        subs, timers, services, clients, guards, waitables, events = self._collect()
        ws = self._ws
        ws.clear_entities()
        for s in subs:
            ws.add_subscription(s.handle)
        for t in timers:
            ws.add_timer(t.handle)
        for s in services:
            ws.add_service(s.handle)
        for c in clients:
            ws.add_client(c.handle)
        for g in guards:
            ws.add_guard_condition(g.handle)
        ws.add_guard_condition(self._wake.handle)
        for w in waitables:
            w.add_to_wait_set(ws)
        if events:
            now = time.monotonic()
            if now >= self._events_due:
                self._events_due = now + EVENT_POLL_PERIOD
                waitables = waitables + events
                for w in events:
                    w.add_to_wait_set(ws)
            # wake up in time to look at the events again, even if nothing else happens
            timeout_sec = (EVENT_POLL_PERIOD if timeout_sec is None
                           else min(timeout_sec, EVENT_POLL_PERIOD))
        ws.wait(-1 if timeout_sec is None else int(timeout_sec * 1e9))
        if self._stop.is_set():
            return
        ready_waitables = [w for w in waitables if w.is_ready(ws)]
        for s in self._ready(ws, 'subscription'):
            while True:
                info = s.handle.take_message(s.msg_type, s.raw)
                if info is None:
                    break
                if s._callback_type is Subscription.CallbackType.MessageOnly:
                    s.callback(info[0])
                else:
                    s.callback(*info)
                if self.batch_period is None:
                    break                       # one per wake-up: no subscription starves
        for t in self._ready(ws, 'timer'):
            if t.handle.is_timer_ready():
                t.handle.call_timer()
                t.callback()
        for srv in self._ready(ws, 'service'):
            request, header = srv.handle.service_take_request(srv.srv_type.Request)
            if header is not None:
                srv.send_response(srv.callback(request, srv.srv_type.Response()), header)
        for cli in self._ready(ws, 'client'):
            header, response = cli.handle.take_response(cli.srv_type.Response)
            if header is None:
                continue
            try:
                future = cli.get_pending_request(header.request_id.sequence_number)
            except KeyError:          # cancelled meanwhile
                continue
            future.set_result(response)
        for g in self._ready(ws, 'guard_condition'):
            if g.callback is not None:
                g.callback()
        for w in ready_waitables:
            _run_coroutine(w.execute(w.take_data()))

    def spin(self) -> None:
        """Run callbacks until :meth:`shutdown` or the context is shut down."""
        while not self._stop.is_set() and self._context.ok():
            self.spin_once(None)
            if self.batch_period is not None:
                self._stop.wait(self.batch_period)      # let the next batch arrive
