"""
What every node of the package shares: QoS profiles, scenario parameters, and ``main()``.

Signals: rclpy is initialised with ``SignalHandlerOptions.NO``; :func:`run` installs its own
SIGINT/SIGTERM handlers that only set a flag, seen by the main thread within
:data:`SPIN_TIMEOUT` s while the executor spins in a worker thread.  The node is then
destroyed and rclpy shut down normally: no ``ExternalShutdownException`` on a signal, exit
status 0.
"""

import difflib
import gc
import os
import signal
import sys
import threading
import time
from typing import Any, Callable

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.logging import LoggingSeverity
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from ..core import check_value, NODES
from .parameters import declare_node_parameter, given_overrides, NodeError

#: the main thread checks for SIGINT/SIGTERM this often [s] (the executor never times out)
SPIN_TIMEOUT = 0.2
#: allocations between two young-generation collections in a running node (default 700)
GC_THRESHOLD = 50_000
#: period of the discovery polls (start gates) [s]
POLL_PERIOD = 0.01
#: at most one warning per this many seconds about a kind of bad input (with counts) [s]
WARN_PERIOD = 1.0

#: history depth of every lockstep topic: in lockstep at most one tick is in flight, the
#: depth only lets passive observers (the recorder) fall up to this many ticks behind
DEPTH = 1000

#: publishers of the tick topics (/clock, /joint_states, /ee_position, /x_des, /xd_des):
#: transient-local so a reader matched after tick 0 was written still receives it (no
#: discovery race at start); compatible with volatile and best-effort readers too
STATE_PUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: lockstep readers of the tick topics (need transient-local publishers: this package's nodes)
LOCKSTEP_SUB_QOS = STATE_PUB_QOS
#: writers of the unstamped tick topics (commands, adaptive state, tick statistics): as the
#: tick topics, transient local, so the recorder's reader matched by the writer only after the
#: first ticks still gets them (a discovery race seen on a loaded machine); volatile readers,
#: such as a ros2_control command reader, match it too
COMMAND_PUB_QOS = STATE_PUB_QOS
#: the robot's command reader: reliable, volatile (what ros2_control controllers accept), so any
#: reliable writer matches it
COMMAND_SUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.VOLATILE)
#: readers of a latched status (the robot mode): transient local, so what was published before
#: they matched still arrives, and deep enough to keep every change
STATUS_SUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                            reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: a latched topic, both ends (/robot_description, the robot mode): reliable, transient local,
#: depth 1 (robot_state_publisher's QoS(1).transient_local()): a late subscriber gets the last
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: realtime readers: reliable volatile, compatible with any reliable publisher (real drivers)
REALTIME_SUB_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                              reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE)


class FastLogger:
    """
    A node's rclpy logger without the per-call cost of finding its caller.

    rclpy's ``RcutilsLogger.log`` looks up the calling frame with ``inspect.getframeinfo`` (it
    reads the source file) on every call, even a throttled one that logs nothing: 1-3 ms on
    this machine, longer than a 1 kHz period (docs/realtime.md).  This one takes the caller
    from ``sys._getframe`` and throttles per call site (``throttle_duration_sec``, the first
    call logs), then hands the line to the same rcutils function, so the output (console,
    /rosout, log files) is unchanged.  Other keyword filters (``once``, ``skip_first``...) go
    to rclpy's logger; every other attribute is the wrapped logger's.
    """

    def __init__(self, logger):
        self._logger = logger
        self._last: dict = {}                    # call site -> when it last logged

    def __getattr__(self, name):
        return getattr(self._logger, name)

    def log(self, message, severity, _depth: int = 1, **kwargs) -> bool:
        throttle = kwargs.pop('throttle_duration_sec', None)
        if kwargs:
            return self._logger.log(message, severity, **kwargs)
        if not self._logger.is_enabled_for(severity):
            return False
        frame = sys._getframe(_depth)            # noqa: SLF001 - the caller, cheaply
        if throttle:
            site, now = (frame.f_code, frame.f_lasti), time.monotonic()
            last = self._last.get(site)
            if last is not None and now - last < throttle:
                return False
            self._last[site] = now
        _rclpy.rclpy_logging_rcutils_log(LoggingSeverity(severity), self._logger.name,
                                         str(message), frame.f_code.co_name,
                                         frame.f_code.co_filename, frame.f_lineno)
        return True

    def debug(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.DEBUG, _depth=2, **kwargs)

    def info(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.INFO, _depth=2, **kwargs)

    def warning(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.WARN, _depth=2, **kwargs)

    warn = warning

    def error(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.ERROR, _depth=2, **kwargs)

    def fatal(self, message, **kwargs) -> bool:
        return self.log(message, LoggingSeverity.FATAL, _depth=2, **kwargs)


def refuse_unknown_overrides(node, extra=()) -> None:
    """
    Refuse ``-p``/``--params-file`` parameters the node does not have: rclpy ignores them.

    Raise NodeError naming the first parameter the node does not have (nor takes privately,
    ``extra``), with the nearest valid name.
    """
    known = set(node.get_parameters_by_prefix('')) | set(extra)
    for name in sorted(given_overrides(node)):
        if name not in known:
            near = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.6)
            hint = f' (did you mean {near[0]}?)' if near else ''
            raise NodeError(f'unknown parameter {name} of {node.get_name()}{hint}')


class PackageNode(Node):
    """
    Base of the package's nodes: scenario parameters, a mode, and a completion flag.

    ``done``/``exit_code`` let a node end its own process (the lockstep sim after ``duration``).
    """

    def __init__(self, name: str, **kwargs):
        super().__init__(name, **kwargs)
        #: the node's table of own parameters in the schema (its default name)
        self.schema_table = name
        self._wall_clock = Clock(clock_type=ClockType.STEADY_TIME)
        self.priority = 0                        # SCHED_FIFO priority in effect (0: none)
        self.done = False
        self.exit_code = 0
        #: parameter names the node takes from its overrides without declaring them
        self.private_parameters: set = set()
        self.finished = threading.Event()
        self._fast_logger = FastLogger(super().get_logger())

    def get_logger(self) -> FastLogger:
        """Return the node's logger (:class:`FastLogger`: cheap enough for a control loop)."""
        return self._fast_logger

    def apply_priority(self) -> None:
        """
        Declare ``realtime_priority`` and, if it is > 0, run every thread at SCHED_FIFO.

        Parameter ``realtime_priority`` > 0: every thread of the process (the executor thread
        started later inherits it, the DDS threads already exist) runs SCHED_FIFO at that
        priority, as ros2_control's controller manager does.  Needs CAP_SYS_NICE (root, or an
        rtprio limit); without it the node warns and runs with normal scheduling.
        """
        prio = self.declare_own('realtime_priority')
        if prio <= 0:
            return
        param = os.sched_param(prio)
        try:
            for tid in os.listdir('/proc/self/task'):
                os.sched_setscheduler(int(tid), os.SCHED_FIFO, param)
        except (PermissionError, OSError, AttributeError) as exc:
            self.get_logger().warn(f'realtime_priority {prio}: cannot use SCHED_FIFO ({exc}); '
                                   'running with normal scheduling')
            return
        self.priority = prio
        self.get_logger().info(f'all threads SCHED_FIFO, priority {prio}')

    def create_wall_timer(self, timer_period_sec, callback):
        """
        Create a timer on the steady wall clock (rclcpp's name).

        Start gates, watchdogs and realtime ticks must not stand still with simulation time
        (``use_sim_time``).
        """
        return self.create_timer(timer_period_sec, callback, clock=self._wall_clock)

    def on_exit(self) -> None:
        """
        Say the node's last words, such as a zero command or a stats file.

        Called by :func:`run` once the executor has stopped, before the node is destroyed
        (after a signal too).
        """

    def finish(self, code: int = 0) -> None:
        """Ask :func:`run` to stop spinning and exit with ``code`` (callable from callbacks)."""
        self.done, self.exit_code = True, code
        self.finished.set()

    def declare_scenario(self, hide_overrides: bool = False) -> dict:
        """
        Declare ``scenario`` (read-only) and ``overrides``, return the loaded scenario.

        With ``hide_overrides`` ``overrides`` is read from the ROS overrides without being
        declared, so overrides of hidden values (``sim_robot.seed=3``) never show in ``ros2
        param``.
        """
        from ..core import load_scenario
        scenario = self.declare_own('scenario')
        if hide_overrides:
            self.private_parameters.add('overrides')
            overrides = given_overrides(self).get('overrides') or []
            try:
                check_value('overrides', NODES[self.schema_table]['overrides'], overrides)
            except ValueError as exc:
                raise NodeError(str(exc)) from None
        else:
            overrides = self.declare_own('overrides')
        try:
            return load_scenario(scenario, list(overrides))
        except (ValueError, FileNotFoundError) as exc:
            raise NodeError(f'cannot load scenario {scenario!r}: {exc}') from None

    def declare_mode(self) -> str:
        """Declare the read-only ``mode`` parameter (lockstep or realtime), return it."""
        return self.declare_own('mode')

    def declare_own(self, key: str, value: Any = None) -> Any:
        """
        Declare the node's own parameter ``key`` from the schema, return its value.

        See :func:`~robot_vib_ctrl.ros.parameters.declare_node_parameter`; ``value`` stands in
        for a default the schema derives.
        """
        return declare_node_parameter(self, self.schema_table, key, value)


def make_executor(node: PackageNode):
    """
    Return the executor a node spins on.

    It is a :class:`~robot_vib_ctrl.ros.executor.LeanExecutor` (``bench/node.py`` swaps it,
    for comparisons).
    """
    from .executor import LeanExecutor
    return LeanExecutor(batch_period=getattr(node, 'batch_period', None))


def spin_executor(executor, node: PackageNode) -> None:
    """Spin until shut down, in the worker thread (``bench/node.py`` wraps it in a profiler)."""
    executor.spin()


def run(make_node: Callable[[], PackageNode], args: list[str] | None = None) -> int:
    """
    Run the Jazzy ``main()`` pattern with owned signal handling; return the exit status.

    ``make_node`` is called after ``rclpy.init``.  The executor spins (no timeout, so no
    per-wait timer) in a worker thread; the main thread only waits for a signal or for
    :meth:`PackageNode.finish`, then shuts the executor down.  A :class:`NodeError` (from
    construction or a callback) is logged as one line and gives status 1.
    """
    signalled = []

    def on_signal(signum, frame):  # noqa: ARG001 - signal handler signature
        signalled.append(signum)   # only a flag: safe whatever the main thread is doing

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - rcl reports bad arguments/params files so
        print(f'[FATAL] cannot initialise ROS: {str(exc).splitlines()[0]}', file=sys.stderr)
        for s, h in previous.items():
            signal.signal(s, h)
        return 2
    node = None
    code = 0
    try:
        node = make_node()
        if signalled:                 # stopped while starting up: nothing to do
            return 0
        node.apply_priority()
        refuse_unknown_overrides(node, node.private_parameters)
        # the loop allocates no reference cycles worth collecting: move everything built so
        # far out of the collector's sight and make full collections rare, so that a
        # generation-2 pass (milliseconds) does not land in a control period
        gc.collect()
        gc.freeze()
        gc.set_threshold(GC_THRESHOLD, 50, 1000)
        executor = make_executor(node)
        executor.add_node(node)
        failure: list[BaseException] = []

        def spin():
            try:
                spin_executor(executor, node)
            except BaseException as exc:  # noqa: BLE001 - handed to the main thread
                failure.append(exc)
            finally:
                node.finished.set()

        worker = threading.Thread(target=spin, name='executor', daemon=True)
        worker.start()
        while not signalled and not node.finished.wait(SPIN_TIMEOUT):
            pass
        executor.shutdown(timeout_sec=5.0)
        worker.join(timeout=5.0)
        try:
            node.on_exit()
        except Exception as exc:  # noqa: BLE001 - last words must not hide the exit status
            node.get_logger().error(f'while exiting: {exc}')
        if failure:
            raise failure[0]
        code = node.exit_code
    except (KeyboardInterrupt, ExternalShutdownException):
        code = 0
    except NodeError as exc:
        if node is not None:
            node.get_logger().fatal(str(exc))
        else:
            print(f'[FATAL] {exc}', file=sys.stderr)
        code = 1
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
        for s, h in previous.items():
            signal.signal(s, h)
    return code
