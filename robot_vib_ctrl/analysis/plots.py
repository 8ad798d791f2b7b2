"""
The paper's figures from run data.

Every function takes :class:`RunData` (one or a list, for overlays) and optional axes, returns
the figure, and never calls ``plt.show``.

Figs. 3/5/8: tracking errors per axis with a log-scale inset of the steady state; Figs. 4/6/9:
velocity commands per joint; Fig. 7: base accelerations xi; Fig. 8: 3-D end-effector path vs
x_des; the adaptive estimates theta_hat, beta_hat, |Theta_hat|, Upsilon_hat over time; and,
for realtime runs, the histogram of the command age.
"""

import matplotlib

matplotlib.use('Agg')  # noqa: E402 - headless by design (reports, CI)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..metrics import TRANSIENT_S  # noqa: E402

AXES = ('x', 'y', 'z')


def _runs(runs):
    return runs if isinstance(runs, (list, tuple)) else [runs]


def _labels(runs, labels):
    if labels is None:
        return [r.label for r in runs]
    if len(labels) != len(runs):
        raise ValueError(f'{len(labels)} labels for {len(runs)} runs')
    return labels


def tracking_errors(runs, labels=None, axes=None):
    """Figs. 3/5/8: x~_j(t) per axis, with an inset of |x~_j| (log scale) for t > 2 s."""
    runs = _runs(runs)
    labels = _labels(runs, labels)
    if axes is None:
        fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    fig = axes[0].figure
    for j, ax in enumerate(axes):
        inset = ax.inset_axes([0.58, 0.45, 0.4, 0.5])
        for r, lab in zip(runs, labels, strict=True):
            e = r.x_tilde[:, j]
            ax.plot(r.t, e, lw=1, label=lab)
            late = r.t > TRANSIENT_S
            inset.semilogy(r.t[late], np.abs(e[late]) + 1e-12, lw=0.6)
        inset.set_title(f'|x~_{AXES[j]}|, t > {TRANSIENT_S:g} s', fontsize=7)
        inset.tick_params(which='both', labelsize=6)
        ax.set_ylabel(f'x~_{AXES[j]} [m]')
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc='lower left')
    axes[-1].set_xlabel('t [s]')
    fig.suptitle('Task-space tracking errors')
    return fig


def commands(runs, labels=None, axes=None):
    """Figs. 4/6/9: joint velocity commands qd_ci(t), one panel per joint."""
    runs = _runs(runs)
    labels = _labels(runs, labels)
    n = len(runs[0].joints)
    if axes is None:
        fig, axes = plt.subplots(n, 1, figsize=(8, 1.6 * n + 1), sharex=True)
    fig = axes[0].figure
    for i, ax in enumerate(axes):
        for r, lab in zip(runs, labels, strict=True):
            ax.plot(r.t_cmd, r.qd_c[:, i], lw=0.8, label=lab)
        ax.set_ylabel(f'{runs[0].joints[i]}\n[rad/s]', fontsize=8)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[-1].set_xlabel('t [s]')
    fig.suptitle('Velocity commands qd_c')
    return fig


def base_acceleration(run, axes=None):
    """Fig. 7: random accelerations xi_1..3 of the base (ground truth)."""
    if run.xi is None:
        raise ValueError(f'{run.label}: the run holds no ground truth (xi)')
    if axes is None:
        fig, axes = plt.subplots(3, 1, figsize=(8, 5), sharex=True)
    fig = axes[0].figure
    for j, ax in enumerate(axes):
        ax.plot(run.t_xi, run.xi[:, j], lw=0.6)
        ax.set_ylabel(f'xi_{j + 1} [m/s²]')
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel('t [s]')
    fig.suptitle(f'Base accelerations ({run.label})')
    return fig


def path_3d(runs, labels=None, ax=None):
    """Fig. 8: end-effector path x(t) vs the reference x_des(t) in 3-D."""
    runs = _runs(runs)
    labels = _labels(runs, labels)
    if ax is None:
        fig = plt.figure(figsize=(6, 6))
        ax = fig.add_subplot(projection='3d')
    ax.plot(*runs[0].x_des.T, 'k--', lw=1, label='x_des')
    for r, lab in zip(runs, labels, strict=True):
        ax.plot(*r.x.T, lw=1, label=lab)
    ax.set_xlabel('x [m]')
    ax.set_ylabel('y [m]')
    ax.set_zlabel('z [m]')
    ax.legend(fontsize=7)
    ax.set_title('End-effector path')
    return ax.figure


def estimates(run, axes=None):
    """theta_hat, beta_hat, |Theta_hat| and Upsilon_hat (diagonal; off-diagonal norm)."""
    est = run.estimates
    if not est:
        raise ValueError(f'{run.label}: the run holds no adaptive estimates')
    if axes is None:
        fig, axes = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
    fig = axes[0].figure
    t = run.t_est
    th = est.get('theta_hat')
    if th is not None:
        for k in range(th.shape[1]):
            axes[0].plot(t, th[:, k], lw=1, label=f'theta_hat_{k + 1}')
    axes[0].set_ylabel('theta_hat [m]')
    if 'beta_hat' in est:
        axes[1].plot(t, est['beta_hat'][:, 0], lw=1)
    axes[1].set_ylabel('beta_hat')
    if 'Theta_hat' in est:
        axes[2].plot(t, np.linalg.norm(est['Theta_hat'], axis=1), lw=1)
    axes[2].set_ylabel('|Theta_hat|')
    U = est.get('Upsilon_hat')
    if U is not None:
        n = int(round(np.sqrt(U.shape[1])))
        M = U.reshape(len(t), n, n)
        for i in range(n):
            axes[3].plot(t, M[:, i, i], lw=1, label=f'Upsilon_{i + 1}{i + 1}')
        off = M.copy()
        off[:, np.arange(n), np.arange(n)] = 0
        axes[3].plot(t, np.linalg.norm(off, axis=(1, 2)), 'k:', lw=1, label='|off-diag|')
    axes[3].set_ylabel('Upsilon_hat')
    for ax in axes:
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, ncol=3)
    axes[-1].set_xlabel('t [s]')
    fig.suptitle(f'Adaptive estimates ({run.label})')
    return fig


def command_age(runs, labels=None, ax=None):
    """Realtime runs: histogram of the age of the held command at each tick (tick_stats)."""
    runs = _runs(runs)
    labels = _labels(runs, labels)
    pairs = [(r, lab) for r, lab in zip(runs, labels, strict=True) if r.tick_stats]
    if not pairs:
        raise ValueError('no realtime run (with /sim_robot/tick_stats) among the runs')
    if ax is None:
        ax = plt.subplots(figsize=(8, 3.5))[1]
    ages = [r.tick_stats['command_age'] * 1e3 for r, _ in pairs]
    bins = np.linspace(0.0, max(float(a.max()) for a in ages) * 1.001 + 1e-9, 60)
    for a, (_, lab) in zip(ages, pairs, strict=True):
        ax.hist(a, bins=bins, histtype='step', lw=1.2, label=lab)
    ax.set_yscale('log')
    ax.set_xlabel('command age at the tick [ms]')
    ax.set_ylabel('ticks')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    ax.set_title('Age of the held command (realtime)')
    return ax.figure
