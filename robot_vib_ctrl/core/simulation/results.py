"""
The results of a run, one container whatever made them, and their one metrics function.

:func:`robot_vib_ctrl.core.simulation.closed_loop.simulate` returns a :class:`RunData`;
:func:`robot_vib_ctrl.analysis.runs.load_run` reads one from a run file (offline or over ROS).
:func:`run_metrics` computes what ``robot_vib_ctrl run``, ``robot_vib_ctrl ros`` and
``robot_vib_ctrl report`` print, so the three agree.
"""

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ...metrics import tracking_metrics
from ..config.schema import Section
from ..robot.tick_stats import tick_stats_metrics

FloatArray = NDArray[np.float64]


@dataclass
class RunData:
    """
    Signals of one run.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times: the joint-state stamps [s].
    q, qd, effort : ndarray, shape (N, n)
        Joint positions [rad], velocities [rad/s], the effort sensor's readings [N m] (shape
        (N, 0) without an effort sensor).
    x, x_des, xd_des : ndarray, shape (N, 3)
        Tracker reading [m], reference [m] and its velocity [m/s] at ``t`` (NaN where a
        recorded sample is missing).
    t_cmd : ndarray, shape (M,)
        Times of the commands [s]: the stamps of the states they answer.
    qd_c : ndarray, shape (M, n)
        The commands the controller published [rad/s].
    x_true : ndarray, shape (N, 3), or None
        Ground truth of x (None when the run holds none).
    t_xi, xi : ndarray, shape (K,) and (K, 3), or None
        Ground-truth base acceleration (33) [m/s^2].
    t_est : ndarray, shape (L,), or None
        Times of the estimates.
    estimates : dict
        Segment label -> (L, size) estimates of the controller, in the order of ``labels``.
    labels : list of (str, int)
        The estimate segments, as :meth:`Controller.labels` gives them.
    joints : list of str
        Joint names, the order of q, qd and qd_c.
    label : str
        Name of the run in figures and tables.
    path : Path or None
        The run file (None for a run in memory).
    config : dict
        The run's configuration, section -> mapping.
    missing : list of str
        What a run file lacks (ground truth, estimates...).
    tick_stats : dict
        Realtime runs: segment -> (M,) per-tick freshness (``/sim_robot/tick_stats``).
    modes : list of (float, str)
        The robot mode at t = 0 and at each change (``/sim_robot/robot_mode``).
    info : dict
        Offline runs: the settings used and the firmware's counters.

    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    effort: FloatArray
    x: FloatArray
    x_des: FloatArray
    xd_des: FloatArray
    t_cmd: FloatArray
    qd_c: FloatArray
    x_true: FloatArray | None = None
    t_xi: FloatArray | None = None
    xi: FloatArray | None = None
    t_est: FloatArray | None = None
    estimates: dict = field(default_factory=dict)
    labels: list = field(default_factory=list)
    joints: list = field(default_factory=list)
    label: str = 'run'
    path: Path | None = None
    config: dict = field(default_factory=dict)
    missing: list = field(default_factory=list)
    tick_stats: dict = field(default_factory=dict)
    modes: list = field(default_factory=list)
    info: dict = field(default_factory=dict)

    @property
    def x_tilde(self) -> FloatArray:
        """Task-space error x - x_des, (N, 3) [m]."""
        return self.x - self.x_des

    @property
    def c(self) -> FloatArray:
        """The estimates as the controller's flat state, (L, dim), in the order of labels."""
        if not self.labels:
            return np.zeros((0 if self.t_est is None else len(self.t_est), 0))
        return np.hstack([self.estimates[label] for label, _ in self.labels])


def held_at(t: FloatArray, t_src: FloatArray, v: FloatArray) -> FloatArray:
    """Return zero-order-hold samples of ``v(t_src)`` at times ``t`` (the first before it)."""
    idx = np.clip(np.searchsorted(t_src, t + 1e-12, side='right') - 1, 0, len(t_src) - 1)
    return v[idx]


def command_limit_of(config: dict) -> float:
    """Return the controller's command limit of a run's configuration [rad/s] (0: none)."""
    return float((config.get('controller') or {}).get('command_limit') or 0.0)


def run_metrics(r: RunData) -> dict[str, Any]:
    """
    Return the metrics of a run: what ``run``, ``ros`` and ``report`` print.

    Those of :func:`robot_vib_ctrl.metrics.tracking_metrics` (Sec. V.1) over the samples
    where x and x_des are both there, then ``samples``, ``missing_samples``, ``max_cmd_step``
    (max |qd_c(k) - qd_c(k-1)| per joint), ``control_period`` (median command spacing), the
    final estimates, what the run lacks, the run settings (``mode``, ``physics_rate``,
    ``control_rate``, ``delay_periods``, ``seed``) and, for a realtime run, those of
    :func:`robot_vib_ctrl.core.robot.tick_stats.tick_stats_metrics`.
    """
    ok = np.all(np.isfinite(r.x_tilde), axis=1)
    m = tracking_metrics(r.t[ok], r.x_tilde[ok], held_at(r.t[ok], r.t_cmd, r.qd_c),
                         command_limit_of(r.config))
    step = (np.abs(np.diff(r.qd_c, axis=0)).max(axis=0) if len(r.t_cmd) > 1 else None)
    period = float(np.median(np.diff(r.t_cmd))) if len(r.t_cmd) > 1 else None
    firmware = r.info.get('firmware') or {}
    limited, rate = firmware.get('limited_periods'), _settings(r.config).get('control_rate')
    m = metrics_record(m, int(ok.sum()), int((~ok).sum()), step, period,
                       {k: v[-1] for k, v in r.estimates.items() if len(v)}, r.missing, r.config,
                       limited_s=(None if limited is None or rate is None
                                  else float(limited) / float(rate)),
                       faults=firmware.get('faults'))
    if r.tick_stats:
        s = r.tick_stats
        m.update(tick_stats_metrics(s['t'], s['fresh'], s['command_age'], s['tick_interval']))
    return m


def metrics_record(tracking: dict[str, Any], samples: int, missing_samples: int,
                   max_cmd_step: FloatArray | None, control_period: float | None,
                   final: dict[str, FloatArray], missing, config: dict, *,
                   limited_s: float | None = None,
                   faults: list[str] | None = None) -> dict[str, Any]:
    """
    Return the record :func:`run_metrics` prints, from its parts (the batched rollouts too).

    Parameters
    ----------
    tracking : dict
        :func:`robot_vib_ctrl.metrics.tracking_metrics` of the run.
    samples, missing_samples : int
        Samples used, and samples without x or x_des.
    max_cmd_step : ndarray, shape (n,), or None
        max |qd_c(k) - qd_c(k-1)| per joint [rad/s] (None: fewer than two commands).
    control_period : float or None
        Median command spacing [s].
    final : dict
        Estimate label -> its last value.
    missing : list of str
        What the run lacks.
    config : dict
        The run's configuration (gives the run settings).
    limited_s : float, optional
        Time the firmware's limits changed the held command (shaped, rate-limited) [s], as
        ``firmware_limited_s`` (offline runs; a ROS recording does not carry it).
    faults : list of str, optional
        The firmware's faults (reflexes, stops), as ``firmware_faults``.

    Returns
    -------
    dict

    """
    m = dict(tracking)
    m['samples'], m['missing_samples'] = samples, missing_samples
    if max_cmd_step is not None:
        m['max_cmd_step'] = np.asarray(max_cmd_step).tolist()
        m['control_period'] = control_period
    m['final_estimates'] = {k: np.asarray(v).tolist() for k, v in final.items()}
    if 'Theta_hat' in final:
        m['final_estimates']['|Theta_hat|'] = float(np.linalg.norm(final['Theta_hat']))
    m['missing'] = list(missing)
    if limited_s is not None:
        m['firmware_limited_s'] = limited_s
        m['firmware_faults'] = list(faults or [])
    m.update(_settings(config))
    return m


def _settings(config: dict) -> dict[str, Any]:
    """Return the run settings of a configuration (none for a file without one)."""
    if 'run' not in config or 'sim_robot' not in config:
        return {}
    run, sim = Section('run'), Section('sim_robot')
    mode = run.get(config['run'], 'mode')
    physics_rate = 1.0 / sim.scalar(config['sim_robot'], 'physics_dt')
    return {'mode': mode, 'physics_rate': physics_rate,
            'control_rate': (physics_rate if mode == 'continuous'
                             else run.scalar(config['run'], 'control_rate')),
            'delay_periods': int(run.get(config['run'], 'delay_periods')),
            'seed': int(sim.get(config['sim_robot'], 'seed'))}
