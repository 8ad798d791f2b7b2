"""
Per-case statistics of a study: mean, standard deviation, a 95 % interval, min, max, divergences.

The interval is Student's t interval of the mean over the seeds that did not diverge,
``mean +- t_{0.975, n-1} s / sqrt(n)`` (s the sample standard deviation, ddof 1): it assumes
the metric's spread over seeds is roughly normal, which the box plots let a reader check.
Diverged runs have no metrics; they are counted, not averaged.
"""

import math
from typing import Any

import numpy as np
from scipy import stats

from .engine import SCALARS

CI_METHOD = ("Student's t interval of the mean over the seeds that did not diverge, 95 %: "
             'mean +- t(0.975, n-1) s/sqrt(n), s with ddof 1')


def describe(values) -> dict[str, Any]:
    """
    Return n, mean, std, the 95 % interval, min and max of finite values.

    Parameters
    ----------
    values : sequence of float
        One metric over seeds (NaN: diverged, left out).

    Returns
    -------
    dict
        ``n``, ``mean``, ``std``, ``ci95`` ([low, high]; NaN below two values), ``min``,
        ``max``.

    """
    v = np.asarray([x for x in values if x is not None and np.isfinite(x)], float)
    n = len(v)
    if not n:
        nan = float('nan')
        return {'n': 0, 'mean': nan, 'std': nan, 'ci95': [nan, nan], 'min': nan, 'max': nan}
    mean = float(v.mean())
    std = float(v.std(ddof=1)) if n > 1 else float('nan')
    half = float(stats.t.ppf(0.975, n - 1) * std / math.sqrt(n)) if n > 1 else float('nan')
    return {'n': n, 'mean': mean, 'std': std, 'ci95': [mean - half, mean + half],
            'min': float(v.min()), 'max': float(v.max())}


def summarize(rows: list[dict[str, Any]], case_ids: list[str]) -> dict[str, Any]:
    """
    Return the statistics of every case and scalar metric (:data:`SCALARS`).

    Parameters
    ----------
    rows : list of dict
        The study's rows.
    case_ids : list of str
        The cases, in spec order.

    Returns
    -------
    dict
        ``method`` and ``cases``: case -> ``runs``, ``diverged``, ``run_alone`` and metric ->
        :func:`describe`.

    """
    out: dict[str, Any] = {'method': CI_METHOD, 'metrics': SCALARS, 'cases': {}}
    for cid in case_ids:
        mine = [r for r in rows if r['case'] == cid]
        case = {'runs': len(mine), 'diverged': sum(bool(r['diverged']) for r in mine),
                'run_alone': sum(bool(r.get('run_alone')) for r in mine)}
        for name in SCALARS:
            case[name] = describe([r.get(name) for r in mine if not r['diverged']])
        out['cases'][cid] = case
    return out


def markdown(summary: dict[str, Any], metrics=('steady_max_err', 'mean_sq_err_steady',
                                                 'peak_cmd', 'cmd_limited_s',
                                                 'firmware_limited_s', 'firmware_faults')) -> str:
    """Return the summary as Markdown tables, one per metric."""
    lines = []
    for name in metrics:
        lines += [f'### {name}: {SCALARS[name]}', '',
                  '| case | runs | diverged | mean | std | 95 % CI | min | max |',
                  '|---|---|---|---|---|---|---|---|']
        for cid, case in summary['cases'].items():
            d = case[name]
            lo, hi = d['ci95']
            lines.append(f'| {cid} | {case["runs"]} | {case["diverged"]} | {_g(d["mean"])} | '
                         f'{_g(d["std"])} | [{_g(lo)}, {_g(hi)}] | {_g(d["min"])} | '
                         f'{_g(d["max"])} |')
        lines.append('')
    lines.append(f'Interval: {summary["method"]}.')
    return '\n'.join(lines) + '\n'


def _g(x: float) -> str:
    return 'n/a' if x is None or not np.isfinite(x) else f'{x:.4g}'
