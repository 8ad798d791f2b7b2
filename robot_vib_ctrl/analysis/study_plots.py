"""
Figures and report of a study.

A metric against each swept parameter with its 95 % band, a box per case, and the controller
types side by side; ``summary.md`` and ``summary.json``.
"""

import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use('Agg')  # noqa: E402 - headless by design (reports, CI)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..study.engine import SCALARS  # noqa: E402
from ..study.summary import describe  # noqa: E402
from .report import file_stem  # noqa: E402

#: the metrics drawn
SHOWN = ('steady_max_err', 'mean_sq_err_steady', 'peak_cmd')
CONTROLLER = 'controller.type'


def _value(row: dict, key: str):
    raw = row.get(f'case.{key}')
    if raw is None and key == CONTROLLER:
        return row.get('controller')          # the scenario's, where the case leaves it
    return None if raw is None else json.loads(raw)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _finite(rows, metric):
    return [r[metric] for r in rows if not r['diverged'] and np.isfinite(r[metric])]


#: a metric axis is logarithmic when its positive values span at least this ratio
LOG_SPAN = 10.0


def _log_if_wide(ax, values) -> None:
    """Make the y axis logarithmic if ``values`` are all > 0 and span >= ``LOG_SPAN``."""
    v = np.asarray([x for x in values if np.isfinite(x)], dtype=float)
    if v.size and v.min() > 0 and v.max() >= LOG_SPAN * v.min():
        ax.set_yscale('log')


def metric_vs_parameter(rows: list[dict[str, Any]], key: str, others: list[str],
                        metric: str):
    """
    Draw the mean of ``metric`` against the swept ``key``, with its 95 % interval as a band.

    One line per combination of the ``others`` swept keys (e.g. each controller type); a case
    that does not set ``key`` (a baseline) is a horizontal line with its band.
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    groups: dict = {}
    drawn: list = []                      # every value drawn: for the axis scale
    swept = [r for r in rows if _number(_value(r, key))]
    for r in swept:
        groups.setdefault(tuple(json.dumps(_value(r, k)) for k in others), []).append(r)
    for label, grp in groups.items():
        xs = sorted({_value(r, key) for r in grp}, key=float)
        d = [describe(_finite([r for r in grp if _value(r, key) == x], metric)) for x in xs]
        mean = np.array([s['mean'] for s in d])
        lo, hi = np.array([s['ci95'][0] for s in d]), np.array([s['ci95'][1] for s in d])
        name = ', '.join(f'{k}={json.loads(v)}' for k, v in zip(others, label, strict=True)
                         if json.loads(v) is not None)
        line, = ax.plot(xs, mean, 'o-', label=name or 'mean')
        ax.fill_between(xs, lo, hi, color=line.get_color(), alpha=0.25, lw=0)
        drawn += [*mean, *lo]
    span = [min(_value(r, key) for r in swept), max(_value(r, key) for r in swept)]
    for case in dict.fromkeys(r['case'] for r in rows if not _number(_value(r, key))):
        d = describe(_finite([r for r in rows if r['case'] == case], metric))
        line, = ax.plot(span, [d['mean']] * 2, '--', label=f'{case} (does not set {key})')
        ax.fill_between(span, *([v] * 2 for v in d['ci95']), color=line.get_color(),
                        alpha=0.15, lw=0)
        drawn += [d['mean'], d['ci95'][0]]
    ax.set_xlabel(key)
    _log_if_wide(ax, drawn)
    ax.set_ylabel(f'{metric}\n{SCALARS[metric]}', fontsize=8)
    if span[0] > 0:
        ax.set_xscale('log')
    ax.set_title(f'{metric} vs {key}: mean and 95 % interval over seeds', fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def box_per_case(rows: list[dict[str, Any]], case_ids: list[str], metric: str):
    """Draw one box of ``metric`` over the seeds per case (diverged runs left out, counted)."""
    fig, ax = plt.subplots(figsize=(max(5.0, 0.6 * len(case_ids) + 2), 4.2))
    data = [_finite([r for r in rows if r['case'] == c], metric) for c in case_ids]
    ax.boxplot([d if d else [np.nan] for d in data], showmeans=True)
    ax.set_xticks(range(1, len(case_ids) + 1))
    _log_if_wide(ax, [x for d in data for x in d])
    ax.set_xticklabels([f'{c}\n({sum(r["diverged"] for r in rows if r["case"] == c)} div.)'
                        for c in case_ids], rotation=30, ha='right', fontsize=7)
    ax.set_ylabel(f'{metric}\n{SCALARS[metric]}', fontsize=8)
    ax.set_title(f'{metric} per case over seeds', fontsize=9)
    ax.grid(True, axis='y', alpha=0.3)
    fig.tight_layout()
    return fig


def controllers_side_by_side(rows: list[dict[str, Any]]):
    """Draw the shown metrics per controller type, one panel each."""
    types = list(dict.fromkeys(_value(r, CONTROLLER) for r in rows))
    shown = [m for m in SHOWN if _finite(rows, m)]
    fig, axes = plt.subplots(1, len(shown), figsize=(4.0 * len(shown), 4.0), squeeze=False)
    for ax, metric in zip(axes[0], shown, strict=True):
        data = [_finite([r for r in rows if _value(r, CONTROLLER) == t], metric) for t in types]
        ax.boxplot([d if d else [np.nan] for d in data], showmeans=True)
        ax.set_xticks(range(1, len(types) + 1))
        _log_if_wide(ax, [x for d in data for x in d])
        ax.set_xticklabels(types, rotation=20, fontsize=8)
        ax.set_title(metric, fontsize=9)
        ax.grid(True, axis='y', alpha=0.3)
    fig.suptitle('controller types side by side (every case of each type, over seeds)',
                 fontsize=9)
    fig.tight_layout()
    return fig


def series_bands(rows: list[dict[str, Any]], case: str):
    """
    Return the mean of |x~_j(t)| over a case's seeds and its 95 % interval, per time and axis.

    Student's t interval per sample time over the runs finite there (a diverged run drops out
    from its divergence on).  Returns ``t`` (K,), ``mean``, ``lo``, ``hi`` (K, 3) and ``n``
    (K,), or None if the case has no series.
    """
    from scipy import stats
    mine = [r for r in rows if r['case'] == case and r.get('err_series') is not None]
    if not mine:
        return None
    E = np.stack([np.asarray(r['err_series'], float).reshape(-1, 3) for r in mine])
    n = np.sum(np.isfinite(E[..., 0]), axis=0)
    with np.errstate(invalid='ignore', divide='ignore'):
        mean = np.nanmean(E, axis=0)
        half = (stats.t.ppf(0.975, np.maximum(n - 1, 1))[:, None]
                * np.nanstd(E, axis=0, ddof=1) / np.sqrt(n)[:, None])
    half[n < 2] = np.nan
    t = np.arange(E.shape[1]) * float(mine[0]['series_dt'])
    return {'t': t, 'mean': mean, 'lo': mean - half, 'hi': mean + half, 'n': n}


def error_bands(rows: list[dict[str, Any]], case_ids: list[str]):
    """Draw mean |x~_j(t)| with its 95 % band over seeds, one line per case, one axis each."""
    fig, axes = plt.subplots(3, 1, figsize=(7.5, 7.5), sharex=True)
    for case in case_ids:
        b = series_bands(rows, case)
        if b is None:
            continue
        for j, ax in enumerate(axes):
            line, = ax.plot(b['t'], b['mean'][:, j], lw=0.9, label=f'{case} (n={b["n"][0]})')
            ax.fill_between(b['t'], np.maximum(b['lo'][:, j], 1e-12), b['hi'][:, j],
                            color=line.get_color(), alpha=0.25, lw=0)
    for j, ax in enumerate(axes):
        ax.set_yscale('log')
        ax.set_ylabel(f'|x~_{j + 1}| [m]')
        ax.grid(True, which='both', alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[0].set_title('mean |x~_j(t)| over seeds with its 95 % interval', fontsize=9)
    axes[-1].set_xlabel('t [s]')
    fig.tight_layout()
    return fig


def write_study_report(rows: list[dict[str, Any]], spec, out: Path,
                       figures: bool = True) -> dict[str, Any]:
    """
    Write ``summary.json``, ``summary.md`` and (``figures``) ``figures/`` of a study.

    Returns the summary (:func:`robot_vib_ctrl.study.summary.summarize`).
    """
    from ..study.summary import markdown, summarize
    ids = [c.id for c in spec.cases]
    summary = summarize(rows, ids)
    (out / 'summary.json').write_text(json.dumps(summary, indent=2))
    text = markdown(summary)
    if figures:
        made = study_figures(rows, ids, spec.swept, out / 'figures', spec.groups)
        text += '\n' + '\n'.join(f'![{p.stem}](figures/{p.name})' for p in made) + '\n'
    (out / 'summary.md').write_text(f'# Study {out.name}\n\n' + text)
    return summary


def study_figures(rows: list[dict[str, Any]], case_ids: list[str], swept: list[str],
                  out: Path, groups: dict | None = None) -> list[Path]:
    """Write the study's figures into ``out`` (one error-band figure per group); return them."""
    out.mkdir(parents=True, exist_ok=True)
    made = []

    def save(fig, name):
        fig.savefig(out / name, dpi=110)
        plt.close(fig)
        made.append(out / name)

    numeric = [k for k in swept          # a numeric sweep (cases without it: references)
               if len({_value(r, k) for r in rows if _number(_value(r, k))}) >= 2
               and all(_number(_value(r, k)) or _value(r, k) is None for r in rows)]
    shown = [m for m in SHOWN if _finite(rows, m)]          # (steady metrics need 10 s runs)
    for key in numeric:
        others = [k for k in swept if k != key]
        for metric in shown:
            save(metric_vs_parameter(rows, key, others, metric),
                 f'{metric}_vs_{key.replace(".", "_")}.png')
    for metric in shown:
        save(box_per_case(rows, case_ids, metric), f'box_{metric}.png')
    if len({r['controller'] for r in rows}) > 1 and shown:
        save(controllers_side_by_side(rows), 'controllers.png')
    if any(r.get('err_series') is not None for r in rows):
        save(error_bands(rows, case_ids), 'error_bands.png')
        taken: set = set()
        for i, (name, members) in enumerate((groups or {}).items()):
            save(error_bands(rows, members), f'error_bands_{file_stem(name, taken, i)}.png')
    return made


def pareto_figure(points: list[dict[str, Any]], front: list[int], best: int | None,
                  limit: float | None = None,
                  xlabel: str = 'max over training seeds of max|qd_ci|, t > 10 ms [rad/s]'):
    """
    Draw steady error against a command metric for every trial, the Pareto front and the best.

    Parameters
    ----------
    points : list of dict
        ``number``, ``err`` (mean steady max error [m]), ``peak`` (the max over the seeds of
        the front's command metric), ``feasible``.
    front : list of int
        Trial numbers on the front, in order of error.
    best : int or None
        The best feasible trial.
    limit : float, optional
        The constraint on the command metric, drawn as a line.
    xlabel : str
        What ``peak`` is.

    """
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ok = [p for p in points if p['feasible']]
    bad = [p for p in points if not p['feasible']]
    ax.scatter([p['peak'] for p in bad], [p['err'] for p in bad], s=14, c='0.7',
               label='infeasible trial')
    ax.scatter([p['peak'] for p in ok], [p['err'] for p in ok], s=16, c='C0',
               label='feasible trial')
    by = {p['number']: p for p in points}
    if front:
        ax.plot([by[n]['peak'] for n in front], [by[n]['err'] for n in front], 'C1.-',
                label='Pareto front')
    if best is not None:
        ax.scatter([by[best]['peak']], [by[best]['err']], s=120, marker='*', c='C3', zorder=5,
                   label=f'best (trial {best})')
    if limit is not None:
        ax.axvline(limit, color='C3', lw=0.8, ls='--', label=f'constraint {limit:g}')
    ax.set_xlabel(xlabel)
    ax.set_ylabel('mean over training seeds of\nmax_j max|x~_j|, last 10 s [m]')
    if any(p['err'] is not None and np.isfinite(p['err']) and p['err'] > 0 for p in points):
        ax.set_yscale('log')
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title('tuning: steady error against the command (Pareto front)', fontsize=9)
    fig.tight_layout()
    return fig
