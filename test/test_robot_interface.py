"""
The black-box robot's firmware in the core (robot_vib_ctrl.core.robot.robot_interface).

Limits that act offline, a protective stop that holds the arm on its brakes, a reset without a
jump, the measured effort, and the realtime tick statistics.  No DDS: the ROS tests drive the
same object.
"""

import numpy as np
import pytest

from robot_vib_ctrl.core import (
    Brakes,
    ControlPeriodError,
    default_holding_torque,
    load_scenario,
    RobotInterface,
    RobotMode,
    simulate,
    tick_stats_metrics,
    TickStats,
)

T = 1e-3
VELOCITY_LIMIT = 3.14        # the shipped scenarios' sim_robot.limits.velocity


def _robot(overrides=(), **kw):
    return RobotInterface(load_scenario('ros', list(overrides))['sim_robot'], T, **kw)


def _drive(robot, commands, record):
    """Tick by tick (delay 0): measure, record (t, q, qd), command ``commands(k, m)``."""
    for k in range(len(record), len(record) + commands.ticks):
        m = robot.measure()
        record.append((m.t, m.q, m.qd, robot.state))
        u = commands(k, m)
        if u is not None:
            robot.accept(u, m.t)
        robot.step_period()


class Commands:
    """A command stream for ``ticks`` ticks (None: silence)."""

    def __init__(self, ticks, fn):
        self.ticks, self.fn = ticks, fn

    def __call__(self, k, m):
        return self.fn(k, m)


def _arrays(record):
    t, q, qd, state = zip(*record, strict=True)
    return np.array(t), np.array(q), np.array(qd), list(state)


def test_limits_act_offline_and_unknown_limit_keys_are_refused():
    base = simulate(load_scenario('ros', ['run.duration=0.3']))
    shaped = simulate(load_scenario('ros', ['run.duration=0.3',
                                            'sim_robot.limits.velocity=0.5']))
    assert shaped.info['firmware']['max_applied_command'] <= 0.5 + 1e-12
    assert np.abs(base.qd_c).max() == pytest.approx(1.5)        # what the controller asks
    assert np.abs(shaped.q - base.q).max() > 1e-3               # ... and not what it gets
    strict = simulate(load_scenario('ros', ['run.duration=0.3', 'sim_robot.limits.velocity=0.1',
                                            'sim_robot.limits.policy=strict']))
    assert strict.info['firmware']['faults'] == ['velocity limit: |qd_c| = 1.5 > 0.1 rad/s']
    assert [m for _, m in strict.modes] == [
        'RUNNING', 'FAULT: velocity limit: |qd_c| = 1.5 > 0.1 rad/s']
    assert strict.info['firmware']['rejected']['limit'] == 1
    with pytest.raises(ValueError, match=r'unknown parameter sim_robot.limits.velocty \(did '
                                         r'you mean sim_robot.limits.velocity\?\)'):
        simulate(load_scenario('ros', ['run.duration=0.01', 'sim_robot.limits.velocty=3']))
    with pytest.raises(ValueError, match='run.mode continuous has none'):
        simulate(load_scenario('paper', ['run.duration=0.01', 'sim_robot.limits.velocity=1']))


def test_default_firmware_changes_nothing_the_controller_commands():
    r = simulate(load_scenario('ros', ['run.duration=0.5']))
    fw = r.info['firmware']
    assert fw['rejected_total'] == 0 and fw['faults'] == [] and fw['robot_mode'] == 'RUNNING'
    assert fw['max_applied_command'] == pytest.approx(np.abs(r.qd_c).max(), abs=1e-12)


def test_a_period_that_is_no_multiple_of_the_physics_step_is_refused():
    with pytest.raises(ControlPeriodError, match='not a multiple'):
        RobotInterface(load_scenario('ros')['sim_robot'], 1 / 300)


@pytest.mark.parametrize('stop', ['silence', 'non_finite'])
def test_the_protective_stop_holds_the_arm_where_it_stopped(stop):
    """
    Check that the protective stop holds the arm where it stopped.

    The failing case of issue 8: the arm is moved away from its initial pose (joint 2 lifted
    at 0.5 rad/s, joint 3 at -0.3 rad/s for 1 s), then the commands stop.  Without brakes the
    PI loop (30) with a frozen q_c let it fall ~3 rad at up to 2.6 rad/s.
    """
    robot = _robot(watchdog_timeout=0.05)
    record = []
    move = np.array([0.2, 0.5, -0.3, 0.0, 0.0])
    _drive(robot, Commands(1000, lambda k, m: move), record)
    q_moved = record[-1][1]
    assert np.abs(q_moved - record[0][1]).max() > 0.4             # it went somewhere
    bad = np.full(5, np.nan) if stop == 'non_finite' else None

    def stopped(k, m):
        robot.watchdog(m.t, 'no valid command for 0.05 s')        # the node's wall-time check
        return bad
    _drive(robot, Commands(10_200, stopped), record)
    t, q, qd, state = _arrays(record)
    fault = state.index(RobotMode.FAULT)
    assert RobotMode.DECELERATING in state[:fault]                # a ramp, then the fault
    assert 0.05 < t[fault] - 1.0 < 0.2                            # 0.5 rad/s at 20 rad/s^2
    assert np.abs(qd).max() < VELOCITY_LIMIT                      # at any time, stopping too
    hold = t >= t[fault] + 0.1
    assert t[hold][-1] - t[hold][0] >= 10.0
    drift = np.abs(q[hold] - q[hold][0]).max(axis=0)
    assert np.all(drift <= 1e-3), drift                           # held under the vibration
    # where it stopped: 50 ms of watchdog, the ramp, the hidden loop's lag and the brake slide
    assert np.abs(q[hold][0] - q_moved).max() < 0.15
    assert robot.braked
    reason = robot.supervisor.faults[0]
    if stop == 'non_finite':
        assert reason.startswith('watchdog after 50 rejected commands (non-finite): ')
    else:
        assert reason == 'watchdog: no valid command for 0.05 s'


def test_reset_releases_the_brakes_at_the_first_command_without_a_jump():
    robot = _robot()
    record = []
    _drive(robot, Commands(800, lambda k, m: np.array([0.0, 0.4, 0.0, 0.0, 0.0])), record)
    robot.trip('test stop')
    _drive(robot, Commands(1000, lambda k, m: None), record)
    assert robot.state is RobotMode.FAULT and robot.braked
    ok, message = robot.reset(robot.t)
    assert ok and 'brakes hold until the first command' in message, message
    _drive(robot, Commands(200, lambda k, m: None), record)      # RUNNING, nobody commands
    assert robot.state is RobotMode.RUNNING and robot.braked
    q_brake = record[-1][1]
    _drive(robot, Commands(300, lambda k, m: np.zeros(5)), record)
    assert not robot.braked                                      # opened by the command
    t, q, qd, _ = _arrays(record)
    after = t > t[-301] - 1e-9
    assert np.abs(q[after][0] - q_brake).max() == 0.0            # no jump at the release
    assert np.abs(q[after][:20] - q_brake).max() < 1e-4          # the loop took the load
    # then zero velocity commanded: the soft PI loop (30) holds as well as it does at t = 0
    assert np.abs(qd[after]).max() < 0.05


def test_a_weak_brake_slips_under_gravity_and_a_moving_joint_slides_to_rest():
    sc = load_scenario('ros', ['sim_robot.vibration.enabled=false'])
    sim_params = sc['sim_robot']
    robot = RobotInterface(dict(sim_params, brakes={'torque': [50, 5, 50, 50, 50]}), T)
    m0 = robot.measure()
    robot.trip('test')                                   # at rest: FAULT at once, brakes on
    for _ in range(200):
        robot.measure()
        robot.step_period()
    m = robot.measure()
    assert robot.braked
    assert m.q[1] < m0.q[1] - 0.1                        # joint 2 (G ~ 21 N m > 5 N m) falls
    np.testing.assert_array_equal(m.q[[0, 2, 3, 4]], m0.q[[0, 2, 3, 4]])   # the others hold
    desc = robot.sim.robot.desc
    torque = default_holding_torque(desc)
    rng = np.random.default_rng(3)
    g_max = np.abs([robot.sim.robot.gravity(q) for q in rng.uniform(-3, 3, (500, 5))]).max(0)
    assert np.all(torque >= 2 * g_max)                   # twice any static load
    brakes = Brakes(torque)
    brakes.engage(np.array([0.0, 1.0, 0.0, 0.0, 0.0]))
    q, qd = m0.q, np.array([0.0, 1.0, 0.0, 0.0, 0.0])
    for _k in range(100):
        q, qd = brakes.step(robot.sim.robot, robot.sim.gamma, np.zeros(3), q, qd, 5e-4)
        if not qd.any():
            break
    assert not qd.any() and brakes.locked.all() and _k < 50    # at rest within 25 ms


def test_effort_is_a_sensor_reading_not_the_hidden_torque():
    """
    Check that the effort is a sensor reading, not the hidden torque.

    The least-squares fit of issue 8 on 5 s of public data: with the exact torque it
    recovers K_d = K_i = 10 to 1e-14 N m; the sensor leaves the residual at its noise.
    """
    robot = _robot()
    rng = np.random.default_rng(0)
    f, phase = rng.uniform(0.2, 2.0, 5), rng.uniform(0, 6, 5)
    N = 5000
    rows, held, Q = [], np.zeros(5), np.zeros(5)
    for k in range(N):
        m = robot.measure()
        rows.append((m.q, m.qd, held.copy(), Q.copy(), m.effort, m.tau))
        u = 0.3 * np.sin(f * k * T + phase)
        u[4] = 0.0
        robot.accept(u, m.t)
        robot.step_period()
        Q, held = Q + T * u, u                  # what the user sent: q_c = q_c(0) + int u
    q, qd, u_held, Q, effort, tau = (np.array(v)[1:] for v in zip(*rows, strict=True))
    noise = robot.sim.effort_sensor.noise_std
    for j in range(4):
        A = np.column_stack([u_held[:, j] - qd[:, j], Q[:, j] - q[:, j], np.ones(N - 1)])
        for y, lo, hi in ((tau[:, j], 0.0, 1e-10), (effort[:, j], 0.8 * noise, 2.0 * noise)):
            sol, *_ = np.linalg.lstsq(A, y, rcond=None)
            rms = np.sqrt(np.mean((A @ sol - y) ** 2))
            assert lo <= rms <= hi, (j, rms)
            if hi < 1e-9:
                np.testing.assert_allclose(sol[:2], [10.0, 10.0], rtol=1e-9)
    none = _robot(['sim_robot.effort_sensor.type=none']).measure()
    assert none.effort.shape == (0,)
    with pytest.raises(ValueError, match='effort_sensor.noise_std must be >= 0'):
        _robot(['sim_robot.effort_sensor.noise_std=-1'])
    with pytest.raises(ValueError, match=r'unknown parameter sim_robot.effort_sensor.bias \(did '
                                         r'you mean sim_robot.effort_sensor.bias_std\?\)'):
        _robot(['sim_robot.effort_sensor.bias=1'])


def test_delay_queue_gives_the_same_numbers_in_either_call_order():
    """
    Check that the delay queue gives the same numbers in either call order.

    Delay 1: the period's command is known before the new one arrives, so the node may
    integrate first (pipelining); both orders hold u_{k-1} in period k.
    """
    a, b = _robot(delay_periods=1), _robot(delay_periods=1)
    rng = np.random.default_rng(1)
    held = []
    for k in range(50):
        u = rng.uniform(-0.5, 0.5, 5)
        a.measure(), b.measure()
        a.accept(u, k * T)
        held.append(a.step_period().copy())
        b.step_period()
        b.accept(u, k * T)
    np.testing.assert_array_equal(a.sim.y, b.sim.y)
    np.testing.assert_array_equal(held[0], 0.0)              # u_{-1} = 0
    assert a.superseded == 0 and a.commands == 50


def test_realtime_tick_statistics_batches_and_summary():
    robot = _robot()
    robot.record_tick(0.0)                                 # before the first command: not counted
    assert len(robot.tick_stats) == 0
    wall, batches = 0.0, []
    for k in range(250):
        robot.measure()
        if k % 3:                                          # every third tick without a command
            robot.accept(np.zeros(5), wall)
        wall += T + (0.0006 if k == 100 else 0.0)               # one late tick
        robot.record_tick(wall)
        robot.step_period()
        batch = robot.tick_stats.batch()
        if batch is not None:
            batches.append(batch)
    assert [b[0][1].size for b in batches] == [100, 100]
    batches.append(robot.tick_stats.batch(final=True))
    assert robot.tick_stats.batch(final=True) is None and robot.tick_stats.pending == 0
    seg = {label: np.concatenate([dict(b)[label] for b in batches]) for label, _ in batches[0]}
    assert seg['t'].size == 249 and seg['fresh'].sum() == 166
    assert np.isnan(seg['tick_interval'][0])
    summary = robot.tick_stats.summary()
    assert summary == tick_stats_metrics(seg['t'], seg['fresh'], seg['command_age'],
                                         seg['tick_interval'])
    assert summary['late_ticks'] == 1 and summary['measured_ticks'] == 249
    assert summary['period_late_ticks'] == 0                # 1.6 periods: late, not a period
    empty = TickStats().summary()
    assert empty['measured_ticks'] == 0 and empty['fresh_ratio'] is None


def test_watchdog_changes_at_runtime_are_guarded():
    robot = _robot(watchdog_timeout=0.05)
    with pytest.raises(ValueError, match='refused while the robot is RUNNING: it would switch '
                                         'the watchdog off'):
        robot.set_watchdog_timeout(0.0)
    with pytest.raises(ValueError, match='is below 0.01 s'):
        robot.set_watchdog_timeout(0.005)
    assert robot.set_watchdog_timeout(0.2) == 'watchdog_timeout 0.05 s -> 0.2 s (RUNNING)'
    robot.trip('test')
    assert robot.set_watchdog_timeout(0.0).startswith('watchdog_timeout 0.2 s -> 0 s (FAULT')
    with pytest.raises(ValueError, match='must be >= 0'):
        robot.set_watchdog_timeout(-1.0)


def test_offline_reset_is_the_operators_request_at_a_tick():
    """
    Check that simulate(resets=...) is /sim_robot/reset at a tick.

    A strict velocity limit below the controller's 1.5 rad/s stops the robot at once, the
    brakes hold, the reset clears the fault, and the next command (1.5 rad/s again) stops it
    again.
    """
    sc = load_scenario('ros', ['run.duration=1.0', 'sim_robot.limits.policy=strict',
                               'sim_robot.limits.velocity=1.4'])
    r = simulate(sc, resets=[0.5])
    assert r.info['resets'][0]['success'] and r.info['resets'][0]['t'] == pytest.approx(0.5)
    assert [m.split(':')[0] for _, m in r.modes] == ['RUNNING', 'FAULT', 'RUNNING', 'FAULT']
    held = (r.t > 0.01) & (r.t < 0.5)
    assert np.abs(r.qd[held]).max() == 0.0                     # braked after the first stop
    assert r.info['firmware']['rejected']['limit'] == 2
