"""
The black-box robot behind its velocity interface: hardware and firmware as one ROS-free object.

:class:`RobotInterface` is what a velocity-streaming arm (UR, Franka in velocity mode, KUKA RSI)
is to its user's driver.  It holds

* the hardware, :class:`robot_vib_ctrl.core.robot.sim.SimRobot`: plant (1) with the hidden loop,
  base vibration (33), joint brakes and sensors (tracker, effort);
* the firmware: the :class:`~robot_vib_ctrl.core.robot.supervisor.Supervisor` (validation, limits,
  watchdog, stop ramp, fault and reset), the zero-order hold and the transport delay, the
  protective stop that holds (brakes engage once the ramp is at zero, and open again at the
  first command after a reset), and the realtime command statistics
  (:class:`~robot_vib_ctrl.core.robot.tick_stats.TickStats`).

The offline sampled loop (:mod:`robot_vib_ctrl.core.simulation.closed_loop`) and the ROS node
``sim_robot`` both drive this one object with the same calls, so a lockstep run over DDS
equals the offline run, limits, stops and resets included.  The node adds only transport and
timing: which wall-clock instant is a tick, and how long a watchdog waits.

Calls per control period ``k`` (period T, ``delay_periods`` d)::

    m = robot.measure()          # the state at t_k, published; commands now answer tick k
    robot.accept(u, now)         # the command computed from m (any number, or none)
    robot.step_period()          # [t_k, t_k+1) holding the newest command that answers
                                 # tick k - d or earlier (ZOH), through the supervisor

``step_period`` may come before ``accept`` when d = 1 (the command of the period is then
already known: the node integrates ahead while the controller computes).
"""

from collections import deque
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..config.schema import Section
from .sim import Measurement, SimRobot
from .supervisor import (
    DEFAULT_DECEL_LIMIT,
    fault_name,
    Limits,
    Rejection,
    RobotMode,
    StopPolicy,
    Supervisor,
)
from .tick_stats import TickStats

FloatArray = NDArray[np.float64]
#: the seed-sequence key of the command-loss stream (apart from the robot's other streams)
LOSS_STREAM = 7


class RobotInterface:
    """
    A velocity-commanded robot: :class:`SimRobot` behind its firmware (module docstring).

    Parameters
    ----------
    params : mapping
        The ``sim_robot`` section (its ``limits`` are the firmware's).
    period : float
        Control period T [s]: one command is held for this long; a multiple of the robot's
        internal integration step (else :class:`~.sim.ControlPeriodError`).
    delay_periods : int
        Transport delay d >= 0 in periods: a command answering tick k is first held in
        period k + d (lockstep and offline; 0 in realtime, where the delay is the wall clock's).
    seed : int, optional
        Overrides ``params['seed']``.
    watchdog_timeout : float
        [s], 0 = off; the driver decides what a wait is (wall time) and calls :meth:`watchdog`.
    decel_limit : float
        Deceleration of the stop ramp on the fastest joint [rad/s^2].

    """

    def __init__(self, params: Mapping[str, Any], period: float, *, delay_periods: int = 0,
                 seed: int | None = None, watchdog_timeout: float = 0.0,
                 decel_limit: float = DEFAULT_DECEL_LIMIT):
        if int(delay_periods) != delay_periods or delay_periods < 0:
            raise ValueError(f'delay_periods must be an integer >= 0, got {delay_periods!r}')
        self.sim = SimRobot(params, seed)
        self.period = float(period)
        self.sim.n_substeps(self.period)                # validates the period
        limits = Limits.from_mapping(params.get('limits'), self.sim.n)
        self.stop_policy = StopPolicy.from_mapping(params.get('stop'), self.sim.n)
        self.supervisor = Supervisor(self.sim.n, self.period, limits, decel_limit,
                                     watchdog_timeout, self.stop_policy)
        timing = dict(params.get('timing') or {})
        Section('sim_robot', 'timing.').check(timing)
        self.lost_limit = int(Section('sim_robot', 'timing.').get(timing, 'lost_limit'))
        self.command_loss = Section('sim_robot').scalar(params, 'command_loss')
        self._loss_rng = np.random.default_rng(
            np.random.SeedSequence([self.sim.seed, LOSS_STREAM]))
        self.lost = 0                    # commands lost on purpose (command_loss)
        self.missing = 0                 # cycles that held no new command, while armed
        self._missing_run = 0            # ... in a row
        self.max_missing_run = 0
        self.stops: list[dict[str, Any]] = []   # per stop: reason, time, distance per joint
        self._stop_start = None
        self.delay = int(delay_periods)
        self.joints, self.n = tuple(self.sim.joints), self.sim.n
        self.k = 0                       # periods integrated: the robot is at t = k T
        self.tick = 0                    # index of the state last measured (commands answer it)
        self._queue: deque = deque()     # (tick answered, command) accepted, not held yet
        self._target = np.zeros(self.n)  # the controller's command held (before the limits)
        self.commands = 0                # commands received (accepted or not)
        self.superseded = 0              # accepted, but replaced before it was held
        self.fresh = 0                   # accepted since the last record_tick()
        self.max_applied = 0.0           # largest |command| the hidden loop held [rad/s]
        self.tick_stats = TickStats()

    # ------------------------------------------------------------------------ state
    @property
    def t(self) -> float:
        """Simulation time of the robot's state [s]."""
        return self.sim.t

    @property
    def limits(self) -> Limits:
        """The command limits of the firmware."""
        return self.supervisor.limits

    @property
    def state(self) -> RobotMode:
        """RUNNING, DECELERATING or FAULT."""
        return self.supervisor.state

    @property
    def running(self) -> bool:
        """True while commands are accepted and held."""
        return self.supervisor.running

    @property
    def mode(self) -> str:
        """'RUNNING', 'DECELERATING: <reason>' or 'FAULT: <reason>'."""
        return self.supervisor.mode

    @property
    def braked(self) -> bool:
        """True while the joint brakes hold the arm."""
        return self.sim.braked

    def measure(self) -> Measurement:
        """Read the sensors now; commands accepted from now on answer this tick."""
        self.tick = self.k
        return self.sim.measure()

    # --------------------------------------------------------------------- commands
    def accept(self, u: FloatArray, now: float) -> tuple[Rejection, str] | None:
        """
        Take a command from the driver at time ``now`` [s].

        Returns ``(reason, message)`` if the firmware rejects it (never held), else None.  It
        answers the state last measured.
        """
        self.commands += 1
        u = np.asarray(u, dtype=float).ravel()
        if self.command_loss > 0 and self._loss_rng.random() < self.command_loss:
            self.lost += 1                              # lost on its way: never seen
            return None
        bad = self.supervisor.accept(u, now)
        if bad is not None:
            return bad
        self._queue.append((self.tick, u))
        self.fresh += 1
        return None

    def step_period(self) -> FloatArray:
        """Integrate one control period; returns the command the hidden loop held in it."""
        due, taken = self.k - self.delay, 0
        while self._queue and self._queue[0][0] <= due:
            self._target = self._queue.popleft()[1]
            taken += 1
        self.superseded += max(taken - 1, 0)
        self._count_missing(taken)
        if taken and self.sim.braked and self.running:
            self.sim.release_brakes()                   # the first command after a reset
        was = self.state
        qd = self.sim.y[self.n:2 * self.n]
        applied = self.supervisor.step(self._target, qd)
        if was is RobotMode.RUNNING and self.state is not RobotMode.RUNNING:
            self._stop_began()
        if self.state is RobotMode.FAULT and not self.sim.braked:
            self.sim.engage_brakes()                    # the ramp is at zero: hold the pose
            self._stop_ended()
        if not self.running:
            self._drop_commands()
        peak = float(np.max(np.abs(applied))) if applied.size else 0.0
        self.max_applied = max(self.max_applied, peak)
        self.sim.advance(applied, self.period)
        self.k += 1
        return applied

    def _count_missing(self, taken: int) -> None:
        """Count a cycle without a new command (while armed); trip past ``lost_limit``."""
        if not self.running or self.supervisor.last_valid is None or taken:
            self._missing_run = 0
            return
        self.missing += 1
        self._missing_run += 1
        self.max_missing_run = max(self.max_missing_run, self._missing_run)
        if self.lost_limit and self._missing_run > self.lost_limit:
            name = fault_name(self.limits, 'lost')
            self.trip(f'{name}: {self._missing_run} consecutive control cycles without a '
                      f'new command (limit {self.lost_limit})')

    def _stop_began(self) -> None:
        self._stop_start = (self.t, self.sim.y[:self.n].copy(),
                            float(np.max(np.abs(self.sim.y[self.n:2 * self.n]))))

    def _stop_ended(self) -> None:
        """Record the stop that just ended in the brakes: its time and distance per joint."""
        if self._stop_start is None:
            return
        t0, q0, speed = self._stop_start
        qd = self.sim.y[self.n:2 * self.n]
        self.stops.append({
            'reason': self.supervisor.reason, 'category': self.stop_policy.category,
            't': t0, 'stop_time': self.t + self.period - t0,
            'stop_distance': np.abs(self.sim.y[:self.n] - q0).tolist(),
            'speed_at_start': speed, 'speed_at_brakes': float(np.max(np.abs(qd)))})
        self._stop_start = None

    def _drop_commands(self) -> None:
        self._queue.clear()
        self._target = np.zeros(self.n)

    # ----------------------------------------------------------------------- safety
    def trip(self, reason: str) -> bool:
        """Begin a protective stop with ``reason``; False if already stopping or faulted."""
        if not self.supervisor.trip(reason):
            return False
        self._stop_began()
        self._drop_commands()
        return True

    def watchdog(self, now: float, detail: str, since: float | None = None) -> bool:
        """
        Trip if the watchdog expired at ``now``.

        Expired: no valid command for ``watchdog_timeout`` since the last one, or since
        ``since``; the reason is ``detail`` with its cause.
        """
        if not self.supervisor.watchdog_expired(now, since):
            return False
        return self.trip(self.supervisor.watchdog_reason(detail))

    def set_watchdog_timeout(self, value: float) -> str:
        """Runtime change (log line returned); ValueError if refused (see Supervisor)."""
        return self.supervisor.set_watchdog_timeout(value)

    def reset(self, now: float) -> tuple[bool, str]:
        """
        Leave FAULT (refused while something bad persists).

        The brakes keep holding until the first command after it is held.
        """
        ok, message = self.supervisor.reset(now, self.sim.y[self.n:2 * self.n])
        if ok:
            self._drop_commands()
        return ok, message

    # ---------------------------------------------------------------- realtime stats
    def record_tick(self, wall: float) -> None:
        """
        Record the freshness of a realtime tick whose state went out at wall time ``wall``.

        Whether a fresh command came since the previous tick, and the held command's age
        (measured from the first valid command on, while RUNNING).
        """
        if self.supervisor.last_valid is not None and self.running:
            self.tick_stats.record(wall, self.t, self.fresh > 0,
                                   wall - self.supervisor.last_valid)
        self.fresh = 0

    def stats(self) -> dict[str, Any]:
        """Counters of the firmware (the realtime freshness: ``tick_stats.summary()``)."""
        sup = self.supervisor
        return {'commands_received': self.commands, 'rejected': dict(sup.rejected),
                'rejected_total': int(sum(sup.rejected.values())),
                'limited_periods': sup.limited,
                'superseded': self.superseded, 'max_applied_command': self.max_applied,
                'faults': list(sup.faults), 'robot_mode': sup.mode,
                'commands_lost': self.lost, 'cycles_without_command': self.missing,
                'max_consecutive_without_command': self.max_missing_run,
                'stops': list(self.stops)}
