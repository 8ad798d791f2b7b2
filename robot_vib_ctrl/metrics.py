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


def max_abs(t: FloatArray, v: FloatArray, t_min: float = -np.inf,
            t_max: float = np.inf) -> FloatArray:
    """Per-column max |v| over samples with t_min <= t <= t_max (NaN if none), shape (k,)."""
    sel = (t >= t_min) & (t <= t_max)
    if not np.any(sel):
        return np.full(v.shape[1], np.nan)
    return np.abs(v[sel]).max(axis=0)


def time_mean(t: FloatArray, v: FloatArray) -> float:
    """Time average of a sampled scalar signal (trapezoidal; plain mean for one sample)."""
    if len(t) < 2:
        return float(np.mean(v)) if len(v) else float('nan')
    return float(np.trapezoid(v, t) / (t[-1] - t[0]))


def tracking_metrics(t: FloatArray, x_tilde: FloatArray, qd_c: FloatArray) -> dict[str, Any]:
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

    Returns
    -------
    dict
        ``max_err_transient`` (t <= 2 s, per axis), ``max_err_steady`` (last 10 s, per axis),
        ``mean_sq_err_steady`` (E|x~|^2 over the last 10 s), ``max_cmd``, ``max_cmd_after_10ms``
        (per joint), ``duration``.  Vectors as lists.  The two steady metrics are None for a
        run shorter than 10 s (they would be the whole run's).

    """
    t_end = float(t[-1]) if len(t) else 0.0
    steady = (t >= t_end - STEADY_S)
    long_enough = t_end >= STEADY_S
    return {
        'duration': t_end,
        'max_err_transient': max_abs(t, x_tilde, t_max=TRANSIENT_S).tolist(),
        'max_err_steady': (max_abs(t, x_tilde, t_min=t_end - STEADY_S).tolist()
                           if long_enough else None),
        'mean_sq_err_steady': (time_mean(t[steady], np.sum(x_tilde[steady] ** 2, axis=1))
                               if long_enough else None),
        'max_cmd': max_abs(t, qd_c).tolist(),
        'max_cmd_after_10ms': max_abs(t, qd_c, t_min=SKIP_S).tolist(),
    }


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
    ]
    for key in ('mode', 'physics_rate', 'control_rate', 'delay_periods', 'seed'):
        if key in m:
            lines.append(f'{key:<30}{m[key]}')
    return '\n'.join(lines)
