"""
Command freshness of a realtime robot, tick by tick: the statistics and their one summary.

:class:`TickStats` collects, per measured tick, the simulation time of the state published,
whether a fresh command (received since the previous tick) was there, the age of the held
command and the wall time since the previous measured tick; it hands them out in batches
(``/sim_robot/tick_stats``) and summarises them with :func:`tick_stats_metrics`, the function
the analysis of a recorded run calls too, so both give the same numbers.
"""

from typing import Any

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: segments of a /sim_robot/tick_stats batch, one value per measured tick each
LABELS = ('t', 'fresh', 'command_age', 'tick_interval')


def percentiles(values, qs=(50, 99)) -> dict[str, float | None]:
    """``{'p50': ..., 'p99': ..., 'max': ...}`` of a sequence (None when empty)."""
    if len(values) == 0:
        return {f'p{q}': None for q in qs} | {'max': None}
    a = np.asarray(values, dtype=float)
    return {f'p{q}': float(np.percentile(a, q)) for q in qs} | {'max': float(a.max())}


def tick_stats_metrics(t: FloatArray, fresh: FloatArray, command_age: FloatArray,
                       tick_interval: FloatArray) -> dict[str, Any]:
    """
    Realtime command freshness from per-tick statistics.

    Parameters
    ----------
    t : ndarray, shape (M,)
        Simulation time of each measured tick [s]; the control period T is the median spacing
        (rounded to 1 ns).
    fresh : ndarray, shape (M,)
        1 if a command arrived since the previous tick, else 0.
    command_age : ndarray, shape (M,)
        Wall time since the held command was received [s].
    tick_interval : ndarray, shape (M,)
        Wall time since the previous measured tick [s] (NaN for the first one).

    Returns
    -------
    dict
        ``measured_ticks``, ``fresh_ratio``, ``command_age_s`` and ``tick_interval_error_s``
        (|interval - T|) as {p50, p99, max}, ``late_ticks`` (interval > 1.5 T) and
        ``period_late_ticks`` (interval > 2 T: the tick came more than a period late).

    """
    if not len(t) == len(fresh) == len(command_age) == len(tick_interval):
        raise ValueError(f'tick statistics of different lengths: t {len(t)}, fresh '
                         f'{len(fresh)}, command_age {len(command_age)}, tick_interval '
                         f'{len(tick_interval)}')
    spacing = np.diff(np.round(np.asarray(t, dtype=float) * 1e9))
    period = float(np.median(spacing)) / 1e9 if len(spacing) else np.nan
    dt = np.asarray(tick_interval, dtype=float)
    dt = dt[np.isfinite(dt)] if len(spacing) else dt[:0]     # one tick: T unknown
    return {
        'measured_ticks': len(fresh),
        'fresh_ratio': float(np.mean(fresh)) if len(fresh) else None,
        'command_age_s': percentiles(command_age),
        'tick_interval_error_s': percentiles(np.abs(dt - period)),
        'late_ticks': int(np.sum(dt > 1.5 * period)),
        'period_late_ticks': int(np.sum(dt > 2.0 * period)),
    }


class TickStats:
    """
    Per-tick freshness of the commands a realtime robot holds (no clock, no ROS).

    Parameters
    ----------
    batch : int
        Ticks per batch of :meth:`batch`.

    """

    def __init__(self, batch: int = 100):
        self.batch_size = int(batch)
        self._t: list[float] = []
        self._fresh: list[float] = []
        self._age: list[float] = []
        self._interval: list[float] = []
        self._last_wall: float | None = None
        self._sent = 0

    def __len__(self) -> int:
        return len(self._t)

    def record(self, wall: float, t: float, fresh: bool, age: float) -> None:
        """
        Record one measured tick.

        At wall time ``wall`` [s] the robot published the state of simulation time ``t`` [s];
        ``fresh``: a command came since the previous tick; ``age``: wall time since the held
        command was received [s].
        """
        self._interval.append(np.nan if self._last_wall is None else wall - self._last_wall)
        self._last_wall = wall
        self._t.append(t)
        self._fresh.append(1.0 if fresh else 0.0)
        self._age.append(age)

    def batch(self, final: bool = False) -> list[tuple[str, FloatArray]] | None:
        """
        Hand out the ticks not handed out yet as labelled segments (:data:`LABELS`).

        Once ``batch_size`` of them are there (or any with ``final``); else None.
        """
        i, j = self._sent, len(self._t)
        if j == i or (j - i < self.batch_size and not final):
            return None
        self._sent = j
        return [(label, np.asarray(values[i:j], dtype=float)) for label, values in
                zip(LABELS, (self._t, self._fresh, self._age, self._interval), strict=True)]

    @property
    def pending(self) -> int:
        """Ticks recorded but not handed out by :meth:`batch`."""
        return len(self._t) - self._sent

    def summary(self) -> dict[str, Any]:
        """:func:`tick_stats_metrics` of every recorded tick."""
        return tick_stats_metrics(self._t, self._fresh, self._age, self._interval)
