"""
The robot's safety supervisor: what a closed arm's firmware does around its velocity interface.

ROS-free and clock-free: every method takes the time it needs as an argument (wall time in
realtime, simulation time offline), so the same object acts in the offline closed loop and in
``sim_robot`` (through :class:`robot_vib_ctrl.core.robot.robot_interface.RobotInterface`).

Modes (published by ``sim_robot`` on ``/sim_robot/robot_mode``)::

    RUNNING --(watchdog, strict limit)--> DECELERATING: <reason> --(at rest)--> FAULT: <reason>
    FAULT --(reset, nothing bad persists)--> RUNNING

* A command is **rejected** (never integrated, counted by reason) if it has the wrong length,
  a non-finite value, or arrives while the robot is not RUNNING.
* **Watchdog**: armed by the first valid command (and again after a reset); it trips when no
  valid command came for ``watchdog_timeout``.  The reason names the malformed commands that
  came instead, e.g. ``watchdog after 212 rejected commands (non-finite): ...``.
* **Deceleration**: the command held when the stop began is ramped to zero with at most
  ``decel_limit`` [rad/s^2] on the fastest joint (the vector keeps its direction), one
  control period at a time; at zero the fault latches (the robot interface then engages the
  joint brakes, :mod:`robot_vib_ctrl.core.robot.brakes`).
* **Limits** (``sim_robot.limits``): ``velocity`` [rad/s] and ``acceleration`` [rad/s^2] of the
  command stream, per joint.  Policy ``shape`` (UR-like) scales the command vector down to the
  velocity limit, then its change over one period down to the acceleration limit; policy
  ``strict`` (Franka-like) rejects a violating command and stops the robot with the reason.
"""

from collections import Counter
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from ..config.schema import NODES, Section, SIM_ROBOT

FloatArray = NDArray[np.float64]


class RobotMode(StrEnum):
    """State of the command interface (what ``/sim_robot/robot_mode`` starts with)."""

    RUNNING = 'RUNNING'
    DECELERATING = 'DECELERATING'
    FAULT = 'FAULT'


class Rejection(StrEnum):
    """Why a command was not integrated (the keys of :attr:`Supervisor.rejected`)."""

    WRONG_LENGTH = 'wrong_length'
    NON_FINITE = 'non_finite'
    NOT_RUNNING = 'not_running'
    LIMIT = 'limit'


class LimitPolicy(StrEnum):
    """``shape``: scale the command down (UR-like); ``strict``: reject it and stop (Franka)."""

    SHAPE = 'shape'
    STRICT = 'strict'


#: defaults of ``sim_robot.limits`` (the schema's): above what the shipped scenarios command
#: (the 'ros' controller limits |qd_c| to 1.5 rad/s, steps from 0 to 1.5 rad/s at tick 0, i.e.
#: 1500 rad/s^2 at 1 kHz, and later changes it by < 18 rad/s^2), so by default they never act
DEFAULT_VELOCITY = SIM_ROBOT['limits.velocity'].default
DEFAULT_ACCELERATION = SIM_ROBOT['limits.acceleration'].default
#: deceleration of a stop on the fastest joint [rad/s^2]
DEFAULT_DECEL_LIMIT = NODES['sim_robot']['decel_limit'].default
#: a joint slower than this [rad/s] counts as at rest (reset); above the joint motion that the
#: base vibration of the shipped scenarios causes in an arm holding still (~0.07 rad/s)
REST_VELOCITY = 0.2
#: the smallest watchdog timeout accepted while RUNNING [s]: this, or two control periods
WATCHDOG_MIN = 0.01


def watchdog_minimum(period: float) -> float:
    """Smallest ``watchdog_timeout`` [s] a RUNNING robot accepts: 2 periods, >= 10 ms."""
    return max(WATCHDOG_MIN, 2.0 * period)


def _per_joint(S: Section, p: Mapping[str, Any], key: str, n: int | None):
    """Read a limit as a float (one for all joints) or an array (one per joint), or None."""
    v = S.get(p, key)
    if v is None:
        return None
    if isinstance(v, (list, tuple)) and len(v) != 1:
        if n is None or len(v) != n:
            raise ValueError(f'parameter sim_robot.limits.{key} needs 1 or {n} values, got '
                             f'{len(v)}')
        return S.vector(p, key, n)
    return S.scalar(p, key)


@dataclass(frozen=True)
class Limits:
    """
    Limits of the command stream, per joint, the policy and the wording of the faults.

    ``velocity``, ``acceleration`` (and ``jerk``, None: none) are one limit for every joint
    (a float) or one per joint (an array, e.g. a URDF's ``<limit velocity>``).
    """

    velocity: float | FloatArray = DEFAULT_VELOCITY
    acceleration: float | FloatArray = DEFAULT_ACCELERATION
    policy: LimitPolicy = LimitPolicy.SHAPE
    jerk: float | FloatArray | None = None
    rate_limiter: bool = False
    names: str = 'generic'

    @classmethod
    def from_mapping(cls, p: Mapping[str, Any] | None, n: int | None = None) -> 'Limits':
        """
        From the ``sim_robot.limits`` section (missing keys: the schema's defaults).

        A list of values needs ``n`` (the joint count) to be checked; a single value stays a
        float.
        """
        p = dict(p or {})
        S = Section('sim_robot', 'limits.')
        S.check(p)
        return cls(_per_joint(S, p, 'velocity', n), _per_joint(S, p, 'acceleration', n),
                   LimitPolicy(S.get(p, 'policy')), _per_joint(S, p, 'jerk', n),
                   bool(S.get(p, 'rate_limiter')), str(S.get(p, 'fault_names')))

    @property
    def needs_acceleration(self) -> bool:
        """Tell whether a check needs the held command's last acceleration (jerk, limiter)."""
        return self.jerk is not None or self.rate_limiter

    def excess(self, u: FloatArray) -> FloatArray:
        """Return ``max_j |u_j| / velocity_j`` per command (the last axis): > 1 breaks it."""
        if np.ndim(self.velocity) == 0:
            return np.max(np.abs(u), axis=-1) / self.velocity
        return np.max(np.abs(u) / self.velocity, axis=-1)


#: the reasons of a violated limit: generic, and as Franka's reflexes name them
VIOLATION_NAMES = {
    'generic': {'velocity': 'velocity limit', 'acceleration': 'acceleration limit',
                'jerk': 'jerk limit', 'lost': 'communication: commands lost'},
    'franka': {'velocity': 'joint_velocity_violation',
               'acceleration': 'joint_motion_generator_velocity_discontinuity',
               'jerk': 'joint_motion_generator_acceleration_discontinuity',
               'lost': 'communication_constraints_violation'},
}


def fault_name(limits: Limits, kind: str) -> str:
    """Return the wording of a fault of ``kind`` (velocity, acceleration, jerk, lost)."""
    return VIOLATION_NAMES[limits.names][kind]


def check_command(u: FloatArray, n: int) -> tuple[Rejection, str] | None:
    """``(reason, message)`` if a command is malformed (length, non-finite), else None."""
    if u.size != n:
        return Rejection.WRONG_LENGTH, f'{u.size} values, expected {n}'
    if not np.all(np.isfinite(u)):
        return Rejection.NON_FINITE, 'a non-finite value (NaN or inf)'
    return None


def shape(u: FloatArray, prev: FloatArray, limits: Limits, period: float) -> FloatArray:
    """
    Shape a command as UR does: scale it down to the limits.

    ``u`` is scaled to the velocity limit, then its change from ``prev`` to the acceleration
    limit over one period (each a scaling of the whole vector).  ``u`` and ``prev`` are one
    command (n,) or the rows of a batch (N, n), each row shaped on its own.  ``u`` itself is
    returned when no limit acts on any row (for one command: a new array is a limited one).
    """
    if u.size == 0:
        return u
    vmax, dmax = limits.velocity, limits.acceleration * period
    if np.ndim(vmax) == 0:
        peak = np.max(np.abs(u), axis=-1, keepdims=True)
        if np.any(peak > vmax):
            u = u * (vmax / np.maximum(peak, vmax))     # rows within the limit: times 1
    else:
        ratio = limits.excess(u)[..., None]
        if np.any(ratio > 1.0):
            u = u / np.maximum(ratio, 1.0)
    du = u - prev
    if np.ndim(dmax) == 0:
        peak = np.max(np.abs(du), axis=-1, keepdims=True)
        if np.any(peak > dmax):
            u = np.where(peak > dmax, prev + du * (dmax / np.maximum(peak, dmax)), u)
        return u
    ratio = np.max(np.abs(du) / dmax, axis=-1, keepdims=True)
    if np.any(ratio > 1.0):
        u = np.where(ratio > 1.0, prev + du / np.maximum(ratio, 1.0), u)
    return u


def _peaks(u: FloatArray, prev: FloatArray, period: float) -> tuple[FloatArray, FloatArray]:
    """Return max |u| and max |u - prev| / period, per command (the last axis)."""
    return np.max(np.abs(u), axis=-1), np.max(np.abs(u - prev), axis=-1) / period


def _worst(value: FloatArray, limit, tol: float = 0.0) -> tuple[int, float] | None:
    """Return (joint, ratio) of the largest |value_j| / limit_j above 1 + tol, or None."""
    ratio = np.abs(value) / limit
    j = int(np.argmax(ratio))
    return (j, float(ratio[j])) if ratio[j] > 1.0 + tol else None


def violation(u: FloatArray, prev: FloatArray, limits: Limits, period: float,
              prev_acc: FloatArray | None = None) -> str | None:
    """
    Franka-like: why ``u`` after ``prev`` breaks a limit, or None.

    Velocity, then acceleration ``(u - prev) / T``, then jerk (``prev_acc``: the
    acceleration of the command before, needed for a jerk limit), each worded as
    :data:`VIOLATION_NAMES` says.
    """
    if not u.size:
        return None
    names = VIOLATION_NAMES[limits.names]
    peak, acc = (float(v) for v in _peaks(u, prev, period))
    scalar = np.ndim(limits.velocity) == 0 and limits.names == 'generic'
    if scalar and peak > limits.velocity:
        return f'velocity limit: |qd_c| = {peak:.4g} > {limits.velocity:g} rad/s'
    bad = None if scalar else _worst(u, limits.velocity)
    if bad is not None:
        j = bad[0]
        return (f'{names["velocity"]} of joint {j + 1}: |qd_c| = {abs(u[j]):.4g} > '
                f'{np.broadcast_to(limits.velocity, u.shape)[j]:g} rad/s')
    if np.ndim(limits.acceleration) == 0 and limits.names == 'generic':
        if acc > limits.acceleration * (1 + 1e-12):
            return f'acceleration limit: {acc:.4g} > {limits.acceleration:g} rad/s^2'
    else:
        a = (u - prev) / period
        bad = _worst(a, limits.acceleration, 1e-12)
        if bad is not None:
            j = bad[0]
            return (f'{names["acceleration"]} of joint {j + 1}: |qdd_c| = {abs(a[j]):.4g} > '
                    f'{np.broadcast_to(limits.acceleration, u.shape)[j]:g} rad/s^2')
    if limits.jerk is not None and prev_acc is not None:
        jerk = ((u - prev) / period - prev_acc) / period
        bad = _worst(jerk, limits.jerk, 1e-12)
        if bad is not None:
            j = bad[0]
            return (f'{names["jerk"]} of joint {j + 1}: |d3q_c/dt3| = {abs(jerk[j]):.4g} > '
                    f'{np.broadcast_to(limits.jerk, u.shape)[j]:g} rad/s^3')
    return None


def rate_limit(u: FloatArray, prev: FloatArray, prev_acc: FloatArray, limits: Limits,
               period: float) -> FloatArray:
    """
    Clip a command joint by joint to the jerk, acceleration and velocity limits.

    What libfranka's ``limitRate`` does on the client side (an approximation: the limits
    minus a small margin, no position-dependent velocity limits).

    A joint within every limit keeps its command exactly (not ``prev + a T``, which may differ
    from it in the last bit): a command the limiter changed is one it limited.
    """
    margin = 1.0 - 1e-3
    u = np.asarray(u, float)
    a0 = (u - prev) / period
    a = a0
    if limits.jerk is not None:
        step = np.asarray(limits.jerk, float) * margin * period
        a = np.clip(a, prev_acc - step, prev_acc + step)
    amax = np.asarray(limits.acceleration, float) * margin
    a = np.clip(a, -amax, amax)
    vmax = np.asarray(limits.velocity, float) * margin
    return np.clip(np.where(a == a0, u, prev + a * period), -vmax, vmax)


def violates(u: FloatArray, prev: FloatArray, limits: Limits, period: float,
             prev_acc: FloatArray | None = None) -> FloatArray:
    """
    Tell, row by row, whether :func:`violation` would reject the commands of a batch.

    Parameters
    ----------
    u, prev : ndarray, shape (N, n)
        Commands and the commands held before them [rad/s].
    prev_acc : ndarray, shape (N, n), optional
        The held commands' acceleration [rad/s^2] (for a jerk limit).
    limits : Limits
        The firmware's limits.
    period : float
        Control period [s].

    Returns
    -------
    ndarray of bool, shape (N,)

    """
    peak, acc = _peaks(u, prev, period)
    fast = (peak > limits.velocity) if np.ndim(limits.velocity) == 0 else limits.excess(u) > 1.0
    if np.ndim(limits.acceleration) == 0:
        fast = fast | (acc > limits.acceleration * (1 + 1e-12))
    else:
        a = np.abs(u - prev) / period / limits.acceleration
        fast = fast | (np.max(a, axis=-1) > 1.0 + 1e-12)
    if limits.jerk is not None and prev_acc is not None:
        jerk = np.abs((u - prev) / period - prev_acc) / period / limits.jerk
        fast = fast | (np.max(jerk, axis=-1) > 1.0 + 1e-12)
    return fast


def decelerate(u: FloatArray, decel_limit: float, period: float) -> FloatArray:
    """One period of the stop ramp: the fastest joint slows by ``decel_limit * period``."""
    peak = float(np.max(np.abs(u))) if u.size else 0.0
    step = decel_limit * period
    if peak <= step:
        return np.zeros_like(u)
    return u * (1.0 - step / peak)


def decelerate_joints(u: FloatArray, decel: FloatArray | float, period: float) -> FloatArray:
    """One period of a category-1 ramp: each joint slows by at most ``decel_j * period``."""
    step = np.asarray(decel, float) * period
    return np.sign(u) * np.maximum(np.abs(u) - step, 0.0)


@dataclass(frozen=True)
class StopPolicy:
    """
    How the robot stops (``sim_robot.stop``): IEC 60204-1 category 1 or 0.

    Category 1 ramps the command down (per joint with ``deceleration``, else the fastest joint
    at the node's ``decel_limit``), then, with ``standstill``, waits until every joint is slower
    than it (at most ``max_time``) before the brakes engage; category 0 brakes at once.
    """

    category: int = 1
    deceleration: float | FloatArray | None = None
    standstill: float | None = None
    max_time: float = 2.0

    @classmethod
    def from_mapping(cls, p: Mapping[str, Any] | None, n: int | None = None) -> 'StopPolicy':
        """From the ``sim_robot.stop`` section (missing keys: the schema's defaults)."""
        p = dict(p or {})
        S = Section('sim_robot', 'stop.')
        S.check(p)
        decel = _per_joint(S, p, 'deceleration', n)
        return cls(int(S.get(p, 'category')), decel, S.get(p, 'standstill'),
                   S.scalar(p, 'max_time'))


def rejection_summary(counts: Mapping[str, int]) -> str:
    """
    Summarise rejection counts for a fault reason.

    ``'212 rejected commands (non-finite)'``, ``'3 rejected commands (2 non-finite, 1 wrong
    length)'``; '' for none.
    """
    total = sum(counts.values())
    if not total:
        return ''
    kinds = [(k, v) for k, v in sorted(counts.items()) if v]
    what = (kinds[0][0].replace('_', '-') if len(kinds) == 1
            else ', '.join(f'{v} {k.replace("_", " ")}' for k, v in kinds))
    return f'{total} rejected command{"s" if total != 1 else ""} ({what})'


class Supervisor:
    """
    State machine of the robot's command interface (no clock of its own, no ROS).

    Parameters
    ----------
    n : int
        Number of joints.
    period : float
        Control period [s] (one call of :meth:`step` per period).
    limits : Limits
    decel_limit : float
        Deceleration of a stop [rad/s^2].
    watchdog_timeout : float
        [s]; 0 disables the watchdog.

    """

    def __init__(self, n: int, period: float, limits: Limits = Limits(),
                 decel_limit: float = DEFAULT_DECEL_LIMIT, watchdog_timeout: float = 0.0,
                 stop: StopPolicy = StopPolicy()):
        if decel_limit <= 0 or not np.isfinite(decel_limit):
            raise ValueError(f'decel_limit must be > 0, got {decel_limit!r}')
        if watchdog_timeout < 0 or not np.isfinite(watchdog_timeout):
            raise ValueError(f'watchdog_timeout must be >= 0, got {watchdog_timeout!r}')
        self.n, self.period, self.limits, self.stop = n, float(period), limits, stop
        self.decel_limit = float(decel_limit)
        self.acc = np.zeros(n)              # the applied command's change per second, last
        self._braking_since = None          # category 1: the ramp reached zero at this time
        self._t = 0.0                       # periods stepped x period (the supervisor's time)
        self.watchdog_timeout = float(watchdog_timeout)
        self.state, self.reason = RobotMode.RUNNING, ''
        self.applied = np.zeros(n)          # command the hidden loop holds now
        self.last_valid: float | None = None   # time of the last valid command (None: disarmed)
        self.last_bad: float | None = None     # time of the last malformed command
        self.rejected: Counter = Counter()
        self.limited = 0                    # RUNNING periods the limits changed the command
        self._since_valid: Counter = Counter()   # malformed since the last valid command
        self.faults: list[str] = []

    @property
    def mode(self) -> str:
        """'RUNNING', 'DECELERATING: <reason>' or 'FAULT: <reason>'."""
        return (str(self.state) if self.state is RobotMode.RUNNING
                else f'{self.state}: {self.reason}')

    @property
    def running(self) -> bool:
        """True while commands are accepted and integrated."""
        return self.state is RobotMode.RUNNING

    # ------------------------------------------------------------------------- commands
    def accept(self, u: FloatArray, now: float) -> tuple[Rejection, str] | None:
        """Validate a received command; ``(reason, message)`` if it is rejected."""
        bad = check_command(u, self.n)
        if bad is not None:
            self.last_bad = now
            self._since_valid[bad[0]] += 1
        elif self.state is not RobotMode.RUNNING:
            bad = Rejection.NOT_RUNNING, f'robot is {self.mode}'
        if bad is not None:
            self.rejected[bad[0]] += 1
            return bad
        self.last_valid = now
        self._since_valid.clear()
        return None

    def set_watchdog_timeout(self, value: float) -> str:
        """
        Change the watchdog at runtime; return a log line.

        Raises ValueError if refused: below :func:`watchdog_minimum` (or 0, off) while
        RUNNING.
        """
        value = float(value)
        if not np.isfinite(value) or value < 0:
            raise ValueError(f'watchdog_timeout must be >= 0, got {value!r}')
        least = watchdog_minimum(self.period)
        if self.state is RobotMode.RUNNING and value < least:
            what = 'would switch the watchdog off' if value == 0 else f'is below {least:g} s'
            raise ValueError(f'watchdog_timeout {value:g} s refused while the robot is '
                             f'RUNNING: it {what} (2 control periods, at least '
                             f'{WATCHDOG_MIN:g} s)')
        old, self.watchdog_timeout = self.watchdog_timeout, value
        return f'watchdog_timeout {old:g} s -> {value:g} s ({self.mode})'

    def watchdog_expired(self, now: float, since: float | None = None) -> bool:
        """
        Tell whether the watchdog is armed and expired.

        Expired: nothing valid came for ``watchdog_timeout``, measured from ``since`` (default:
        the last valid command).
        """
        if (self.watchdog_timeout <= 0 or self.last_valid is None
                or self.state is not RobotMode.RUNNING):
            return False
        ref = self.last_valid if since is None else max(since, self.last_valid)
        return now - ref > self.watchdog_timeout

    def watchdog_reason(self, detail: str) -> str:
        """
        Return the reason of a watchdog stop, with the malformed commands that came instead.

        E.g. ``watchdog after 212 rejected commands (non-finite): <detail>``.
        """
        cause = rejection_summary(self._since_valid)
        return f'watchdog after {cause}: {detail}' if cause else f'watchdog: {detail}'

    def trip(self, reason: str) -> bool:
        """Begin a stop (RUNNING -> DECELERATING); False if already stopping or faulted."""
        if self.state is not RobotMode.RUNNING:
            return False
        self.state, self.reason = RobotMode.DECELERATING, reason
        self.faults.append(reason)
        self._braking_since = None
        if self.stop.category == 0:             # category 0: brakes at once
            self.state, self.applied = RobotMode.FAULT, np.zeros(self.n)
        elif not np.any(self.applied) and self.stop.standstill is None:
            self.state = RobotMode.FAULT
        return True

    def _standstill(self, qd: FloatArray | None) -> bool:
        """Category 1: whether the brakes may engage now that the ramp is at zero."""
        if self.stop.standstill is None:
            return True
        if self._braking_since is None:
            self._braking_since = self._t
        slow = qd is not None and float(np.max(np.abs(qd))) < self.stop.standstill
        return slow or self._t - self._braking_since >= self.stop.max_time

    def step(self, target: FloatArray, qd: FloatArray | None = None) -> FloatArray:
        """
        Return the command to hold for the next period, given the controller's ``target``.

        RUNNING: ``target`` through the limits (strict: a violation rejects it and starts a
        stop); DECELERATING: the ramp (category 1; with a standstill threshold the brakes wait
        for the measured joint velocities ``qd``); FAULT: zero.
        """
        self._t += self.period
        before = self.applied
        out = self._step(target, qd)
        if self.limits.needs_acceleration:          # else nothing reads it: no work per period
            self.acc = (out - before) / self.period
        return out

    def _step(self, target: FloatArray, qd: FloatArray | None) -> FloatArray:
        if self.state is RobotMode.RUNNING:
            if self.limits.policy is LimitPolicy.SHAPE:
                u = np.asarray(target, dtype=float)
                self.applied = shape(u, self.applied, self.limits, self.period)
                self.limited += self.applied is not u       # shape returns u unless it limited it
                return self.applied
            u = np.array(target, dtype=float)
            if self.limits.rate_limiter and u.size == self.n:
                u = rate_limit(u, self.applied, self.acc, self.limits, self.period)
                self.limited += not np.array_equal(u, target)
            why = violation(u, self.applied, self.limits, self.period, self.acc)
            if why is None:
                self.applied = u
                return self.applied
            self.rejected[Rejection.LIMIT] += 1
            self.trip(why)
        if self.state is RobotMode.DECELERATING:
            if self.stop.deceleration is None:
                self.applied = decelerate(self.applied, self.decel_limit, self.period)
            else:
                self.applied = decelerate_joints(self.applied, self.stop.deceleration,
                                                 self.period)
            if not np.any(self.applied) and self._standstill(qd):
                self.state = RobotMode.FAULT
            return self.applied
        self.applied = np.zeros(self.n)
        return self.applied

    # ---------------------------------------------------------------------------- reset
    def reset(self, now: float, qd: FloatArray) -> tuple[bool, str]:
        """
        Leave FAULT (the ``/sim_robot/reset`` service).

        Refused while something bad persists: still decelerating, joints not at rest, or
        malformed commands still arriving.
        """
        if self.state is RobotMode.RUNNING:
            return True, 'robot is RUNNING: nothing to reset'
        if self.state is RobotMode.DECELERATING:
            return False, f'robot is still decelerating ({self.reason})'
        speed = float(np.max(np.abs(qd))) if np.size(qd) else 0.0
        if not np.isfinite(speed) or speed > REST_VELOCITY:
            return False, (f'robot is not at rest (|qd| = {speed:.3g} rad/s > '
                           f'{REST_VELOCITY} rad/s)')
        quiet = max(2 * self.watchdog_timeout, 0.1)
        if self.last_bad is not None and now - self.last_bad < quiet:
            return False, (f'malformed commands are still arriving (last one '
                           f'{now - self.last_bad:.3f} s ago)')
        old = self.reason
        self.state, self.reason = RobotMode.RUNNING, ''
        self.applied, self.acc = np.zeros(self.n), np.zeros(self.n)
        self.last_valid = None              # re-armed by the next valid command
        self._since_valid.clear()
        return True, f'fault cleared ({old}): RUNNING, brakes hold until the first command'
