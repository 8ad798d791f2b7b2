"""Analysis of run files: metrics with known answers, figures' content, reports, bad files."""

import json
import subprocess
import sys

import matplotlib
import numpy as np
import pytest

from robot_vib_ctrl import topics as T
from robot_vib_ctrl.analysis import plots
from robot_vib_ctrl.analysis.report import make_report
from robot_vib_ctrl.analysis.runs import differing_settings, load_run
from robot_vib_ctrl.core import run_metrics
from robot_vib_ctrl.metrics import tracking_metrics
from robot_vib_ctrl.recording import RunFileError, RunWriter

matplotlib.use('Agg')
JOINTS = ['joint1', 'joint2', 'joint3', 'joint4', 'joint5']


def tick_stats(ticks=250, period=0.01):
    """
    Return per-tick statistics of a realtime run from t = 0.5 s.

    Every 5th tick is stale (command age 11 ms instead of 1 ms), every 50th comes 2.5 T after
    the previous one.
    """
    i = np.arange(ticks)
    fresh = (i % 5 != 4).astype(float)
    interval = np.where(i % 50 == 0, 2.5 * period, period)
    interval[0] = np.nan                    # the first measured tick has no predecessor
    return {'t': (50 + i) * period, 'fresh': fresh,
            'command_age': np.where(fresh == 1, 1e-3, 11e-3), 'tick_interval': interval}


def write_tick_stats(w, stats, batch):
    """As sim_robot publishes and the recorder logs them: batches at their last tick's time."""
    n = len(stats['t'])
    for a in range(0, n, batch):
        b = min(a + batch, n)
        w.write_float64_array(T.TICK_STATS, int(round(stats['t'][b - 1] * 1e9)),
                              np.concatenate([stats[lab][a:b] for lab in T.TICK_STATS_LABELS]),
                              labels=[(lab, b - a) for lab in T.TICK_STATS_LABELS])


def synthetic_run(path, *, ground_truth=True, estimates=True, varrho2=0.5, T_end=14.0, dt=0.01,
                  extra=None):
    """
    Write a synthetic run to ``path`` and return ``path``.

    A run with x~ = 0.1 exp(-t) on x, 1e-3 on z, and qd_c = a ramp of slope 1 rad/s^2;
    ``extra(writer)`` writes more.
    """
    meta = {T.RUN_METADATA: {'controller': json.dumps({'varrho2': varrho2}),
                             'run': json.dumps({'duration': T_end})}}
    with RunWriter(path, metadata=meta) as w:
        if extra is not None:
            extra(w)
        for k in range(int(round(T_end / dt)) + 1):
            t = k * dt
            ns = int(round(t * 1e9))
            x_des = np.array([0.2, 0.2, 0.4])
            x = x_des + [0.1 * np.exp(-t), 0.0, 1e-3]
            w.write_joint_state(T.JOINT_STATES, ns, JOINTS, np.zeros(5), np.zeros(5), np.zeros(5))
            w.write_float64_array(T.COMMANDS, ns, np.full(5, t))
            w.write_point(T.EE_POSITION, ns, T.BASE_FRAME, x)
            w.write_point(T.X_DES, ns, T.BASE_FRAME, x_des)
            if ground_truth:
                w.write_vector3(T.GT_BASE_ACCELERATION, ns, T.BASE_FRAME, [np.sin(t), 0, 0])
            if estimates:
                w.write_float64_array(T.ADAPTIVE_STATE, ns, np.arange(4 + 1 + 3 + 25) * t,
                                      labels=[('theta_hat', 4), ('beta_hat', 1),
                                              ('Theta_hat', 3), ('Upsilon_hat', 25)])
    return path


def test_metrics_known_answers(tmp_path):
    r = load_run(synthetic_run(tmp_path / 'a'))
    m = run_metrics(r)
    assert m['max_err_transient'] == pytest.approx([0.1, 0.0, 1e-3])
    assert m['max_err_steady'] == pytest.approx([0.1 * np.exp(-4.0), 0.0, 1e-3], rel=1e-9)
    assert m['max_cmd'] == pytest.approx([14.0] * 5)
    assert m['max_cmd_step'] == pytest.approx([0.01] * 5)
    assert m['control_period'] == pytest.approx(0.01)
    assert m['final_estimates']['beta_hat'] == pytest.approx([4 * 14.0])
    assert m['missing'] == []
    # E|x~|^2 over the last 10 s: integral of (0.01 e^{-2t} + 1e-6) over [4, 14] / 10
    exact = (0.01 * (np.exp(-8) - np.exp(-28)) / 2 + 1e-5) / 10
    assert m['mean_sq_err_steady'] == pytest.approx(exact, rel=1e-3)


def test_tracking_metrics_direct():
    t = np.linspace(0, 20, 2001)
    e = np.column_stack([np.where(t < 1, 0.5, 0.01), np.zeros_like(t), np.zeros_like(t)])
    m = tracking_metrics(t, e, np.ones((len(t), 2)))
    assert m['max_err_transient'][0] == 0.5 and m['max_err_steady'][0] == 0.01
    assert m['mean_sq_err_steady'] == pytest.approx(1e-4)


def test_time_at_the_command_limit_and_steady_commands():
    t = np.linspace(0, 20, 2001)                          # 0.01 s spacing
    cmd = np.column_stack([np.where(t < 1.2, 1.1, 0.3), np.where(t > 15, -0.5, 0.1)])
    cmd[50, 0] = 1.1 * (1 - 1e-6)                         # not at the limit
    m = tracking_metrics(t, np.zeros((len(t), 3)), cmd, command_limit=1.1)
    assert m['cmd_limited_s'] == pytest.approx(0.01 * 119, rel=1e-12)
    assert m['cmd_limited_until'] == pytest.approx(1.19)
    assert m['max_cmd_steady'] == [0.3, 0.5]
    free = tracking_metrics(t, np.zeros((len(t), 3)), cmd)
    assert free['cmd_limited_s'] is None and free['cmd_limited_until'] is None
    never = tracking_metrics(t, np.zeros((len(t), 3)), 0.5 * cmd, command_limit=1.1)
    assert never['cmd_limited_s'] == 0 and np.isnan(never['cmd_limited_until'])


def test_figures_have_the_expected_content(tmp_path):
    a = load_run(synthetic_run(tmp_path / 'a', varrho2=0.01))
    b = load_run(synthetic_run(tmp_path / 'b', varrho2=1.0))
    labels = differing_settings([a, b])
    assert labels == ['varrho2=0.01', 'varrho2=1.0']
    fig = plots.tracking_errors([a, b], labels)
    main_axes = [ax for ax in fig.axes if ax.get_ylabel().startswith('x~_')]
    assert len(main_axes) == 3 and all(len(ax.lines) == 2 for ax in main_axes)
    insets = [c for ax in main_axes for c in ax.child_axes if c.get_yscale() == 'log']
    assert len(insets) == 3
    assert [t.get_text() for t in main_axes[0].get_legend().get_texts()] == labels
    fig = plots.commands([a, b])
    assert len(fig.axes) == 5 and all(len(ax.lines) == 2 for ax in fig.axes)
    fig = plots.base_acceleration(a)
    assert len(fig.axes) == 3 and np.allclose(fig.axes[0].lines[0].get_ydata(), np.sin(a.t_xi))
    fig = plots.estimates(a)
    assert len(fig.axes[0].lines) == 4 and len(fig.axes[3].lines) == 6
    fig = plots.path_3d([a, b])
    assert len(fig.axes[0].lines) == 3


def test_report_and_missing_parts(tmp_path):
    full = synthetic_run(tmp_path / 'full')
    bare = synthetic_run(tmp_path / 'bare', ground_truth=False, estimates=False, varrho2=1.0)
    index = make_report([full, bare], tmp_path / 'rep', progress=False)
    text = index.read_text()
    assert 'ground truth' in text and 'Not in the recordings' in text
    for name in ('tracking_errors.png', 'commands.png', 'path_3d.png'):
        assert (tmp_path / 'rep' / name).stat().st_size > 10_000
    metrics = json.loads((tmp_path / 'rep' / 'metrics.json').read_text())
    assert set(metrics) == {'varrho2=0.5', 'varrho2=1.0'}
    with pytest.raises(ValueError, match='no ground truth'):
        plots.base_acceleration(load_run(bare))
    assert (tmp_path / 'rep' / 'estimates_varrho2_0.5.png').exists()


def test_figure_file_names_are_cut_at_a_word_and_unique():
    from robot_vib_ctrl.analysis.report import file_stem
    taken = set()
    label = 'controller.varrho2=0.01, sim_robot.seed=3, run.control_rate=500'
    assert file_stem(label, taken, 0) == 'controller.varrho2_0.01_sim_robot.seed'
    assert file_stem(label, taken, 1) == 'controller.varrho2_0.01_sim_robot.seed_2'
    assert file_stem('a/b c', taken, 2) == 'a_b_c'
    assert file_stem('', taken, 3) == 'run'


def test_bad_files_give_clear_errors(tmp_path):
    text = tmp_path / 'notes.mcap'
    text.write_text('hello')
    with pytest.raises(RunFileError):
        load_run(text)
    with RunWriter(tmp_path / 'other') as w:
        w.write_point('/something', 0, 'map', [0, 0, 0])
    with pytest.raises(RunFileError, match='not a robot_vib_ctrl run'):
        load_run(tmp_path / 'other')
    p = subprocess.run([sys.executable, '-m', 'robot_vib_ctrl', 'report', str(text), '--out',
                        str(tmp_path / 'r')], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and 'error' in p.stderr and 'Traceback' not in p.stderr


@pytest.mark.parametrize('batch', [100, 125])      # 100, 100, 50 ticks; or 2 x 125
def test_realtime_tick_stats_known_answers(tmp_path, batch):
    r = load_run(synthetic_run(tmp_path / 'rt', T_end=3.0,
                               extra=lambda w: write_tick_stats(w, tick_stats(), batch)))
    np.testing.assert_array_equal(r.tick_stats['t'], tick_stats()['t'])
    m = run_metrics(r)
    assert m['measured_ticks'] == 250
    assert m['fresh_ratio'] == 0.8                                 # 50 of 250 stale
    assert m['command_age_s'] == {'p50': 1e-3, 'p99': 11e-3, 'max': 11e-3}
    err = m['tick_interval_error_s']                # 4 late intervals of 2.5 T (i = 50 ... 200)
    assert err['p50'] == 0.0
    assert err['p99'] == err['max'] == pytest.approx(0.015, abs=1e-15)
    assert m['late_ticks'] == m['period_late_ticks'] == 4           # 2.5 T > 2 T > 1.5 T


def test_report_tells_realtime_from_other_runs(tmp_path):
    rt = synthetic_run(tmp_path / 'rt', T_end=3.0,
                       extra=lambda w: write_tick_stats(w, tick_stats(), 100))
    lockstep = synthetic_run(tmp_path / 'ls', T_end=3.0, varrho2=1.0)
    index = make_report([rt, lockstep], tmp_path / 'rep', progress=False)
    text = index.read_text()
    assert '## Realtime command freshness' in text
    assert '| varrho2=0.5 | 250 | 0.8000 | 1.000/11.000/11.000 |' in text
    assert '| varrho2=1.0 | not a realtime run' in text
    assert (tmp_path / 'rep' / 'command_age.png').stat().st_size > 5_000
    metrics = json.loads((tmp_path / 'rep' / 'metrics.json').read_text())
    assert metrics['varrho2=0.5']['fresh_ratio'] == 0.8
    assert 'fresh_ratio' not in metrics['varrho2=1.0']
    # a report of lockstep/offline runs only has no such section
    text = make_report([lockstep], tmp_path / 'rep2', progress=False).read_text()
    assert 'Realtime' not in text and not (tmp_path / 'rep2' / 'command_age.png').exists()


def test_malformed_tick_stats_is_a_clear_error(tmp_path):
    run = synthetic_run(tmp_path / 'bad', T_end=0.1, extra=lambda w: w.write_float64_array(
        T.TICK_STATS, 0, np.zeros(4), labels=[('t', 2), ('fresh', 2)]))
    with pytest.raises(RunFileError, match=r"tick_stats message 0 has segments \[\('t', 2\)"):
        load_run(run)


def test_reading_reports_progress_and_uses_the_time_range(tmp_path):
    from robot_vib_ctrl.analysis.runs import load_run
    from robot_vib_ctrl.offline import run_scenario
    _, _, out = run_scenario('ros', ['run.duration=0.6'], out=tmp_path / 'run')
    calls = []
    whole = load_run(out, progress=lambda n, total: calls.append((n, total)))
    assert calls[-1][0] == calls[-1][1] > 0               # all read, total from the summary
    calls.clear()
    part = load_run(out, start=0.2, end=0.4, progress=lambda n, total: calls.append((n, total)))
    assert len(part.t) == 200 and part.t[0] == pytest.approx(0.2)
    assert abs(calls[-1][0] - calls[-1][1]) <= 0.02 * calls[-1][1]   # the estimate of the range
    assert len(whole.t) == 601
