"""
Batched rollouts: the closed loops of one scenario under N seeds, advanced together.

The sampled mode only, as a ROS user runs it: the controller at ``run.control_rate``, zero-order
hold, ``run.delay_periods``, and the robot's firmware (its limits).  Each row is the run
``simulate(scenario, seed=s)`` would make, to rounding: the same robot streams (each row's
vibration, tracker and effort generators are those of its own :class:`SimRobot`), the same
integrator (:func:`~robot_vib_ctrl.core.robot.plant.rosenbrock2_step`), the same controller law
(:meth:`Controller.step_rows`) and the same metrics (:class:`~robot_vib_ctrl.metrics.TrackingFold`
folded tick by tick, nothing stored).  What differs is where the dynamics are computed: the
compiled chain terms of :mod:`~robot_vib_ctrl.core.model.chain` (tested against Pinocchio to 1e-12)
for all rows at once, instead of one Pinocchio call per row and stage.

The batch keeps the firmware's RUNNING path.  A row that leaves it (a strict limit rejecting a
command starts a stop: ramp, brakes, FAULT) is taken out of the batch and run again alone by
:func:`~.closed_loop.simulate`, so its result is the single run's.  A row
whose state or command turns non-finite is a divergence, with its time, as the single run
reports it (``FloatingPointError``).
"""

from collections import deque
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from ...metrics import TrackingFold
from ..config.params import section
from ..config.scenario import SECTIONS
from ..control.controllers import controller_class
from ..control.reference import make_reference
from ..model.chain import aba_batch, chain_params, fk_batch, mass_matrix_inverse_batch, rnea_batch
from ..model.regressors import PhysicalGamma
from ..robot.inner_loops import make_inner_loop
from ..robot.integrator import lu_factor_rows, lu_solve_rows, rosenbrock2_W_rows
from ..robot.plant import ROSENBROCK2_GAMMA, rosenbrock2_step
from ..robot.sim import SimRobot
from ..robot.supervisor import LimitPolicy, Limits, rate_limit, shape, violates
from ..robot.vibration import BaseVibration
from .closed_loop import run_settings, simulate
from .results import command_limit_of, held_at, metrics_record, run_metrics
from .scenario import scenario_controller

FloatArray = NDArray[np.float64]


class BatchRobot:
    """
    N black-box robots of one ``sim_robot`` section, one per seed, on the RUNNING path.

    Parameters
    ----------
    params : mapping
        The ``sim_robot`` section.
    period : float
        Control period [s], a multiple of ``physics_dt``.
    seeds : sequence of int
        One robot per seed (``sim_robot.seed`` of its row).
    delay_periods : int
        Transport delay of the commands, in periods (as :class:`RobotInterface`).

    """

    def __init__(self, params: Mapping[str, Any], period: float, seeds: Sequence[int],
                 delay_periods: int = 0):
        sims = [SimRobot(params, seed=int(s)) for s in seeds]
        s0 = sims[0]
        self.rows, self.n, self.joints = len(sims), s0.n, tuple(s0.joints)
        self.period, self.h = float(period), s0.physics_dt
        self.substeps = s0.n_substeps(self.period)
        self.P = chain_params(s0.robot.desc)
        n = self.n
        zeros = np.zeros((self.rows, n))
        self.inner = make_inner_loop(section(params, 'inner_loop'), n,
                                     lambda Q: rnea_batch(self.P, Q, np.zeros(Q.shape),
                                                          np.zeros(Q.shape)))
        self.friction = s0.plant.friction
        self.lin = s0.plant.lin                  # the loop's, with the friction's slope
        self.gamma = s0.gamma
        self.physical = isinstance(self.gamma, PhysicalGamma)   # xi enters as gravity g - xi
        self.vibration = BaseVibration.stack([s.vibration for s in sims])
        self.noise_std = s0.noise_std
        self._tracker = [s._tracker_rng for s in sims]
        self.limits = Limits.from_mapping(params.get('limits'), n)
        self.Y = np.stack([s.y for s in sims])
        self.Y0 = self.Y.copy()
        self.applied = zeros.copy()            # command the hidden loops hold
        self.acc = zeros.copy()                # its change per second in the last period
        self.limited = np.zeros(self.rows, int)   # periods the limits changed the command
        self._queue: deque = deque([zeros.copy()] * int(delay_periods))
        self.steps = 0
        self._no_K_v = np.zeros((n, n))
        self._W_lu = None

    @property
    def t(self) -> float:
        """Simulation time of the robots' state [s]."""
        return self.steps * self.h

    def measure(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """
        Read the joint states and the trackers.

        Returns
        -------
        Q, QD : ndarray, shape (N, n)
            Joint positions [rad] and velocities [rad/s].
        X : ndarray, shape (N, 3)
            Tracker readings [m] (with each row's own noise).

        """
        n = self.n
        Q, QD = self.Y[:, :n].copy(), self.Y[:, n:2 * n].copy()
        X = fk_batch(self.P, Q)
        if self.noise_std:
            X += np.array([self.noise_std * g.standard_normal(3) for g in self._tracker])
        return Q, QD, X

    def command(self, U: FloatArray) -> FloatArray:
        """
        Take the commands answering the last measurement; return the rows a strict limit stops.

        The command held in this period is the one ``delay_periods`` periods old, through the
        firmware's limits.

        Returns
        -------
        ndarray of bool, shape (N,)
            Rows whose command a strict limit rejects (they leave the batch).

        """
        self._queue.append(np.array(U, dtype=float))
        target = self._queue.popleft()
        before = self.applied
        if self.limits.policy is LimitPolicy.SHAPE:
            self.applied = shape(target, self.applied, self.limits, self.period)
            if self.applied is not target:
                self.limited += np.any(self.applied != target, axis=1)
            stopped = np.zeros(self.rows, bool)
        else:
            if self.limits.rate_limiter:
                u = rate_limit(target, self.applied, self.acc, self.limits, self.period)
                self.limited += np.any(u != target, axis=1)
                target = u
            stopped = violates(target, self.applied, self.limits, self.period, self.acc)
            self.applied = np.where(stopped[:, None], 0.0, target)
        if self.limits.needs_acceleration:
            self.acc = (self.applied - before) / self.period
        return stopped

    def advance(self) -> None:
        """Integrate one control period with the held commands (the W of its start)."""
        n, h = self.n, self.h
        Minv = mass_matrix_inverse_batch(self.P, np.ascontiguousarray(self.Y[:, :n]))
        L = self.lin
        W = rosenbrock2_W_rows(Minv, L.dtau_dq, L.dtau_dqd, L.dtau_ds, L.dtau_du, L.dsdot_dq,
                               L.dsdot_ds, L.dsdot_du, self._no_K_v, ROSENBROCK2_GAMMA * h)
        self._W_lu = lu_factor_rows(W)
        U = self.applied
        for _ in range(self.substeps):
            self.Y = rosenbrock2_step(lambda tt, yy: self.rate(tt, yy, U), self._solve,
                                      self.steps * h, self.Y, h)
            self.steps += 1

    def _solve(self, b: FloatArray) -> FloatArray:
        return lu_solve_rows(*self._W_lu, b)

    def rate(self, t: float, Y: FloatArray, U: FloatArray) -> FloatArray:
        """
        Return the right-hand side of (1) with the hidden loop, for every row.

        Parameters
        ----------
        t : float
            Time [s] (gives each row's xi(t)).
        Y : ndarray, shape (N, 2n + n_s)
            Plant states ``[q, qd, s]``.
        U : ndarray, shape (N, n)
            Held commands [rad/s].

        Returns
        -------
        ndarray, shape (N, 2n + n_s)
            ``[qd, qdd, sdot]`` per row.

        """
        n = self.n
        Q, QD, S = (np.ascontiguousarray(Y[:, :n]), np.ascontiguousarray(Y[:, n:2 * n]),
                    Y[:, 2 * n:])
        tau = self.inner.torque(Q, QD, S, U)
        if self.friction is not None:
            tau = tau + self.friction.torque(QD)
        XI = self.vibration.xi(t)
        if self.physical:
            G = self.P.gravity - XI
        else:
            tau = tau + self.gamma.times_rows(Q, XI)
            G = np.broadcast_to(self.P.gravity, XI.shape).copy()
        out = np.empty_like(Y)
        out[:, :n] = QD
        out[:, n:2 * n] = aba_batch(self.P, Q, QD, np.ascontiguousarray(tau), G)
        out[:, 2 * n:] = self.inner.state_rate(Q, QD, S, U)
        return out

    def reset_rows(self, rows: FloatArray) -> None:
        """Put rows that left the batch back to their initial state (they are not used)."""
        self.Y[rows] = self.Y0[rows]
        self.applied[rows] = 0.0
        self.acc[rows] = 0.0
        for u in self._queue:
            u[rows] = 0.0


@dataclass
class BatchResult:
    """
    The outcome of :func:`simulate_batch`, one entry per seed.

    Attributes
    ----------
    seeds : list of int
    metrics : list of dict or None
        :func:`~.results.run_metrics` of each row (None if it diverged).
    diverged : list of str or None
        Why a row diverged (as the single run words it: ``'... at t=1.2340 s'``), else None.
    t_diverged : list of float or None
        When [s].
    single : list of bool
        True for rows run again alone (they left the batch's RUNNING path).
    kept : dict
        Signal -> ndarray (N, K, ...) at the recorded ticks, for the signals asked for
        (``t`` (K,) with them).

    """

    seeds: list
    metrics: list
    diverged: list
    t_diverged: list
    single: list
    kept: dict = field(default_factory=dict)


#: recorded ticks folded into the metrics at once (one fold per tick would cost more than a row)
FOLD_CHUNK = 256
#: signals :func:`simulate_batch` can keep at the recorded ticks
KEEPABLE = ('x_tilde', 'qd_c', 'q')


def simulate_batch(scenario: Mapping[str, Mapping[str, Any]], seeds: Sequence[int], *,
                   keep: Sequence[str] = (),
                   progress: Callable[[float, float], None] | None = None) -> BatchResult:
    """
    Run a loaded scenario (sampled mode) under each seed, all rows at once.

    Parameters
    ----------
    scenario : mapping
        Sections ``sim_robot``, ``controller``, ``reference``, ``run`` (``run.mode`` sampled).
    seeds : sequence of int
        ``sim_robot.seed`` of each row (at least one).
    keep : sequence of str, optional
        Signals to keep at the recorded ticks (:data:`KEEPABLE`); none by default.
    progress : callable, optional
        ``progress(t_sim, duration)``, about 100 times.

    Returns
    -------
    BatchResult

    """
    settings = run_settings(scenario.get('run', {}))
    seeds = _checked(seeds, keep)
    if settings['mode'] != 'sampled':
        raise ValueError('batched rollouts run the sampled mode (run.mode sampled), as over '
                         'ROS; run.mode continuous runs one by one with simulate()')
    if not firmware_batchable(scenario['sim_robot']):
        raise ValueError('command loss (sim_robot.command_loss) has no batched form: '
                         'simulate_rows runs it seed by seed')
    ctrl = scenario_controller(scenario)
    ref = make_reference(scenario.get('reference', {}))
    T = 1.0 / settings['control_rate']
    robot = BatchRobot(scenario['sim_robot'], T, seeds, settings['delay_periods'])
    if tuple(ctrl.joints) != robot.joints:
        raise ValueError(f'controller joints {ctrl.joints} do not match the robot joints')
    R, n = robot.rows, robot.n
    N = int(round(settings['duration'] / T))
    every = max(1, int(round(settings['control_rate'] / settings['record_rate'])))
    t_end = (N // every) * every * robot.substeps * robot.h
    fold = TrackingFold(t_end, R, n, command_limit_of(scenario))
    C0 = ctrl.initial_state()
    C = np.tile(C0, (R, 1))
    C_rec = C.copy()
    t_rec: list[float] = []
    kept: dict[str, list] = {k: [] for k in keep}
    chunk: list = []                           # recorded ticks not folded yet
    alive = np.ones(R, bool)
    single = np.zeros(R, bool)
    why: list = [None] * R
    t_div: list = [None] * R
    report = max(1, N // 100)

    def drop(rows, reason: str, t: float) -> None:
        for b in np.flatnonzero(rows & alive):
            why[b], t_div[b] = f'{reason} at t={t:.4f} s', t
        alive[rows] = False

    for k in range(N + 1):
        t = robot.t
        Q, QD, X = robot.measure()
        bad = ~(np.all(np.isfinite(Q), axis=1) & np.all(np.isfinite(QD), axis=1))
        if np.any(bad & alive):
            drop(bad, 'the closed loop diverged: non-finite joint state', t)
        _mask_rows(~alive, Q, QD, X, robot, C, C0)
        x_des, xd_des = ref(t)
        U, C_next = ctrl.step_rows(T, Q, QD, X, x_des, xd_des, C)
        bad = ~np.all(np.isfinite(U), axis=1)
        if np.any(bad & alive):
            drop(bad, 'controller produced a non-finite command', t)
        U[~alive] = 0.0
        if k % every == 0:
            chunk.append((t, X - x_des, U))
            if len(chunk) == FOLD_CHUNK or k + every > N:
                fold.add(np.array([c[0] for c in chunk]), np.stack([c[1] for c in chunk]),
                         np.stack([c[2] for c in chunk]))
                chunk.clear()
            C_rec = C.copy()
            t_rec.append(t)
            for name in keep:
                kept[name].append({'x_tilde': X - x_des, 'qd_c': U, 'q': Q}[name].copy())
        if k == N:
            break
        stopped = robot.command(U) & alive
        if np.any(stopped):
            single |= stopped
            alive[stopped] = False
        robot.advance()
        C = C_next
        if progress and k % report == 0:
            progress(robot.t, settings['duration'])

    labels = ctrl.labels()
    offsets = np.cumsum([0] + [size for _, size in labels])
    step = fold.cmd_step if len(t_rec) > 1 else None
    period = float(np.median(np.diff(t_rec))) if len(t_rec) > 1 else None
    metrics: list = []
    for b, seed in enumerate(seeds):
        config = {sec: dict(scenario.get(sec) or {}) for sec in SECTIONS}
        config['sim_robot']['seed'] = seed
        if single[b]:
            metrics.append(None)
            continue
        if why[b] is not None:
            metrics.append(None)
            continue
        final = {label: C_rec[b, offsets[i]:offsets[i + 1]]
                 for i, (label, _) in enumerate(labels)}
        metrics.append(metrics_record(fold.result(b), fold.samples, 0,
                                      None if step is None else step[b], period, final, [],
                                      config, limited_s=float(robot.limited[b] * T)))
    out = {name: np.stack(v, axis=1) for name, v in kept.items()}
    if keep:
        out['t'] = np.array(t_rec)
    for b in np.flatnonzero(single):            # left the RUNNING path: the single run's result
        r, metrics[b], why[b], t_div[b] = _run_alone(scenario, seeds[b])
        for name in keep:
            out[name][b] = np.nan if r is None else _signals(r, [name], out['t'])[name]
    return BatchResult(seeds, metrics, why, t_div, single.tolist(), out)


def _run_alone(scenario: Mapping[str, Mapping[str, Any]], seed: int):
    """
    Run one seed through the single-run path.

    Returns
    -------
    tuple
        ``(result, metrics, divergence message, divergence time)``: the result and its
        metrics, or ``None, None`` and the message and time of the divergence.

    """
    try:
        r = simulate(scenario, seed=seed)
    except FloatingPointError as exc:
        return None, None, str(exc), _time_of(str(exc))
    return r, run_metrics(r), None, None


def _checked(seeds: Sequence[int], keep: Sequence[str]) -> list[int]:
    """Return the seeds as ints; ValueError for none, or for a signal that cannot be kept."""
    unknown = set(keep) - set(KEEPABLE)
    if unknown:
        raise ValueError(f'cannot keep {sorted(unknown)}: one of {KEEPABLE}')
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError('a batch needs at least one seed')
    return seeds


def _signals(r, keep: Sequence[str], t: FloatArray | None) -> dict[str, FloatArray]:
    """Return the kept signals of a single run at the times ``t`` (zero-order hold)."""
    if not keep:
        return {}
    t = r.t if t is None else t
    src = {'x_tilde': (r.t, r.x_tilde), 'q': (r.t, r.q), 'qd_c': (r.t_cmd, r.qd_c)}
    return {name: held_at(t, *src[name]) for name in keep}


def simulate_rows(scenario: Mapping[str, Mapping[str, Any]], seeds: Sequence[int], *,
                  keep: Sequence[str] = (),
                  progress: Callable[[float, float], None] | None = None) -> BatchResult:
    """
    Run a scenario under each seed: :func:`simulate_batch` in the sampled mode, else one by one.

    The continuous mode (the paper's reference) has no batched form, nor has a controller
    plugin (it has its own state): each seed runs through :func:`~.closed_loop.simulate`, with
    the same result record, so a study treats them alike.  Parameters and result as
    :func:`simulate_batch`.
    """
    settings = run_settings(scenario.get('run', {}))
    batchable = (getattr(controller_class(scenario['controller']), 'batchable', True)
                 and firmware_batchable(scenario['sim_robot']))
    if settings['mode'] == 'sampled' and batchable:
        return simulate_batch(scenario, seeds, keep=keep, progress=progress)
    seeds = _checked(seeds, keep)
    metrics, why, t_div, runs = [], [], [], []
    for i, seed in enumerate(seeds):
        r, m, message, t = _run_alone(scenario, seed)
        runs.append(r), metrics.append(m), why.append(message), t_div.append(t)
        if progress:
            progress(settings['duration'] * (i + 1) / len(seeds), settings['duration'])
    out: dict = {}
    done = [r for r in runs if r is not None]
    if keep and done:
        t = done[0].t
        sig = [_signals(r, keep, t) if r is not None else None for r in runs]
        ref = next(s for s in sig if s is not None)
        out = {name: np.stack([s[name] if s is not None else np.full_like(ref[name], np.nan)
                               for s in sig]) for name in keep}
        out['t'] = t
    return BatchResult(seeds, metrics, why, t_div, [True] * len(seeds), out)


def firmware_batchable(params: Mapping[str, Any]) -> bool:
    """
    Tell whether the batch can run the robot's firmware as the single run does.

    The batch has the firmware's RUNNING path (its limits, the rate limiter; a row a strict
    limit stops leaves the batch and runs alone, stop and fault included).  Command loss,
    drawn per row, runs seed by seed instead (without it an offline loop answers every
    cycle, so a lost-command limit never acts).
    """
    return not float(params.get('command_loss') or 0.0)


def _mask_rows(dead, Q, QD, X, robot: BatchRobot, C, C0) -> None:
    """Give rows out of the batch harmless inputs (their results are not used)."""
    if not np.any(dead):
        return
    robot.reset_rows(dead)
    n = robot.n
    Q[dead], QD[dead] = robot.Y0[dead, :n], robot.Y0[dead, n:2 * n]
    X[dead] = fk_batch(robot.P, np.ascontiguousarray(Q[dead]))
    C[dead] = C0


def _time_of(message: str) -> float | None:
    """Return the t of a single run's divergence message (``... at t=1.2340 s``)."""
    i = message.rfind('t=')
    try:
        return float(message[i + 2:].split()[0]) if i >= 0 else None
    except ValueError:
        return None
