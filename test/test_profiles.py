"""
Robot profiles: the firmware of the closed controllers users meet (ur_e, franka, rsi_egm, paper).

Each does what its profile says when a command breaks a limit, the stream stops or packets are
lost.
"""

import numpy as np
import pytest

from robot_vib_ctrl.core import load_scenario, RobotInterface, simulate


def robot(profile, *extra, period=None):
    sc = load_scenario('ros', [f'sim_robot.profile={profile}', 'sim_robot.vibration.enabled=false',
                               *extra])
    T = period or 1.0 / sc['run']['control_rate']
    return RobotInterface(sc['sim_robot'], T), T, sc


def drive(r, u, periods, t0=0.0):
    """Command ``u`` (a function of the period index or a vector) for ``periods`` periods."""
    out = []
    for k in range(periods):
        r.measure()
        v = u(k) if callable(u) else u
        if v is not None:
            r.accept(np.asarray(v, float), t0 + k * r.period)
        out.append(r.step_period().copy())
    return np.array(out)


@pytest.mark.parametrize('profile, arm, rate, delay', [
    ('ur_e', 'ur5e', 500.0, 1), ('franka', 'panda', 1000.0, 1),
    ('rsi_egm', 'ur10e', 250.0, 4), ('paper', None, 1000.0, 1)])
def test_each_profile_names_its_arm_rate_and_delay(profile, arm, rate, delay):
    sc = load_scenario('ros', [f'sim_robot.profile={profile}'])
    assert sc['run']['control_rate'] == rate and sc['run']['delay_periods'] == delay
    assert sc['sim_robot']['robot'].get('urdf') == arm
    if arm is None:
        assert sc['sim_robot']['robot']['joints'][0] == 'joint1'     # the paper's DH arm


def test_a_profile_with_a_wrong_key_is_refused(tmp_path):
    bad = tmp_path / 'mine.yaml'
    bad.write_text('sim_robot:\n  ros__parameters:\n    limits:\n      jerks: 5.0\n')
    with pytest.raises(ValueError, match=r'mine.yaml: unknown parameter sim_robot.limits.jerks '
                                         r'\(did you mean sim_robot.limits.jerk\?\)'):
        load_scenario('ros', [f'sim_robot.profile={bad}'])
    with pytest.raises(ValueError, match="no profile 'kuka'"):
        load_scenario('ros', ['sim_robot.profile=kuka'])


def test_ur_e_ramps_a_velocity_step_to_its_acceleration_limit():
    r, T, _ = robot('ur_e')
    u = np.array([1.0, 0, 0, 0, 0, 0])
    applied = drive(r, u, 40)
    rate = np.abs(np.diff(applied[:, 0], prepend=0.0)) / T
    assert rate.max() <= 40.0 * (1 + 1e-9)                    # ramped, never a step
    assert applied[-1, 0] == pytest.approx(1.0)               # ... to the command (25 ms)
    assert r.mode == 'RUNNING'


@pytest.mark.parametrize('command, name', [
    # a 2 rad/s^2 ramp on joint 3 (jerk 2000 at its start < 5000) past 2.175 rad/s
    (lambda k: [0.0, 0.0, 2e-3 * k] + [0.0] * 4,
     'joint_velocity_violation of joint 3: |qd_c| = 2.176 > 2.175 rad/s'),
    # a step of joint 2 to 0.05 rad/s: 50 rad/s^2 (acceleration is checked before jerk)
    (lambda k: [0, 0.05 if k >= 5 else 0.0] + [0.0] * 5,
     'joint_motion_generator_velocity_discontinuity of joint 2: |qdd_c| = 50 > 7.5 rad/s^2'),
    # joint 7 starts a 15 rad/s^2 ramp (< 20) at once: a jerk of 15000 rad/s^3 > 10000
    (lambda k: [0.0] * 6 + [15e-3 * k],
     'joint_motion_generator_acceleration_discontinuity of joint 7: |d3q_c/dt3| = 1.5e+04 > '
     '10000 rad/s^3'),
])
def test_franka_ends_the_motion_with_a_reflex_naming_what_broke(command, name):
    r, T, _ = robot('franka')
    drive(r, command, 1500)
    assert r.mode.startswith('FAULT: ') and name in r.mode, r.mode
    assert r.sim.braked                                        # category 0: brakes at once


def test_franka_s_rate_limiter_smooths_the_same_step_into_a_motion():
    r, T, _ = robot('franka', 'sim_robot.limits.rate_limiter=true')
    applied = drive(r, [0, 0.05] + [0.0] * 5, 200)
    assert r.mode == 'RUNNING'
    assert applied[-1, 1] == pytest.approx(0.05)
    assert np.abs(np.diff(applied[:, 1])).max() / T <= 7.5
    limited = r.stats()['limited_periods']
    assert 5 <= limited <= 20              # the jerk-limited ramp (about 7 ms), then the step held
    assert applied[-1, 1] == 0.05                              # held exactly, not to rounding


def test_a_command_within_the_limits_passes_the_rate_limiter_unchanged():
    r, T, _ = robot('franka', 'sim_robot.limits.rate_limiter=true')
    k = np.arange(2000)
    smooth = np.outer(0.1 * np.sin(2 * np.pi * 0.5 * k * T), np.ones(7))   # 0.5 Hz, 0.1 rad/s
    applied = drive(r, lambda i: smooth[i], len(k))
    np.testing.assert_array_equal(applied, smooth)
    assert r.stats()['limited_periods'] == 0


def test_lost_packets_past_the_limit_stop_the_robot_with_the_reason():
    r, T, _ = robot('rsi_egm')
    drive(r, np.zeros(6), 20)
    drive(r, lambda k: None, 30)                               # the stream is silent
    assert r.mode.startswith('DECELERATING: communication: commands lost: 11 consecutive') \
        or r.mode.startswith('FAULT: communication: commands lost: 11 consecutive'), r.mode
    f, _, _ = robot('franka')
    drive(f, np.zeros(7), 5)
    drive(f, lambda k: None, 25)
    assert 'communication_constraints_violation: 21 consecutive' in f.mode, f.mode


def test_command_loss_drops_commands_and_they_are_counted():
    r, T, _ = robot('ur_e', 'sim_robot.command_loss=0.3', 'sim_robot.timing.lost_limit=0')
    drive(r, np.full(6, 0.01), 2000)
    stats = r.stats()
    assert 2000 * 0.3 - 4 * 20.5 < stats['commands_lost'] < 2000 * 0.3 + 4 * 20.5
    assert stats['cycles_without_command'] == stats['commands_lost']
    assert r.mode == 'RUNNING'                                 # no limit: it keeps going


def test_a_category_1_stop_brakes_only_at_standstill_within_its_distance():
    r, T, _ = robot('ur_e')
    drive(r, [0, 0.5, 0.5, 0, 0, 0], 500)                     # 1 s at 0.5 rad/s
    assert r.trip('watchdog: test')
    drive(r, lambda k: None, 1000)
    assert r.mode.startswith('FAULT') and r.sim.braked
    (stop,) = r.stats()['stops']
    assert stop['category'] == 1 and stop['speed_at_brakes'] < 0.1     # the standstill
    # a 4 rad/s^2 ramp from 0.5 rad/s: 0.03 rad, plus the hidden loop's lag
    assert max(stop['stop_distance']) < 0.5 ** 2 / (2 * 4.0) + 0.05, stop
    assert stop['stop_time'] >= 0.5 / 4.0


def test_the_paper_profile_changes_nothing():
    a = simulate(load_scenario('ros', ['run.duration=0.5']))
    b = simulate(load_scenario('ros', ['run.duration=0.5', 'sim_robot.profile=paper']))
    np.testing.assert_array_equal(a.qd_c, b.qd_c)


@pytest.mark.parametrize('profile, extra', [
    ('ur_e', []), ('franka', ['sim_robot.limits.rate_limiter=true']),
    ('franka', []), ('rsi_egm', ['sim_robot.timing.lost_limit=0'])])
def test_the_batch_runs_a_profile_as_the_single_run_does(profile, extra):
    """Batched rows equal single runs; a row the franka reflex stops leaves and runs alone."""
    from robot_vib_ctrl.core import run_metrics, simulate_batch
    sc = load_scenario('ros', [f'sim_robot.profile={profile}', 'run.duration=1.0', *extra])
    batch = simulate_batch(sc, [1, 2])
    for row, seed in enumerate([1, 2]):
        single = run_metrics(simulate(sc, seed=seed))
        for key in ('max_err_transient', 'max_cmd'):
            np.testing.assert_allclose(batch.metrics[row][key], single[key], rtol=0,
                                       atol=1e-10)
    if profile == 'franka' and not extra:        # the 'ros' controller's first step: a reflex
        assert batch.single == [True, True]


#: time the firmware may change a tuned profile's command [s]: never, but franka's rate
#: limiter (on, as libfranka's limitRate) smooths the law's first steps
FIRMWARE_LIMITED = {'tuned_ur_e': 0.0, 'tuned_franka': 0.2, 'tuned_rsi_egm': 0.0}


@pytest.mark.parametrize('tuned', sorted(FIRMWARE_LIMITED))
def test_a_tuned_profile_stays_within_its_limits(tuned):
    """A few seeds of 5 s (the 100-seed figures are studies/tuned_<profile>.yaml's)."""
    from robot_vib_ctrl.core import simulate_rows
    sc = load_scenario(tuned, ['run.duration=5.0'])
    rows = simulate_rows(sc, [7, 8, 9])
    limit = sc['controller']['command_limit']
    for m, why in zip(rows.metrics, rows.diverged, strict=True):
        assert why is None
        assert max(m['max_cmd']) <= limit * (1 + 1e-12)
        assert m['cmd_limited_s'] <= 0.5                # the law's own scaling: the start only
        assert m['firmware_limited_s'] <= FIRMWARE_LIMITED[tuned], m['firmware_limited_s']
        assert m['firmware_faults'] == []
    assert not any(rows.single)                          # no stop, no reflex: all batched
