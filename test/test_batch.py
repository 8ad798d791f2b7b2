"""Batched rollouts (core/simulation/batch.py) against the single-run path, row by row."""

import numpy as np
import pytest

from robot_vib_ctrl.core import load_scenario, run_metrics, simulate, simulate_batch

WANG = ['controller.type=wang_observer', 'controller.gamma=[2, 2, 2]', 'controller.Lambda=0.5']
#: a velocity limit below the 'ros' controller's 1.5 rad/s: the firmware's shaping acts
SHAPED = ['sim_robot.limits.velocity=1.0']


def same_metrics(a: dict, b: dict, tol: float = 1e-9) -> None:
    assert set(a) == set(b)
    for key, va in a.items():
        vb = b[key]
        if isinstance(va, dict):
            same_metrics(va, vb, tol)
        elif isinstance(va, list) and va and isinstance(va[0], str):
            assert va == vb, key
        elif isinstance(va, (list, float)) and va is not None:
            np.testing.assert_allclose(np.array(vb, float), np.array(va, float), rtol=0,
                                       atol=tol, err_msg=key)
        else:
            assert va == vb, key


@pytest.mark.parametrize('controller', [[], ['controller.type=resolved_rate'], WANG],
                         ids=['adaptive_nn', 'resolved_rate', 'wang_observer'])
def test_a_row_is_the_single_run_over_25_s_with_the_limits_acting(controller):
    sc = load_scenario('ros', [*controller, *SHAPED, 'run.duration=25'])
    batch = simulate_batch(sc, [3, 4], keep=('x_tilde', 'qd_c'))
    single = simulate(sc, seed=4)
    assert single.info['firmware']['max_applied_command'] <= 1.0 + 1e-12   # the limit acted
    assert np.abs(single.qd_c).max() > 1.0                           # on what was sent
    np.testing.assert_allclose(batch.kept['qd_c'][1], single.qd_c, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(batch.kept['t'], single.t)
    assert np.abs(batch.kept['x_tilde'][1] - single.x_tilde).max() <= 1e-9
    assert batch.single == [False, False] and batch.diverged == [None, None]
    same_metrics(run_metrics(single), batch.metrics[1])
    assert batch.metrics[1]['firmware_limited_s'] > 0.0          # counted, as in the single run
    assert batch.metrics[1]['firmware_faults'] == []
    assert batch.metrics[0]['seed'] == 3 and batch.metrics[1]['seed'] == 4
    assert batch.metrics[0]['max_err_steady'] != batch.metrics[1]['max_err_steady']


@pytest.mark.parametrize('variant', [
    ['sim_robot.inner_loop.type=pid_gravity', 'sim_robot.inner_loop.gravity_scale=0.8'],
    ['sim_robot.gamma_model=physical', 'sim_robot.inner_loop.tau_max=[30, 30, 20, 5, 5]'],
    ['run.delay_periods=1', 'run.record_rate=250'],
    ['sim_robot.tracker.noise_std=0.0001', 'controller.projection.enabled=true',
     'controller.command_limit=1.2'],
    ['run.control_rate=500', 'controller.gamma_model=physical'],
    ['sim_robot.limits.acceleration=200'],
], ids=['pid_gravity', 'physical_gamma_tau_max', 'delay_record_rate', 'noise_projection',
        '500Hz_physical', 'acceleration_limit'])
def test_every_hidden_loop_and_option_gives_the_single_run(variant):
    sc = load_scenario('ros', [*variant, 'run.duration=3'])
    batch = simulate_batch(sc, [5, 6], keep=('x_tilde',))
    for row, seed in enumerate([5, 6]):
        single = simulate(sc, seed=seed)
        assert np.abs(batch.kept['x_tilde'][row] - single.x_tilde).max() <= 1e-9
        same_metrics(run_metrics(single), batch.metrics[row])


def test_a_row_that_a_strict_limit_stops_is_run_alone():
    """Strict limits: the row that faults leaves the batch; its result is the single run's."""
    sc = load_scenario('ros', ['sim_robot.limits.policy=strict',
                               'sim_robot.limits.velocity=1.0', 'run.duration=2'])
    batch = simulate_batch(sc, [1, 2])
    assert batch.single == [True, True]
    for row, seed in enumerate([1, 2]):
        same_metrics(run_metrics(simulate(sc, seed=seed)), batch.metrics[row], tol=0)
        assert batch.metrics[row]['firmware_faults'][0].startswith('velocity limit')


def test_a_diverging_row_is_reported_with_its_time_as_the_single_run_does():
    sc = load_scenario('ros', ['controller.varrho0=3000', 'controller.command_limit=0',
                               'sim_robot.limits.velocity=1e6',
                               'sim_robot.limits.acceleration=1e9', 'run.duration=2'])
    with pytest.raises(FloatingPointError) as single:
        simulate(sc, seed=0)
    batch = simulate_batch(sc, [0])
    assert batch.metrics == [None]
    assert batch.diverged == [str(single.value)]
    assert batch.t_diverged[0] == pytest.approx(float(str(single.value).split('t=')[1][:-2]),
                                                abs=1e-9)


@pytest.mark.parametrize('args, message', [
    ({'seeds': []}, 'at least one seed'),
    ({'seeds': [0], 'keep': ['effort']}, "cannot keep \\['effort'\\]"),
])
def test_bad_batches_are_one_clear_error(args, message):
    sc = load_scenario('ros', ['run.duration=0.01'])
    with pytest.raises(ValueError, match=message):
        simulate_batch(sc, **args)


def test_the_continuous_mode_is_not_batched():
    with pytest.raises(ValueError, match='sampled mode'):
        simulate_batch(load_scenario('paper', ['run.duration=0.01']), [0])


def test_the_continuous_mode_runs_seed_by_seed_with_the_same_record():
    from robot_vib_ctrl.core import simulate_rows
    sc = load_scenario('paper', ['run.duration=0.3'])
    rows = simulate_rows(sc, [1, 2], keep=('x_tilde', 'q'))
    for b, seed in enumerate([1, 2]):
        single = simulate(sc, seed=seed)
        same_metrics(rows.metrics[b], run_metrics(single), tol=0)
        np.testing.assert_array_equal(rows.kept['x_tilde'][b], single.x_tilde)
        np.testing.assert_array_equal(rows.kept['q'][b], single.q)
    np.testing.assert_array_equal(rows.kept['t'], single.t)
    assert rows.diverged == [None, None]
    sampled = load_scenario('ros', ['run.duration=0.3'])
    assert simulate_rows(sampled, [1]).single == [False]           # the batch


def test_a_row_a_strict_limit_stops_keeps_the_single_runs_signals():
    sc = load_scenario('ros', ['sim_robot.limits.velocity=1.0', 'sim_robot.limits.policy=strict',
                               'run.duration=0.5'])
    batch = simulate_batch(sc, [1], keep=('x_tilde', 'qd_c'))
    single = simulate(sc, seed=1)
    assert batch.single == [True]
    np.testing.assert_array_equal(batch.kept['x_tilde'][0], single.x_tilde)
    np.testing.assert_array_equal(batch.kept['qd_c'][0], single.qd_c)


def test_hidden_joint_friction_acts_and_a_row_is_still_the_single_run():
    friction = ['sim_robot.friction.viscous=[2, 2, 1, 0.2, 0.2]',
                'sim_robot.friction.coulomb=[1.5, 1.5, 1, 0.2, 0.2]', 'run.duration=3']
    sc = load_scenario('ros', friction)
    batch = simulate_batch(sc, [2], keep=('x_tilde',))
    single = simulate(sc, seed=2)
    assert np.abs(batch.kept['x_tilde'][0] - single.x_tilde).max() <= 1e-9
    free = simulate(load_scenario('ros', ['run.duration=3']), seed=2)
    assert np.abs(free.x_tilde - single.x_tilde).max() > 1e-4          # it changes the motion
