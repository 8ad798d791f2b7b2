"""The adaptive NN controller (13)-(27): equations, feedthrough, projection, configuration."""

import numpy as np
import pytest

from robot_vib_ctrl.core import load_scenario, make_controller, SimRobot
from robot_vib_ctrl.core.control import adaptive as A
from robot_vib_ctrl.core.control.controller_base import limit_command


@pytest.fixture(scope='module')
def setup():
    sc = load_scenario('paper')
    return sc, make_controller(sc['controller']), SimRobot(sc['sim_robot'])


def test_psi_and_qd_r(rng):
    x = rng.normal(scale=0.1, size=3)
    varpi = np.full(3, 0.001)
    expected = 2.0 * np.exp(x ** 2 - varpi ** 2) * x          # (14) with varrho1 = 2
    assert np.allclose(A.psi(x, 2.0, varpi), expected)
    J = rng.normal(size=(3, 5))
    Jp = A.pinv(J, 0.0)
    assert np.allclose(J @ Jp, np.eye(3), atol=1e-12)
    xd = rng.normal(size=3)
    assert np.allclose(J @ A.qd_r(Jp, xd, np.ones(3), x), xd - x)   # (13): J qd_r = xd - psi


def test_update_laws_match_equations(rng):
    n = 5
    z, vt, gam4, lam4 = rng.normal(size=n), rng.normal(size=n), rng.random(n), rng.random(n)
    Ups = rng.normal(size=(n, n))
    rate = A.Upsilon_hat_rate(lam4, vt, z, gam4, Ups)
    for i in range(n):                                         # (27), column by column
        assert np.allclose(rate[:, i], lam4[i] * vt[i] * z - gam4[i] * Ups[:, i])
    U = 1.0 + rng.random(n)
    eps = np.full(n, 5.0)
    Ub = A.U_bar(U, z, eps)
    assert np.all(z * Ub >= 0)                                 # z^T U_bar >= 0 (Lemma 7 form)
    assert A.beta_hat_rate(10.0, z, Ub, 0.01, 0.04) == pytest.approx(10 * z @ Ub - 0.0004)


def test_network_bound_and_command_limit(rng):
    """U (23) is |S| + 1 for every joint; the limit scales uniformly and passes NaN on."""
    S = rng.random(7)
    assert np.allclose(A.U_vector(S, 5), np.linalg.norm(S) + 1.0, rtol=1e-15)
    u, factor = limit_command(np.array([1.0, -3.0, 0.5]), 2.0)
    assert factor == pytest.approx(2 / 3) and np.allclose(u, [2 / 3, -2.0, 1 / 3])
    u0 = np.array([1.0, -3.0])
    assert limit_command(u0, 0.0)[0] is u0 and limit_command(u0, 3.0)[1] == 1.0
    u, factor = limit_command(np.array([1.0, np.nan, 3.0]), 2.0)
    assert np.isnan(factor) and np.all(np.isnan(u))           # as np.max would: not hidden
    assert limit_command(np.zeros(0), 1.0)[1] == 1.0


def test_feedthrough_is_d_qdc_d_qd(setup):
    sc, ctrl, rob = setup
    m = rob.measure()
    c = ctrl.initial_state()
    x_des, xd_des = np.array([0.3, 0.2, 0.4]), np.array([0.0, 0.025, 0.05])
    qd = np.array([0.1, -0.2, 0.3, 0.05, 0.01])
    ev = ctrl.evaluate(m.q, qd, m.x, x_des, xd_des, c, feedthrough=True)
    K_v = ev.K_v
    assert ctrl.evaluate(m.q, qd, m.x, x_des, xd_des, c).K_v is None     # only when asked
    eps = 1e-7
    fd = np.column_stack([
        (ctrl.evaluate(m.q, qd + eps * e, m.x, x_des, xd_des, c).qd_c
         - ctrl.evaluate(m.q, qd - eps * e, m.x, x_des, xd_des, c).qd_c) / (2 * eps)
        for e in np.eye(5)])
    assert np.allclose(K_v, fd, rtol=1e-5, atol=1e-6)


def test_locked_joint_gets_zero_and_command_finite(setup):
    sc, ctrl, rob = setup
    m = rob.measure()
    ev = ctrl.evaluate(m.q, m.qd, m.x, np.array([0.3, 0.2, 0.4]), np.zeros(3),
                       ctrl.initial_state())
    assert ev.qd_c[4] == 0.0 and np.all(np.isfinite(ev.qd_c))
    assert np.abs(ev.qd_c[:4]).max() > 0
    assert ctrl.m_bar == 28 and ctrl.p == 4
    assert ctrl.labels() == [('theta_hat', 4), ('beta_hat', 1), ('Theta_hat', 28),
                             ('Upsilon_hat', 25)]


def test_the_null_space_term_moves_only_the_redundant_posture(rng):
    J = rng.normal(size=(3, 5))
    J[:, 4] = 0.0                                              # a locked joint's column
    Jp = A.pinv(J, 0.0)
    q, centre, active = rng.normal(size=5), rng.normal(size=5), np.array([1, 1, 1, 1, 0.0])
    v = A.null_space_velocity(J, Jp, q, centre, 2.0, active)
    assert np.abs(J @ v).max() < 1e-12                         # no task-space velocity
    assert v[4] == 0.0 and np.abs(v).max() > 0.1
    g = 2.0 * (centre - q) * active                            # the pull, projected:
    assert v @ v == pytest.approx(v @ g)                       # v = P g, P an orthogonal
    assert v @ g > 0                                           # projector: towards q_0
    assert np.all(A.null_space_velocity(J, Jp, centre, centre, 2.0, active) == 0)


def test_the_null_space_term_is_off_by_default_and_needs_its_posture():
    on = ['controller.null_space.gain=2', 'controller.null_space.centre=[0.6, 0.4, 0.2, 0, 0]']
    sc = load_scenario('ros', on)
    ctrl = make_controller(sc['controller'])
    off = make_controller(load_scenario('ros')['controller'])
    q, qd = np.array([0.1, 0.5, 0.3, 0.4, 0.0]), np.zeros(5)
    x, x_des, xd_des = np.array([0.3, 0.2, 0.4]), np.array([0.31, 0.2, 0.4]), np.zeros(3)
    c = ctrl.initial_state()
    a = ctrl.evaluate(q, qd, x, x_des, xd_des, c)
    b = off.evaluate(q, qd, x, x_des, xd_des, c)
    assert off.P.null_gain == 0 and not np.allclose(a.qd_r, b.qd_r)
    with pytest.raises(ValueError, match='null_space.centre is required'):
        make_controller(load_scenario('ros', on[:1])['controller'])


def test_initial_estimates_are_the_papers(setup):
    _, ctrl, _ = setup
    th, b, Th, U = ctrl.unpack(ctrl.initial_state())
    assert np.all(th == 0.5) and b == 0.04 and np.all(Th == 0.4)
    assert np.array_equal(U, 10 * np.eye(5))


def test_projection_bounds_estimates():
    sc = load_scenario('ros')
    ctrl = make_controller(sc['controller'])
    c = ctrl.initial_state() + 100.0
    c = ctrl.project(c)
    th, b, Th, U = ctrl.unpack(c)
    assert np.allclose(th, 1.5 * ctrl.kin.theta_true)
    assert b == 1.0 and np.all(Th == 1.0)
    assert np.all(np.diag(U) == 0.2) and np.all(U[~np.eye(5, dtype=bool)] == 0.02)


@pytest.mark.parametrize('override, message', [
    ('controller.varrho2=-1', 'controller.varrho2'),
    ('controller.varpi=[0.1, 0.2]', 'controller.varpi'),
    ('controller.eps=0', 'controller.eps'),
    ('controller.gamma_model=wrong', 'controller.gamma_model'),
    ('controller.locked_joints=[joint9]', 'locked_joints'),
    ('controller.rbf.width=0', 'rbf.width'),
    ('controller.type=magic', 'controller.type'),
    ('controller.Upsilon_hat0=nan', 'controller.Upsilon_hat0'),
])
def test_bad_controller_config_names_parameter(override, message):
    # refused where the scenario is loaded, or (sizes, joint names) where the controller is made
    with pytest.raises(ValueError, match=message):
        make_controller(load_scenario('paper', [override])['controller'])


@pytest.mark.parametrize('override, message', [
    ('sim_robot.inner_loop.K_d=[1, 2, 3]', 'inner_loop.K_d'),
    ('sim_robot.inner_loop.K_d=-10', 'inner_loop.K_d'),
    ('sim_robot.inner_loop.type=pd', 'inner_loop.type'),
    ('sim_robot.vibration.t_c=0.00033', 'physics_dt'),
    ('sim_robot.gamma_model=other', 'sim_robot.gamma_model'),
    ('sim_robot.initial_q=[0, 0]', 'initial_q'),
])
def test_bad_robot_config_names_parameter(override, message):
    with pytest.raises(ValueError, match=message):
        SimRobot(load_scenario('paper', [override])['sim_robot'])


def test_bad_override_and_unknown_config():
    with pytest.raises(ValueError, match='section.key=value'):
        load_scenario('paper', ['nonsense'])
    with pytest.raises(ValueError, match='section must be one of'):
        load_scenario('paper', ['robot.x=1'])
    with pytest.raises(FileNotFoundError, match='neither a file nor a shipped config'):
        load_scenario('no_such_config')
