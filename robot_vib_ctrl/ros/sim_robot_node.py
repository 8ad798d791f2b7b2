"""
Node ``sim_robot``: the black-box arm on ROS 2.

The arm is :class:`robot_vib_ctrl.core.robot.robot_interface.RobotInterface`.

Publishes ``/clock``, ``/joint_states`` and ``/ee_position`` stamped with simulation time,
subscribes ``/forward_velocity_controller/commands`` (joint velocities in the order of the
``joints`` parameter).  Its configuration is the ``sim_robot`` section of a scenario file
(parameter ``scenario`` + ``overrides``): the hidden loop, vibration and seed are never ROS
parameters, topics or log lines.  The lockstep protocol is documented in docs/interfaces.md.

The robot itself, firmware included (command validation, limits, watchdog stop ramp, brakes
that hold the stop pose, reset, effort sensor), is the core's; this node adds transport and
timing only: which wall-clock instant is a tick (realtime) or which command answers which
state (lockstep), and how long the watchdog waits.  Faults go out on
``/sim_robot/robot_mode``; ``/sim_robot/reset`` clears them.

Run: ``ros2 run robot_vib_ctrl sim_robot --ros-args -p scenario:=ros`` or
``python -m robot_vib_ctrl.ros.sim_robot_node --ros-args -p scenario:=ros``.
"""

import json
from pathlib import Path
import queue
import sys
import threading
import time

from geometry_msgs.msg import PointStamped, Vector3Stamped
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

from .. import topics as T
from ..core import (
    ControlPeriodError,
    percentiles,
    Rejection,
    robot_description,
    RobotInterface,
    RobotMode,
    run_settings,
    TABLES,
)
from ..stamps import seconds_to_ns
from . import conversions as cv
from . import wire
from .parameters import private_overrides
from .runtime import (
    COMMAND_PUB_QOS,
    COMMAND_SUB_QOS,
    LATCHED_QOS,
    NodeError,
    PackageNode,
    POLL_PERIOD,
    run,
    STATE_PUB_QOS,
    WARN_PERIOD,
)

#: lockstep start: wait at most this long for DDS to match a reader the graph shows [s]
MATCH_WAIT = 2.0
#: the command watchdog when neither the node's parameter nor the scenario sets one [s]
DEFAULT_WATCHDOG = 0.05
#: at the end of a run, wait at most this long for subscribers to acknowledge the last ticks [s]
ACK_TIMEOUT = 10.0
ROBOT_MODE = T.ROBOT_MODE
RESET = T.RESET
#: the robot mode: latched (a late subscriber gets the current mode), reliable
MODE_QOS = LATCHED_QOS
#: realtime command reader: only the newest command matters, so a process that fell behind
#: drops old ones instead of working through a backlog (which would also hide a dead sender
#: from the watchdog)
REALTIME_COMMAND_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=20,
                                  reliability=ReliabilityPolicy.RELIABLE,
                                  durability=DurabilityPolicy.VOLATILE)
#: realtime: ticks per /sim_robot/tick_stats message (one publish per tick would cost a
#: noticeable share of a 2 ms period: docs/interfaces.md, Speed)
TICK_STATS_BATCH = 100


class SimRobotNode(PackageNode):
    """The simulated robot; every tick is ``measure -> publish``, every command advances it."""

    def __init__(self, **kwargs):
        super().__init__('sim_robot', **kwargs)
        scenario = self.declare_scenario(hide_overrides=True)
        # --params-file / -p values of the hidden section are applied, never declared
        scenario['sim_robot'] = private_overrides(self, scenario['sim_robot'])
        try:
            settings = run_settings(scenario.get('run', {}))
        except ValueError as exc:
            raise NodeError(f'invalid scenario: {exc}') from None
        if settings['mode'] != 'sampled':
            raise NodeError(f"run.mode {settings['mode']} cannot run over ROS: a robot over ROS "
                            'is sampled (a command per control period). Use a sampled scenario '
                            '(e.g. ros), or run.mode=sampled with a run.control_rate')
        self.mode = self.declare_mode()
        self.period = self.declare_own('control_period', 1.0 / settings['control_rate'])
        self.delay = self.declare_own('delay_periods', settings['delay_periods'])
        self.duration = self.declare_own('duration', settings['duration'])
        self.min_subscribers = self.declare_own('min_subscribers')
        timeout = (scenario['sim_robot'].get('timing') or {}).get('timeout')
        watchdog = self.declare_own('watchdog_timeout',
                                    DEFAULT_WATCHDOG if timeout is None else float(timeout))
        decel = self.declare_own('decel_limit')
        self.stats_file = self.declare_own('stats_file')
        self.clock_gate = self.declare_own('wait_for_clock_subscriber')
        self.ground_truth = self.declare_own('publish_ground_truth')
        try:
            self._robot = RobotInterface(
                scenario['sim_robot'], self.period,
                delay_periods=self.delay if self.mode == 'lockstep' else 0,
                watchdog_timeout=watchdog, decel_limit=decel)
        except ControlPeriodError:
            raise NodeError(f'parameter control_period ({self.period} s) is not a multiple of '
                            "the robot's internal integration step") from None
        except ValueError as exc:
            raise NodeError(f'invalid scenario: {exc}') from None
        if watchdog == 0:
            self.get_logger().warn('watchdog_timeout 0: the command watchdog is off')
        # warm-up: a throw-away copy advances once, so the compiled kernels are loaded before
        # tick 0 (the first period of the real robot is no slower than the others)
        RobotInterface(scenario['sim_robot'], self.period).step_period()
        self.joints = self._robot.joints
        n = self._robot.n
        self.declare_own('joints', list(self.joints))
        self.add_on_set_parameters_callback(self._on_set_parameters)

        self._pub_clock = self.create_publisher(Clock, '/clock', STATE_PUB_QOS)
        self._pub_js = self.create_publisher(JointState, T.JOINT_STATES, STATE_PUB_QOS)
        self._pub_ee = self.create_publisher(PointStamped, T.EE_POSITION, STATE_PUB_QOS)
        if self.ground_truth:
            self._pub_gt_x = self.create_publisher(PointStamped, T.GT_EE_POSITION,
                                                   STATE_PUB_QOS)
            self._pub_gt_xi = self.create_publisher(Vector3Stamped, T.GT_BASE_ACCELERATION,
                                                    STATE_PUB_QOS)
        self._pub_mode = self.create_publisher(String, ROBOT_MODE, MODE_QOS)
        self._pub_description = self.create_publisher(String, T.ROBOT_DESCRIPTION,
                                                      LATCHED_QOS)
        self._pub_description.publish(String(data=robot_description(self._robot.sim.robot.desc)))
        self._pub_tick_stats = (self.create_publisher(Float64MultiArray, T.TICK_STATS,
                                                      COMMAND_PUB_QOS)
                                if self.mode == 'realtime' else None)
        self._sub_cmd = self.create_subscription(
            Float64MultiArray, T.COMMANDS, self._on_command,
            COMMAND_SUB_QOS if self.mode == 'lockstep' else REALTIME_COMMAND_QOS, raw=True)
        self.create_service(Trigger, RESET, self._on_reset)
        # the tick's messages are serialised here and published as bytes, commands are read
        # from bytes: no rclpy message objects per tick (wire.py, docs/realtime.md)
        self._js_encoder = wire.JointStateEncoder(self.joints)
        self._ee_encoder = wire.PointStampedEncoder(T.BASE_FRAME)
        self._read_command = wire.Float64ArrayReader()
        self._last_tick = (int(round(self.duration / self.period)) if self.duration > 0
                           else None)
        self._awaiting = False                   # lockstep: state k out, command k not in
        self._integrated = False                 # the robot is one period past tick k
        self._ticks_per_s = max(1, int(round(1.0 / self.period)))
        self._tick_wall = None                   # lockstep: when state k was published
        self._ignored = 0
        self._t_start = None
        self._t_end = None                       # when the last tick was done (perf_counter)
        self._gate_log = 0.0                     # when the start gate last said what it waits for
        self._match_since = None                 # lockstep gate: the commander seen, not matched
        self._freerun = None                     # lockstep: wall-clock ticks after a stop
        self._mode_sent = None
        self._waits: list[float] = []            # lockstep: wait for the command [s]
        self._reported = False
        self._modes: queue.SimpleQueue = queue.SimpleQueue()
        self._mode_thread = threading.Thread(target=self._mode_writer, name='robot_mode',
                                             daemon=True)
        self._mode_thread.start()
        self._publish_mode()
        self._gate = self.create_wall_timer(POLL_PERIOD, self._poll_start)
        self.private_parameters |= set(TABLES['sim_robot'])
        lim = self._robot.limits
        self.get_logger().info(
            f'{self.mode} mode, {n} joints, control period {self.period * 1e3:g} ms, '
            f'delay {self.delay} period(s), '
            f'limits {np.array2string(np.asarray(lim.velocity), precision=3)} rad/s, '
            f'{np.array2string(np.asarray(lim.acceleration), precision=3)} rad/s^2 '
            f'({lim.policy}), watchdog {watchdog:g} s, '
            f'stop deceleration {decel:g} rad/s^2, then brakes; waiting for peers')

    def _on_set_parameters(self, params) -> SetParametersResult:
        for p in params:
            if p.name == 'watchdog_timeout':
                try:
                    line = self._robot.set_watchdog_timeout(float(p.value))
                except ValueError as exc:
                    self.get_logger().warn(f'parameter change refused: {exc}')
                    return SetParametersResult(successful=False, reason=str(exc))
                self.get_logger().info(f'parameter changed: {line}')
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------------- start gate
    def _missing_peers(self) -> list[str]:
        """Return what tick 0 still waits for (empty: go)."""
        missing = []
        if self.mode == 'lockstep' and self._sub_cmd.get_publisher_count() < 1:
            missing.append(f'a publisher on {T.COMMANDS} (lockstep advances one period per '
                           'command; mode:=realtime ticks on the wall clock at once)')
        elif self.mode == 'lockstep' and not self._commander_listens():
            missing.append(f'the /joint_states subscription of the node publishing on '
                           f'{T.COMMANDS} (it answers each state with a command)')
        if self.clock_gate and self._pub_clock.get_subscription_count() < 1:
            missing.append('a /clock subscriber (wait_for_clock_subscriber:=false lifts this)')
        for pub in (self._pub_js, self._pub_ee):
            have = pub.get_subscription_count()
            if have < self.min_subscribers:
                missing.append(f'{pub.topic_name} subscribers {have}/{self.min_subscribers} '
                               '(min_subscribers:=0 lifts this)')
        return missing

    def _commander_listens(self) -> bool:
        """
        Tell whether a node that commands the robot also subscribes to /joint_states.

        In lockstep the robot waits for the answer to each state; a controller with a
        volatile reader (the default QoS) that matched only after tick 0 was published would
        never see it, and both would wait for ever.
        """
        def nodes(infos):
            return {(i.node_namespace, i.node_name) for i in infos}
        readers = self.get_subscriptions_info_by_topic(T.JOINT_STATES)
        if not nodes(self.get_publishers_info_by_topic(T.COMMANDS)) & nodes(readers):
            return False
        # the ROS graph can know a reader before DDS has matched it to this writer: wait for
        # the match too (at most MATCH_WAIT, in case a reader never matches, e.g. its QoS)
        if self._pub_js.get_subscription_count() >= len(readers):
            return True
        if self._match_since is None:
            self._match_since = time.monotonic()
        return time.monotonic() - self._match_since > MATCH_WAIT

    def _poll_start(self) -> None:
        missing = self._missing_peers()
        if missing:
            now = time.monotonic()
            if now - self._gate_log >= 1.0:
                self._gate_log = now
                self.get_logger().info('tick 0 waits for: ' + ', '.join(missing))
            return
        self.destroy_timer(self._gate)
        self._gate = None
        self._t_start = time.perf_counter()
        self.get_logger().info('peers connected: tick 0')
        self._publish_tick()
        if self.mode == 'realtime':
            self._robot.step_period()            # [t_0, t_1) with what it holds (nothing)
            self._integrated = True
            self.create_wall_timer(self.period, self._on_realtime_tick)
        else:
            self._awaiting = True
            self._pipeline()
            self.create_wall_timer(POLL_PERIOD, self._check_lockstep_watchdog)

    # ------------------------------------------------------------------------------ ticks
    def _publish_tick(self) -> None:
        """Tick k: /clock = t_k, then /ee_position and /joint_states stamped t_k."""
        m = self._robot.measure()
        if not np.isfinite(np.concatenate((m.q, m.qd))).all():
            raise NodeError(f'the simulation diverged: non-finite joint state at t={m.t:.4f} s')
        ns = seconds_to_ns(m.t)
        if self.mode == 'lockstep' or self._pub_clock.get_subscription_count() > 0:
            self._pub_clock.publish(wire.clock_cdr(ns))  # realtime: only when someone listens
        # /ee_position before /joint_states: a realtime controller steps on /joint_states
        # with the newest /ee_position, which is then the same tick's
        self._pub_ee.publish(self._ee_encoder.encode(ns, m.x))
        self._pub_js.publish(self._js_encoder.encode(ns, m.q, m.qd, m.effort))
        if self.ground_truth:
            self._pub_gt_x.publish(cv.point_msg(ns, m.x_true, T.BASE_FRAME))
            self._pub_gt_xi.publish(cv.vector3_msg(ns, m.xi, T.BASE_FRAME))
        self._tick_wall = time.monotonic()
        k = self._robot.tick
        if k % self._ticks_per_s == 0 and k > 0:
            self.get_logger().info(f'progress: t={m.t:.1f} s')     # the launcher's bar

    def _publish_mode(self) -> None:
        mode = self._robot.mode
        if mode == self._mode_sent:
            return
        self._mode_sent = mode
        text = f'robot mode {mode} at t={self._robot.tick * self.period:.3f} s'
        if self._robot.state is RobotMode.RUNNING:
            self.get_logger().info(text)
        elif self._robot.state is RobotMode.FAULT:
            self.get_logger().warn(f'{text}: {T.FAULT_HOLD_TEXT}')
            stops = self._robot.stops
            if stops:
                last = stops[-1]
                self.get_logger().warn(
                    f"stop (category {last['category']}) took {last['stop_time']:.3f} s, "
                    f"distance per joint {np.round(last['stop_distance'], 4).tolist()} rad, "
                    f"{last['speed_at_brakes']:.3g} rad/s when the brakes engaged")
        else:
            self.get_logger().warn(text)
        self._modes.put(mode)                   # published by _mode_writer

    def _mode_writer(self) -> None:
        """
        Publish the robot mode off the control thread.

        A write to a rarely used topic can block in Fast DDS's shared-memory port health check
        (up to its 1 s timeout, eProsima/Fast-DDS#6535), which must not hold up the ticks, least
        of all a stop.
        """
        while True:
            mode = self._modes.get()
            if mode is None:
                return
            try:
                self._pub_mode.publish(String(data=mode))
            except Exception:  # noqa: BLE001 - the node is being destroyed
                return

    def _integrate(self) -> None:
        """Integrate the period of the tick last published (not published yet)."""
        self._robot.step_period()
        self._integrated = True
        self._publish_mode()

    def _advance(self) -> None:
        """Publish the next tick, integrating the period first unless :meth:`_pipeline` did."""
        if not self._integrated:
            self._integrate()
        self._integrated = False
        self._publish_tick()

    def _pipeline(self) -> None:
        """
        Integrate the period of the tick just published while the controller computes.

        Lockstep with ``delay_periods: 1``: the command of the period that starts at the tick
        just published, u_{k-1}, is known as soon as tick k is out, so integrate it now, while
        the controller computes u_k; u_k then only has to be accepted and tick k+1 published.
        Same calls, same numbers as without it (the offline sampled loop makes them in this
        order); physics and controller run in parallel.  Only while RUNNING: a reset may come
        while a stopped robot waits for its command.
        """
        if (self.delay == 1 and not self._integrated and not self._at_end() and not self.done
                and self._robot.running and self._freerun is None):
            self._integrate()

    def _at_end(self) -> bool:
        return self._last_tick is not None and self._robot.tick >= self._last_tick

    # --------------------------------------------------------------------------- commands
    def _on_command(self, raw: bytes) -> None:
        now = time.monotonic()
        if self.done:
            return
        u = self._read_command(raw)
        if self.mode == 'lockstep' and not self._awaiting and self._freerun is None:
            self._ignored += 1
            self.get_logger().warn(
                f'command received while no state is waiting for one (ignored; '
                f'{self._ignored} so far): lockstep needs exactly one command per '
                f'/joint_states', throttle_duration_sec=WARN_PERIOD)
            return
        bad = self._robot.accept(u, now)
        if bad is not None:
            counts = ', '.join(f'{k} {v}' for k, v in sorted(self._robot.supervisor.rejected
                                                               .items()))
            self.get_logger().warn(f'command rejected ({bad[1]}), not applied; rejected so '
                                   f'far: {counts}', throttle_duration_sec=WARN_PERIOD)
            if bad[0] is not Rejection.NOT_RUNNING:
                return                           # malformed: the tick keeps waiting
        if self.mode == 'realtime' or self._freerun is not None:
            return
        # lockstep: the command computed from state k (or, while stopped, its answer)
        if self._robot.tick > 0:                 # tick 0 waits for the controller to start
            self._waits.append(now - self._tick_wall)
        self._awaiting = False
        if self._at_end():
            self._finish_run()
            return
        self._advance()
        self._awaiting = True
        self._pipeline()

    def _check_lockstep_watchdog(self) -> None:
        if not self._awaiting or self.done or self._freerun is not None:
            return
        robot, now = self._robot, time.monotonic()
        timeout = robot.supervisor.watchdog_timeout
        if robot.running:
            if robot.watchdog(now, f'no valid command for tick {robot.tick} within '
                                   f'{timeout:g} s', since=self._tick_wall):
                self._publish_mode()
                self._start_freerun()
        elif timeout > 0 and now - self._tick_wall > timeout:
            self._start_freerun()                # stopped, and nobody answers the ticks

    def _start_freerun(self) -> None:
        """
        Let the robot tick on the wall clock until a reset.

        Lockstep without a controller: the robot ticks on the wall clock (it must move: the
        stop ramp, then the brakes) until a reset.
        """
        self._awaiting = False
        self.get_logger().warn('no controller answers the ticks: the robot ticks on the wall '
                               'clock until /sim_robot/reset')
        self._freerun = self.create_wall_timer(self.period, self._on_freerun_tick)

    def _on_freerun_tick(self) -> None:
        if self.done:
            return
        if self._at_end():
            self._finish_run()
            return
        self._advance()

    def _on_realtime_tick(self) -> None:
        if self.done:
            return
        now = time.monotonic()
        robot = self._robot
        if robot.watchdog(now, f'no valid command for {robot.supervisor.watchdog_timeout:g} s'):
            self._publish_mode()
        self._advance()                          # x(t_k), integrated during [t_k-1, t_k)
        robot.record_tick(now)
        if robot.tick_stats.pending >= TICK_STATS_BATCH:
            self._publish_tick_stats()
        if self._at_end():
            self._finish_run()
            return
        self._integrate()                        # [t_k, t_k+1) with the command held now

    def _publish_tick_stats(self, final: bool = False) -> None:
        """
        Publish the measured ticks not sent yet as one labelled message on TICK_STATS.

        Realtime only (:class:`~robot_vib_ctrl.core.robot.tick_stats.TickStats`).  Built only when
        someone subscribes (as /clock); otherwise these ticks are skipped.
        """
        segments = self._robot.tick_stats.batch(final=final)
        if self._pub_tick_stats is None or segments is None:
            return
        if self._pub_tick_stats.get_subscription_count() == 0:
            return
        self._pub_tick_stats.publish(cv.float64_array_msg(
            np.concatenate([v for _, v in segments]), [(k, v.size) for k, v in segments]))

    # ------------------------------------------------------------------------------ reset
    def _on_reset(self, request, response):
        ok, message = self._robot.reset(time.monotonic())
        response.success, response.message = ok, message
        if ok:
            self.get_logger().info(f'reset: {message}')
        else:
            self.get_logger().warn(f'reset refused: {message}')
            return response
        self._publish_mode()
        if self.mode == 'lockstep' and self._freerun is not None:
            # back to lockstep: a new tick (the controller answered the old ones while the
            # robot ticked on its own), then wait for its command
            self.destroy_timer(self._freerun)
            self._freerun = None
            self._advance()
            self._awaiting = True
            self._pipeline()
        return response

    # ------------------------------------------------------------------------ end of run
    def stats(self) -> dict:
        """Return timing statistics and counters (also the ``stats_file``)."""
        # the loop's wall time ends with its last tick, not after the acknowledgements
        end = self._t_end if self._t_end is not None else time.perf_counter()
        wall = end - self._t_start if self._t_start is not None else 0.0
        sim = self._robot.tick * self.period
        out = {'mode': self.mode, 'realtime_priority': self.priority,
               'control_period': self.period, 'ticks': self._robot.tick + 1,
               'sim_time': sim, 'wall_time': wall,
               'real_time_factor': sim / wall if wall > 0 else None,
               'ignored_lockstep': self._ignored, **self._robot.stats()}
        if self.mode == 'lockstep':
            out['command_wait_s'] = percentiles(self._waits)
        else:
            out.update(self._robot.tick_stats.summary())
        return out

    def _summary(self, s: dict) -> str:
        text = (f'{s["ticks"]} ticks, {s["sim_time"]:.3f} s simulated in {s["wall_time"]:.3f} s '
                f'wall (real-time factor {s["real_time_factor"] or 0.0:.2f}); '
                f'{s["rejected_total"]} command(s) rejected, mode {s["robot_mode"]}')
        if s.get('fresh_ratio') is not None:
            a = s['command_age_s']
            text += (f'; fresh ratio {s["fresh_ratio"]:.4f} over {s["measured_ticks"]} ticks, '
                     f'command age p50 {a["p50"] * 1e3:.3f} ms, p99 {a["p99"] * 1e3:.3f} ms')
        elif s.get('command_wait_s', {}).get('p50') is not None:
            w = s['command_wait_s']
            text += (f'; command wait p50 {w["p50"] * 1e3:.3f} ms, p99 {w["p99"] * 1e3:.3f} ms, '
                     f'max {w["max"] * 1e3:.3f} ms')
        return text

    def _write_report(self) -> None:
        if self._reported:
            return
        self._reported = True
        s = self.stats()
        self.get_logger().info(('done: ' if self.done else 'stopped: ') + self._summary(s))
        if self.stats_file:
            Path(self.stats_file).write_text(json.dumps(s, indent=1))

    def _finish_run(self) -> None:
        # a destroyed writer drops what its readers have not acknowledged: let observers that
        # lag behind (the recorder) get the last ticks before the process exits
        self.done = True                        # no more ticks; finish() below ends the run
        self._t_end = time.perf_counter()
        self._publish_tick_stats(final=True)    # realtime: the last batch
        pubs = [self._pub_clock, self._pub_js, self._pub_ee]
        if self.ground_truth:
            pubs += [self._pub_gt_x, self._pub_gt_xi]
        if self._pub_tick_stats is not None:
            pubs.append(self._pub_tick_stats)
        for pub in pubs:
            if not pub.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT)):
                self.get_logger().warn(f'{pub.topic_name}: not every subscriber acknowledged '
                                       f'the last ticks within {ACK_TIMEOUT} s')
        self._write_report()
        self.finish(0)

    def on_exit(self) -> None:
        self._modes.put(None)                   # the last mode is out before the node goes
        self._mode_thread.join(timeout=2.0)
        self._pub_mode.wait_for_all_acked(Duration(seconds=1.0))
        if self._t_start is not None:
            self._write_report()
        if self._pub_tick_stats is not None and self._robot.tick_stats.pending:
            self._publish_tick_stats(final=True)    # stopped by a signal: the last batch
            self._pub_tick_stats.wait_for_all_acked(Duration(seconds=1.0))


def main(args=None) -> int:
    """Console script ``sim_robot``."""
    return run(SimRobotNode, args)


if __name__ == '__main__':
    sys.exit(main())
