"""
Metrics of a run, as pure functions of its sampled signals (no ROS, no files).

The same functions serve the offline closed loop (in-memory arrays) and recordings read back
from MCAP, so a number printed after a run and one computed from its file agree.
"""

from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

TRANSIENT_S = 2.0     # "t <= 2 s" of Sec. V.1
STEADY_S = 10.0       # "the last 10 s"
SKIP_S = 0.01         # command peaks "after the first 10 ms"


class TrackingFold:
    """
    The metrics of :func:`tracking_metrics`, folded over samples as they come, for R runs.

    One implementation for a run in memory (all its samples in one :meth:`add`) and for the
    batched rollouts (one :meth:`add` per recorded tick, R runs side by side, nothing stored).
    Besides the Sec. V.1 metrics it keeps ``max_cmd_step`` (max |qd_c(k) - qd_c(k-1)| over the
    samples) and the last sample.

    Parameters
    ----------
    t_end : float
        Time of the last sample [s] (the steady window is the last 10 s before it).
    rows : int
        Number of runs R.
    n : int
        Number of joints.
    command_limit : float
        The controller's command limit [rad/s] (0: none): the samples at it are counted.

    """

    def __init__(self, t_end: float, rows: int, n: int, command_limit: float = 0.0):
        self.t_end, self.rows = float(t_end), rows
        self.limit = float(command_limit)
        self.limited = np.zeros(rows, int)        # samples with max_i |qd_ci| at the limit
        self.limited_until = np.full(rows, np.nan)   # the last of them [s]
        self.t0 = None
        self.steady_from = self.t_end - STEADY_S
        self.long_enough = self.t_end >= STEADY_S
        neg = lambda *s: np.full(s, -np.inf)  # noqa: E731
        self.err_tr, self.err_st = neg(rows, 3), neg(rows, 3)
        self.cmd, self.cmd10, self.cmd_step = neg(rows, n), neg(rows, n), neg(rows, n)
        self.cmd_st = neg(rows, n)
        self.sq_area = np.zeros(rows)             # trapezoid sum of |x~|^2 over the window
        self.sq_first: FloatArray | None = None   # |x~|^2 of the window's first sample
        self.t_first = self.t_last = None         # window's first sample, last sample [s]
        self.samples = 0
        self._prev_sq: FloatArray | None = None
        self._prev_t = None
        self._prev_cmd: FloatArray | None = None

    def add(self, t: FloatArray, x_tilde: FloatArray, qd_c: FloatArray) -> None:
        """
        Fold in K more samples of the R runs, in time order.

        Parameters
        ----------
        t : ndarray, shape (K,)
            Sample times [s], after those already added.
        x_tilde : ndarray, shape (K, R, 3)
            Task-space errors [m].
        qd_c : ndarray, shape (K, R, n)
            Commands held at those times [rad/s].

        """
        t = np.asarray(t, dtype=float)
        if not len(t):
            return
        if self.t0 is None:
            self.t0 = float(t[0])
        self.samples += len(t)
        self.t_last = float(t[-1])
        err, cmd = np.abs(x_tilde), np.abs(qd_c)
        if self.limit > 0:
            at = cmd.max(axis=-1) >= self.limit * (1.0 - 1e-9)          # (K, R)
            self.limited += at.sum(axis=0)
            last = np.where(at.any(axis=0), t[len(t) - 1 - np.argmax(at[::-1], axis=0)],
                            np.nan)
            self.limited_until = np.where(np.isnan(last), self.limited_until, last)
        _fold_max(self.err_tr, err, t <= TRANSIENT_S)
        _fold_max(self.cmd, cmd, np.ones(len(t), bool))
        _fold_max(self.cmd10, cmd, t >= SKIP_S)
        steps = qd_c if self._prev_cmd is None else np.concatenate([self._prev_cmd[None], qd_c])
        if len(steps) > 1:
            np.maximum(self.cmd_step, np.abs(np.diff(steps, axis=0)).max(axis=0),
                       out=self.cmd_step)
        self._prev_cmd = qd_c[-1].copy()
        sel = t >= self.steady_from
        if not np.any(sel):
            return
        _fold_max(self.err_st, err, sel)
        _fold_max(self.cmd_st, cmd, sel)
        ts, sq = t[sel], np.sum(x_tilde[sel] ** 2, axis=-1)
        if self.t_first is None:
            self.t_first, self.sq_first = float(ts[0]), sq[0].copy()
        if self._prev_t is not None:
            ts = np.concatenate([[self._prev_t], ts])
            sq = np.concatenate([self._prev_sq[None], sq])
        if len(ts) > 1:
            self.sq_area += np.sum(0.5 * (sq[1:] + sq[:-1]) * np.diff(ts)[:, None], axis=0)
        self._prev_t, self._prev_sq = float(ts[-1]), sq[-1].copy()

    def result(self, row: int = 0) -> dict[str, Any]:
        """Return the metrics of run ``row``, as :func:`tracking_metrics` words them."""
        nan = lambda v: np.where(np.isinf(v), np.nan, v).tolist()  # noqa: E731
        if self.t_first is None:
            mean_sq = float('nan')
        elif self.t_last > self.t_first:
            mean_sq = float(self.sq_area[row] / (self.t_last - self.t_first))
        else:
            mean_sq = float(self.sq_first[row])
        return {
            'duration': self.t_end if self.samples else 0.0,
            'max_err_transient': nan(self.err_tr[row]),
            'max_err_steady': nan(self.err_st[row]) if self.long_enough else None,
            'mean_sq_err_steady': mean_sq if self.long_enough else None,
            'max_cmd': nan(self.cmd[row]),
            'max_cmd_after_10ms': nan(self.cmd10[row]),
            'max_cmd_steady': nan(self.cmd_st[row]) if self.long_enough else None,
            'cmd_limited_s': (float(self.limited[row] * self.sample_period)
                              if self.limit > 0 else None),
            'cmd_limited_until': (float(self.limited_until[row])
                                  if self.limit > 0 else None),
        }

    @property
    def sample_period(self) -> float:
        """Mean spacing of the samples added [s] (0 below two samples)."""
        return ((self.t_last - self.t0) / (self.samples - 1)) if self.samples > 1 else 0.0


def _fold_max(acc: FloatArray, v: FloatArray, sel) -> None:
    """``acc = max(acc, max |v| over the selected samples)``, per run and column."""
    if np.any(sel):
        np.maximum(acc, v[sel].max(axis=0), out=acc)


def tracking_metrics(t: FloatArray, x_tilde: FloatArray, qd_c: FloatArray,
                     command_limit: float = 0.0) -> dict[str, Any]:
    """
    Tracking and effort metrics of Sec. V.1.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times [s].
    x_tilde : ndarray, shape (N, 3)
        Task-space error x - x_des [m].
    qd_c : ndarray, shape (N, n)
        Velocity commands [rad/s].
    command_limit : float
        The controller's command limit [rad/s] (0: none).

    Returns
    -------
    dict
        ``max_err_transient`` (t <= 2 s, per axis), ``max_err_steady`` (last 10 s, per axis),
        ``mean_sq_err_steady`` (E|x~|^2 over the last 10 s, trapezoidal time average),
        ``max_cmd``, ``max_cmd_after_10ms``, ``max_cmd_steady`` (last 10 s; per joint),
        ``duration``; with a command limit, ``cmd_limited_s`` (how long max_i |qd_ci| was at
        it: samples at it x the sample spacing) and ``cmd_limited_until`` (the last such
        sample, NaN if none; else both None).  Vectors as lists (NaN where no sample falls in
        the window).  The steady metrics are None for a run shorter than 10 s (they would be
        the whole run's).

    """
    t = np.asarray(t, dtype=float)
    qd_c = np.asarray(qd_c, dtype=float)
    fold = TrackingFold(float(t[-1]) if len(t) else 0.0, 1, qd_c.shape[-1], command_limit)
    fold.add(t, np.asarray(x_tilde, dtype=float)[:, None], qd_c[:, None])
    return fold.result()


def format_metrics(m: dict[str, Any]) -> str:
    """Human-readable multi-line summary of :func:`tracking_metrics` output (+ rates)."""
    short = f'n/a (the run is shorter than {STEADY_S:g} s)'

    def vec(v, unit):
        return short if v is None else '[' + ', '.join(f'{x:.3e}' for x in v) + f'] {unit}'
    sq = m['mean_sq_err_steady']
    lines = [
        f"duration                      {m['duration']:.3f} s",
        f"max |x~_j|, t <= 2 s          {vec(m['max_err_transient'], 'm')}",
        f"max |x~_j|, last 10 s         {vec(m['max_err_steady'], 'm')}",
        f"E|x~|^2, last 10 s            {short if sq is None else f'{sq:.3e} m^2'}",
        f"max |qd_ci|                   {vec(m['max_cmd'], 'rad/s')}",
        f"max |qd_ci|, t > 10 ms        {vec(m['max_cmd_after_10ms'], 'rad/s')}",
        f"max |qd_ci|, last 10 s        {vec(m.get('max_cmd_steady'), 'rad/s')}",
    ]
    if m.get('cmd_limited_s') is not None:
        until = m['cmd_limited_until']
        lines.append(f"at the command limit          {m['cmd_limited_s']:.3f} s"
                     + ('' if until is None or not np.isfinite(until)
                        else f' (the last time at t = {until:.3f} s)'))
    for key in ('mode', 'physics_rate', 'control_rate', 'delay_periods', 'seed'):
        if key in m:
            lines.append(f'{key:<30}{m[key]}')
    return '\n'.join(lines)
