"""
The paper's adaptive neural task-space velocity controller, eqs. (13)-(27).

The controller sees only what a user of a closed robot has: measured q, qd, the task-space
position x, the reference x_des and xd_des, and the nominal DH table.  It never sees the inner
loop.  Each equation is one function below; :class:`AdaptiveNNController` composes them.
"""

from dataclasses import dataclass
from typing import Any, Mapping, NamedTuple

from numba import njit
import numpy as np
from numpy.typing import NDArray

from ..config.params import section
from ..config.schema import Section
from ..model.arm import describe
from ..model.kernels import excitation_G, excitation_Q, kinematic_terms, mtv, mv
from ..model.regressors import ExcitationRegressor, KinematicRegressor, make_gamma, UnitJacobians
from ..model.robot import Robot
from .controller_base import Evaluation, limit_command, pinv
from .rbf import rbf_basis, RBFNetwork

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


# --------------------------------------------------------------------------- equations
# The equations, pinv and the model kernels adaptive_law calls are inline='always': numba
# inlines them into adaptive_law instead of compiling each as its own module that the caller
# links and optimises again (a cold start 2 s shorter, the same steps; docs/realtime.md).

@njit(cache=True, inline='always')
def psi(x_tilde: FloatArray, varrho1: float, varpi: FloatArray) -> FloatArray:
    """
    Evaluate the performance function (14): ``varrho1 diag(exp(x~_j^2 - varpi_j^2)) x~``.

    Parameters
    ----------
    x_tilde : ndarray, shape (3,)
        Task-space error ``x - x_des`` [m].
    varrho1 : float
        Gain of (14), > 0.
    varpi : ndarray, shape (3,)
        Error bounds varpi_j of (14) [m] (numerically: the exponent takes metres as numbers).

    Returns
    -------
    ndarray, shape (3,)
        psi(x~) [m].

    """
    return varrho1 * np.exp(x_tilde ** 2 - varpi ** 2) * x_tilde


@njit(cache=True, inline='always')
def qd_r(J_hat_pinv: FloatArray, xd_des: FloatArray, varrho0: FloatArray,
         psi_x: FloatArray) -> FloatArray:
    """
    Return the joint reference velocity (13): ``qd_r = J_hat^+ (xd_des - varrho0 psi(x~))``.

    Parameters
    ----------
    J_hat_pinv : ndarray, shape (n, 3)
        Pseudo-inverse of the estimated Jacobian [rad/m].
    xd_des : ndarray, shape (3,)
        Desired task velocity [m/s].
    varrho0 : ndarray, shape (3,)
        Task-space gains of (13) [1/s].
    psi_x : ndarray, shape (3,)
        psi(x~) of (14) [m].

    Returns
    -------
    ndarray, shape (n,)
        qd_r [rad/s].

    """
    return mv(J_hat_pinv, xd_des - varrho0 * psi_x)


@njit(cache=True, inline='always')
def null_space_velocity(J_hat: FloatArray, J_hat_pinv: FloatArray, q: FloatArray,
                        q_centre: FloatArray, gain: float, active: FloatArray) -> FloatArray:
    """
    Return the posture velocity ``(I - J_hat^+ J_hat) k (q_0 - q)``: not in the paper.

    A joint-centring term in the null space of the estimated Jacobian, added to qd_r (13), so
    that the redundant joints keep the posture q_0 instead of drifting (towards singular poses
    over long runs) while the task error sees none of it (exactly with the plain
    pseudo-inverse; with damping up to its O(damping) leak).  Locked joints get no pull.

    Parameters
    ----------
    J_hat : ndarray, shape (3, n)
        Estimated Jacobian [m/rad].
    J_hat_pinv : ndarray, shape (n, 3)
        Its (damped) pseudo-inverse [rad/m].
    q : ndarray, shape (n,)
        Joint positions [rad].
    q_centre : ndarray, shape (n,)
        The posture q_0 [rad].
    gain : float
        k [1/s].
    active : ndarray, shape (n,)
        1 for commanded joints, 0 for locked ones.

    Returns
    -------
    ndarray, shape (n,)
        The velocity added to qd_r [rad/s].

    """
    g = gain * (q_centre - q) * active
    return g - mv(J_hat_pinv, mv(J_hat, g))


@njit(cache=True, inline='always')
def z_error(qd: FloatArray, qd_ref: FloatArray) -> FloatArray:
    """
    Return the joint velocity tracking error (15): ``z = qd - qd_r``.

    Parameters
    ----------
    qd : ndarray, shape (n,)
        Measured joint velocities [rad/s].
    qd_ref : ndarray, shape (n,)
        qd_r of (13) [rad/s].

    Returns
    -------
    ndarray, shape (n,)
        z [rad/s].

    """
    return qd - qd_ref


@njit(cache=True, inline='always')
def U_vector(S: FloatArray, n: int) -> FloatArray:
    """
    Return the network bound (23): ``U_i = |S_i(Z_bar)| + 1``, one network shared by n joints.

    Parameters
    ----------
    S : ndarray, shape (nodes,)
        RBF activations S(Z_bar) of (3), Z_bar = (q, qd_r).
    n : int
        Number of joints.

    Returns
    -------
    ndarray, shape (n,)
        U (dimensionless).

    """
    s2 = 0.0                                      # a loop, not np.linalg.norm or np.full:
    for k in range(S.shape[0]):                   # less to compile (docs/realtime.md)
        s2 += S[k] * S[k]
    U = np.empty(n)
    U[:] = np.sqrt(s2) + 1.0
    return U


@njit(cache=True, inline='always')
def U_bar(U: FloatArray, z: FloatArray, eps: FloatArray) -> FloatArray:
    """
    Return the smoothed bound (22): ``U_bar_i = U_i tanh(U_i z_i / eps_i)``.

    Parameters
    ----------
    U : ndarray, shape (n,)
        U_i of (23).
    z : ndarray, shape (n,)
        Velocity error (15) [rad/s].
    eps : ndarray, shape (n,)
        epsilon_i of (22) [rad/s], > 0.

    Returns
    -------
    ndarray, shape (n,)
        U_bar (dimensionless).

    """
    return U * np.tanh(U * z / eps)


@njit(cache=True, inline='always')
def vartheta(beta_hat: float, Ub: FloatArray, J_hat: FloatArray, x_tilde: FloatArray,
             Q_Theta: FloatArray, varrho2: float) -> FloatArray:
    """
    Return vartheta (20): ``beta_hat U_bar + J_hat^T x~ + Q(q, z) Theta_hat / (4 varrho2)``.

    Parameters
    ----------
    beta_hat : float
        Estimate of (25).
    Ub : ndarray, shape (n,)
        U_bar of (22).
    J_hat : ndarray, shape (3, n)
        Estimated Jacobian [m/rad].
    x_tilde : ndarray, shape (3,)
        Task-space error [m].
    Q_Theta : ndarray, shape (n,)
        ``Q(q, z) Theta_hat`` of (8).
    varrho2 : float
        Gain of (20) and (26), > 0.

    Returns
    -------
    ndarray, shape (n,)
        vartheta: the terms the paper sums, in their mixed units (the law takes them as
        numbers).

    """
    return beta_hat * Ub + mtv(J_hat, x_tilde) + Q_Theta / (4.0 * varrho2)


@njit(cache=True, inline='always')
def qd_c(qd_ref: FloatArray, Upsilon_hat: FloatArray, vt: FloatArray) -> FloatArray:
    """
    Return the velocity command (19): ``qd_c = qd_r - Upsilon_hat vartheta``.

    Parameters
    ----------
    qd_ref : ndarray, shape (n,)
        qd_r of (13) [rad/s].
    Upsilon_hat : ndarray, shape (n, n)
        Estimate of (27).
    vt : ndarray, shape (n,)
        vartheta of (20).

    Returns
    -------
    ndarray, shape (n,)
        qd_c [rad/s], before locked joints are zeroed.

    """
    return qd_ref - mv(Upsilon_hat, vt)


@njit(cache=True, inline='always')
def theta_hat_rate(lam1: float, Y: FloatArray, x_tilde: FloatArray, gam1: float,
                   theta_hat: FloatArray) -> FloatArray:
    """
    Return the rate (24) of theta_hat: ``lambda1 Y^T(q, qd) x~ - gamma1 theta_hat``.

    Parameters
    ----------
    lam1 : float
        Adaptation gain lambda_1.
    Y : ndarray, shape (3, p)
        Kinematic regressor of (6): ``J(q, theta) qd = Y(q, qd) theta`` [1/s].
    x_tilde : ndarray, shape (3,)
        Task-space error [m].
    gam1 : float
        Leakage gamma_1 [1/s].
    theta_hat : ndarray, shape (p,)
        Kinematic parameter estimates [m].

    Returns
    -------
    ndarray, shape (p,)
        d theta_hat / dt [m/s].

    """
    return lam1 * mtv(Y, x_tilde) - gam1 * theta_hat


@njit(cache=True, inline='always')
def beta_hat_rate(lam2: float, z: FloatArray, Ub: FloatArray, gam2: float,
                  beta_hat: float) -> float:
    """
    Return the rate (25) of beta_hat: ``lambda2 z^T U_bar - gamma2 beta_hat``.

    Parameters
    ----------
    lam2 : float
        Adaptation gain lambda_2.
    z : ndarray, shape (n,)
        Velocity error (15) [rad/s].
    Ub : ndarray, shape (n,)
        U_bar of (22).
    gam2 : float
        Leakage gamma_2 [1/s].
    beta_hat : float
        Estimate.

    Returns
    -------
    float
        d beta_hat / dt [1/s].

    """
    return lam2 * np.dot(z, Ub) - gam2 * beta_hat


@njit(cache=True, inline='always')
def Theta_hat_rate(lam3: float, varrho2: float, Q: FloatArray, z: FloatArray, gam3: float,
                   Theta_hat: FloatArray) -> FloatArray:
    """
    Return the rate (26) of Theta_hat: ``lambda3 / (4 varrho2) Q^T(q, z) z - gamma3 Theta_hat``.

    Parameters
    ----------
    lam3 : float
        Adaptation gain lambda_3 (the paper leaves it 1).
    varrho2 : float
        Gain of (20) and (26), > 0.
    Q : ndarray, shape (n, m_bar)
        Excitation regressor Q(q, z) of (8).
    z : ndarray, shape (n,)
        Velocity error (15) [rad/s].
    gam3 : float
        Leakage gamma_3 [1/s].
    Theta_hat : ndarray, shape (m_bar,)
        Estimate.

    Returns
    -------
    ndarray, shape (m_bar,)
        d Theta_hat / dt [1/s].

    """
    return lam3 / (4.0 * varrho2) * mtv(Q, z) - gam3 * Theta_hat


@njit(cache=True, inline='always')
def Upsilon_hat_rate(lam4: FloatArray, vt: FloatArray, z: FloatArray, gam4: FloatArray,
                     Upsilon_hat: FloatArray) -> FloatArray:
    """
    Return the rate (27) of Upsilon_hat, all columns at once.

    Column i is ``lambda4i vartheta_i z - gamma4i Upsilon_hat_i``.

    Parameters
    ----------
    lam4 : ndarray, shape (n,)
        Adaptation gains lambda_4i.
    vt : ndarray, shape (n,)
        vartheta of (20).
    z : ndarray, shape (n,)
        Velocity error (15) [rad/s].
    gam4 : ndarray, shape (n,)
        Leakages gamma_4i [1/s].
    Upsilon_hat : ndarray, shape (n, n)
        Estimate.

    Returns
    -------
    ndarray, shape (n, n)
        d Upsilon_hat / dt [1/s].

    """
    # Loops, not ``np.outer(z, lam4 * vt) - Upsilon_hat * gam4``: the same operations in the
    # same order, at a fraction of the compile time (docs/realtime.md, cold start).
    n = z.shape[0]
    w = lam4 * vt
    out = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            out[i, j] = z[i] * w[j] - Upsilon_hat[i, j] * gam4[j]
    return out


@njit(cache=True, inline='always')
def _square(c: FloatArray, start: int, n: int) -> FloatArray:
    """Return ``c[start:start + n*n].reshape(n, n)`` as a new array, by index loops."""
    out = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            out[i, j] = c[start + i * n + j]
    return out


class LawConfig(NamedTuple):
    """
    The constant part of the law, as the compiled :func:`adaptive_law` takes it.

    Gains of Sec. III (the paper's symbols), the RBF network (3), the grouping of the
    excitation regressor (8) and the joints commanded.
    """

    p: int                  # kinematic parameters theta
    iu0: IntArray           # (k, l) of the columns of Q (8): Theta = (p_k p_l)_{k <= l}
    iu1: IntArray
    varpi: FloatArray       # (14), (3,)
    varrho0: FloatArray     # (13), (3,)
    varrho1: float          # (14)
    varrho2: float          # (20), (26)
    eps: FloatArray         # (22), (n,)
    lam1: float             # (24)
    lam2: float             # (25)
    lam3: float             # (26)
    lam4: FloatArray        # (27), (n,)
    gam1: float             # (24)
    gam2: float             # (25)
    gam3: float             # (26)
    gam4: FloatArray        # (27), (n,)
    centres: FloatArray     # RBF centres of (3), (nodes, 2n)
    inv_eta2: float         # 1 / width^2 of (3)
    damping: float          # not in the paper: damped J_hat^+ of (13)
    active: FloatArray      # 1 for commanded joints, 0 for locked ones (qd_c5 = 0 of Sec. V)
    k_null: float           # not in the paper: gain of null_space_velocity (0: off)
    q_null: FloatArray      # its posture q_0, (n,)


@njit(cache=True)
def adaptive_law(q, qd, x, x_des, xd_des, c, units, B, cfg):
    """
    Evaluate the whole law (13)-(27) at one instant, from the equation functions above.

    (16)-(18) and (21) belong to the analysis: no code.  Not in the paper, and off unless
    configured: the damping of J_hat^+, locked joints and :func:`null_space_velocity`.

    Parameters
    ----------
    q, qd : ndarray, shape (n,)
        Measured joint positions [rad] and velocities [rad/s].
    x, x_des : ndarray, shape (3,)
        Measured and desired end-effector position [m].
    xd_des : ndarray, shape (3,)
        Desired velocity [m/s].
    c : ndarray, shape (p + 1 + m_bar + n*n,)
        Flat estimates ``[theta_hat, beta_hat, Theta_hat, Upsilon_hat (row-major)]``.
    units : ndarray, shape (k, n, 3)
        Unit Jacobians of the kinematic vectors (the first ``cfg.p``) and of the excitation's,
        for (6).
    B : ndarray
        Basis of Gamma(q) for (8), as the Gamma model gives it.
    cfg : LawConfig
        Gains, network and grouping.

    Returns
    -------
    qd_c : ndarray, shape (n,)
        Command (19) [rad/s], locked joints zero.
    rate : ndarray, shape like ``c``
        d c / dt of (24)-(27).
    x_tilde : ndarray, shape (3,)
        Task-space error [m].
    z : ndarray, shape (n,)
        Velocity error (15) [rad/s].
    qd_r : ndarray, shape (n,)
        Reference velocity (13) [rad/s].
    U : ndarray, shape (n,)
        U_i of (23).

    """
    n, m, p = q.shape[0], cfg.iu0.shape[0], cfg.p
    theta_hat = c[:p].copy()
    beta_hat = c[p]
    Theta_hat = c[p + 1:p + 1 + m].copy()
    Ups = _square(c, p + 1 + m, n)
    J_hat, Y = kinematic_terms(units, theta_hat, qd)
    x_tilde = x - x_des
    J_pinv = pinv(J_hat, cfg.damping)
    qdr = qd_r(J_pinv, xd_des, cfg.varrho0, psi(x_tilde, cfg.varrho1, cfg.varpi))
    if cfg.k_null > 0.0:                          # not in the paper: the posture term
        qdr = qdr + null_space_velocity(J_hat, J_pinv, q, cfg.q_null, cfg.k_null, cfg.active)
    z = z_error(qd, qdr)
    Zb = np.empty(2 * n)                          # (q, qd_r), a loop for np.concatenate
    for i in range(n):
        Zb[i], Zb[n + i] = q[i], qdr[i]
    U = U_vector(rbf_basis(Zb, cfg.centres, cfg.inv_eta2), n)
    Ub = U_bar(U, z, cfg.eps)
    Q = excitation_Q(B, z, cfg.iu0, cfg.iu1)
    vt = vartheta(beta_hat, Ub, J_hat, x_tilde, mv(Q, Theta_hat), cfg.varrho2)
    u = qd_c(qdr, Ups, vt) * cfg.active
    # Index loops, not slice assignment, fill rate: the latter compiles numba's shape-error
    # formatting (docs/realtime.md, cold start).
    rate = np.empty(c.shape[0])
    r_theta = theta_hat_rate(cfg.lam1, Y, x_tilde, cfg.gam1, theta_hat)
    r_Theta = Theta_hat_rate(cfg.lam3, cfg.varrho2, Q, z, cfg.gam3, Theta_hat)
    r_Ups = Upsilon_hat_rate(cfg.lam4, vt, z, cfg.gam4, Ups)
    for i in range(p):
        rate[i] = r_theta[i]
    rate[p] = beta_hat_rate(cfg.lam2, z, Ub, cfg.gam2, beta_hat)
    for i in range(m):
        rate[p + 1 + i] = r_Theta[i]
    for i in range(n):
        for j in range(n):
            rate[p + 1 + m + i * n + j] = r_Ups[i, j]
    return u, rate, x_tilde, z, qdr, U


@njit(cache=True)
def feedthrough_gain(c, B, U, z, cfg):
    """
    Return ``K_v = d qd_c / d qd`` of the law at one instant: not in the paper.

    ``-Upsilon_hat (beta_hat diag(U^2/eps sech^2(U z/eps)) + G / (4 varrho2))`` with
    ``Q(q, z) Theta_hat = G z``, locked rows zero: the direct gain that the continuous mode's
    implicit step needs and that limits sampled implementations (docs/model.md).

    Parameters
    ----------
    c : ndarray
        Flat estimates, as :func:`adaptive_law` takes them.
    B : ndarray
        Basis of Gamma(q).
    U : ndarray, shape (n,)
        U_i of (23) at this instant.
    z : ndarray, shape (n,)
        Velocity error (15) [rad/s].
    cfg : LawConfig
        Gains, network and grouping.

    Returns
    -------
    ndarray, shape (n, n)
        K_v (dimensionless: rad/s per rad/s).

    """
    n, m, p = z.shape[0], cfg.iu0.shape[0], cfg.p
    beta_hat = c[p]
    Theta_hat = c[p + 1:p + 1 + m].copy()
    Ups = _square(c, p + 1 + m, n)
    D = excitation_G(B, Theta_hat, cfg.iu0, cfg.iu1) / (4.0 * cfg.varrho2)
    for i in range(n):
        D[i, i] += beta_hat * U[i] ** 2 / cfg.eps[i] / np.cosh(U[i] * z[i] / cfg.eps[i]) ** 2
    K_v = -(Ups @ D)
    for i in range(n):
        for j in range(n):
            K_v[i, j] *= cfg.active[i]
    return K_v


@njit(cache=True)
def adaptive_step_rows(dt, Q, QD, X, x_des, xd_des, C, units, B, cfg, command_limit, lo, hi):
    """
    Take the sampled step of :func:`adaptive_law` for each arm of a batch, compiled.

    Per row as :meth:`AdaptiveNNController.step`: the law, the command limit, one Euler step of
    the estimates over ``dt`` and the box ``[lo, hi]`` (infinite: no projection).

    Parameters
    ----------
    dt : float
        Sample period [s].
    Q, QD : ndarray, shape (N, n)
        Joint positions [rad] and velocities [rad/s].
    X : ndarray, shape (N, 3)
        Measured end-effector positions [m].
    x_des, xd_des : ndarray, shape (3,)
        Reference [m] and its velocity [m/s].
    C : ndarray, shape (N, dim)
        Estimates.
    units : ndarray, shape (N, k, n, 3)
        Unit Jacobians per arm.
    B : ndarray, shape (N, ...)
        Basis of Gamma(q) per arm.
    cfg : LawConfig
        Gains, network and grouping.
    command_limit : float
        Largest |qd_ci| (0: none) [rad/s].
    lo, hi : ndarray, shape (dim,)
        Box of the estimates.

    Returns
    -------
    U : ndarray, shape (N, n)
        Commands [rad/s].
    C_next : ndarray, shape (N, dim)
        Next estimates.

    """
    U = np.empty(Q.shape)
    C_next = np.empty(C.shape)
    for b in range(Q.shape[0]):
        u, rate, _, _, _, _ = adaptive_law(Q[b], QD[b], X[b], x_des, xd_des, C[b], units[b],
                                           B[b], cfg)
        u_lim = limit_command(u, command_limit)[0]
        c_next = np.minimum(np.maximum(C[b] + dt * rate, lo), hi)
        for j in range(u_lim.shape[0]):           # loops, not row assignment (cold start)
            U[b, j] = u_lim[j]
        for j in range(c_next.shape[0]):
            C_next[b, j] = c_next[j]
    return U, C_next


# --------------------------------------------------------------------------- parameters

@dataclass(frozen=True)
class Bounds:
    """Box projection of the estimates (sampled mode; None = no projection, the paper)."""

    theta: tuple[FloatArray, FloatArray]
    beta: tuple[float, float]
    Theta_abs: float
    Upsilon_diag: tuple[float, float]
    Upsilon_offdiag_abs: float


@dataclass(frozen=True)
class AdaptiveParams:
    """
    Design parameters and initial estimates of Sec. III / V.1.

    Vector gains have r = 3 (task) or n (joint) entries; see ``config/*.yaml`` for meanings.
    """

    varpi: FloatArray
    varrho0: FloatArray
    varrho1: float
    varrho2: float
    eps: FloatArray
    lam1: float
    lam2: float
    lam3: float
    lam4: FloatArray
    gam1: float
    gam2: float
    gam3: float
    gam4: FloatArray
    theta_hat0: FloatArray | float
    beta_hat0: float
    Theta_hat0: float
    Upsilon_hat0: FloatArray
    rbf_nodes: int
    rbf_span: float
    rbf_width: float
    gamma_model: str
    locked: tuple[str, ...]
    pinv_damping: float
    command_limit: float
    bounds: Bounds | None
    null_gain: float = 0.0
    null_centre: FloatArray | None = None

    @classmethod
    def from_mapping(cls, p: Mapping[str, Any], n: int,
                     theta_nominal: FloatArray) -> 'AdaptiveParams':
        """
        Validate and build from the ``controller`` section.

        Defaults and ranges are :mod:`robot_vib_ctrl.core.config.schema`'s; every error names its
        parameter.
        """
        S = Section('controller')
        theta0 = S.get(p, 'theta_hat0')
        if isinstance(theta0, str):
            if theta0 != 'nominal':
                raise ValueError("parameter controller.theta_hat0 must be numbers or 'nominal'")
            delta = S.scalar(p, 'theta_perturbation')
            sign = np.where(np.arange(len(theta_nominal)) % 2 == 0, 1.0, -1.0)
            theta0 = theta_nominal * (1.0 + delta * sign) if delta else theta_nominal.copy()
        else:
            theta0 = S.vector(p, 'theta_hat0', len(theta_nominal))
        rbf, proj, null = section(p, 'rbf'), section(p, 'projection'), section(p, 'null_space')
        R, B, N = S.sub('rbf'), S.sub('projection'), S.sub('null_space')
        centre = None if N.get(null, 'centre') is None else N.vector(null, 'centre', n)
        if N.scalar(null, 'gain') > 0 and centre is None:
            raise ValueError('parameter controller.null_space.centre is required with '
                             'controller.null_space.gain > 0 (the posture to keep)')
        bounds = None
        if B.get(proj, 'enabled'):
            lo, hi = B.scalar(proj, 'theta_rel_min'), B.scalar(proj, 'theta_rel_max')
            ends = (lo * theta_nominal, hi * theta_nominal)     # a length may be negative
            bounds = Bounds((np.minimum(*ends), np.maximum(*ends)),
                            (0.0, B.scalar(proj, 'beta_max')), B.scalar(proj, 'Theta_abs_max'),
                            (B.scalar(proj, 'Upsilon_diag_min'),
                             B.scalar(proj, 'Upsilon_diag_max')),
                            B.scalar(proj, 'Upsilon_offdiag_abs_max'))
        return cls(
            varpi=S.vector(p, 'varpi', 3), varrho0=S.vector(p, 'varrho0', 3),
            varrho1=S.scalar(p, 'varrho1'), varrho2=S.scalar(p, 'varrho2'),
            eps=S.vector(p, 'eps', n),
            lam1=S.scalar(p, 'lambda1'), lam2=S.scalar(p, 'lambda2'),
            lam3=S.scalar(p, 'lambda3'), lam4=S.vector(p, 'lambda4', n),
            gam1=S.scalar(p, 'gamma1'), gam2=S.scalar(p, 'gamma2'),
            gam3=S.scalar(p, 'gamma3'), gam4=S.vector(p, 'gamma4', n),
            theta_hat0=theta0, beta_hat0=S.scalar(p, 'beta_hat0'),
            Theta_hat0=S.scalar(p, 'Theta_hat0'), Upsilon_hat0=S.vector(p, 'Upsilon_hat0', n),
            rbf_nodes=int(R.get(rbf, 'nodes')), rbf_span=R.scalar(rbf, 'span'),
            rbf_width=R.scalar(rbf, 'width'), gamma_model=S.get(p, 'gamma_model'),
            locked=tuple(S.get(p, 'locked_joints')),
            pinv_damping=S.scalar(p, 'pinv_damping'),
            command_limit=S.scalar(p, 'command_limit'), bounds=bounds,
            null_gain=N.scalar(null, 'gain'), null_centre=centre)


# --------------------------------------------------------------------------- controller

class AdaptiveNNController:
    """
    Adaptive RBF-NN task-space velocity controller (13)-(27).

    The estimates live in one flat vector ``c = [theta_hat (p), beta_hat, Theta_hat (m_bar),
    Upsilon_hat (n*n, row-major)]`` so that the offline continuous mode integrates them with the
    plant and the sampled mode with :meth:`step`.

    Parameters
    ----------
    robot_params : mapping
        Nominal kinematics: a DH table (``joints``, ``d``, ``a``, ``alpha``) as a datasheet
        gives it, or ``urdf`` (:func:`~..model.arm.describe`).
    params : mapping
        Controller parameters (the ``controller`` section of a config file).

    """

    name = 'adaptive_nn'
    continuous_time = True
    has_estimates = True

    def __init__(self, robot_params: Mapping[str, Any], params: Mapping[str, Any]):
        desc = describe(robot_params, 'controller.robot.', kinematic=True)
        self.robot = Robot(desc)
        self.joints = desc.joints
        n = self.n = desc.n
        self.kin = KinematicRegressor(self.robot)
        self.P = AdaptiveParams.from_mapping(params, n, self.kin.theta_true)
        unknown = set(self.P.locked) - set(desc.joints)
        if unknown:
            raise ValueError(f'parameter controller.locked_joints names unknown joints {unknown}')
        self.active = np.array([j not in self.P.locked for j in desc.joints], float)
        self.excitation = ExcitationRegressor(make_gamma(self.P.gamma_model, self.robot))
        gm = self.excitation.gamma
        self._units = UnitJacobians(self.robot, self.kin.vectors + getattr(gm, 'vectors', []))
        self.net = RBFNetwork.diagonal(self.P.rbf_nodes, 2 * n, self.P.rbf_span,
                                       self.P.rbf_width)
        self.p, self.m_bar = self.kin.p, self.excitation.m_bar
        p, m = self.p, self.m_bar
        self.slices = {'theta_hat': slice(0, p), 'beta_hat': slice(p, p + 1),
                       'Theta_hat': slice(p + 1, p + 1 + m),
                       'Upsilon_hat': slice(p + 1 + m, p + 1 + m + n * n)}
        self.dim = p + 1 + m + n * n
        P = self.P
        f64 = lambda a: np.ascontiguousarray(a, dtype=float)  # noqa: E731
        self._law = LawConfig(
            p=p, iu0=self.excitation.iu[0], iu1=self.excitation.iu[1], varpi=f64(P.varpi),
            varrho0=f64(P.varrho0), varrho1=float(P.varrho1), varrho2=float(P.varrho2),
            eps=f64(P.eps), lam1=float(P.lam1), lam2=float(P.lam2), lam3=float(P.lam3),
            lam4=f64(P.lam4), gam1=float(P.gam1), gam2=float(P.gam2), gam3=float(P.gam3),
            gam4=f64(P.gam4), centres=self.net.centres, inv_eta2=self.net.inv_eta2,
            damping=float(P.pinv_damping), active=f64(self.active),
            k_null=float(P.null_gain),
            q_null=f64(np.zeros(n) if P.null_centre is None else P.null_centre))
        self._box = self._box_bounds()
        self._no_box = (np.full(self.dim, -np.inf), np.full(self.dim, np.inf))

    def _box_bounds(self) -> tuple[FloatArray, FloatArray] | None:
        """Per-entry lower and upper bounds of the flat estimates (None: no projection)."""
        b = self.P.bounds
        if b is None:
            return None
        s, n = self.slices, self.n
        lo, hi = np.full(self.dim, -np.inf), np.full(self.dim, np.inf)
        lo[s['theta_hat']], hi[s['theta_hat']] = b.theta
        lo[s['beta_hat']], hi[s['beta_hat']] = b.beta
        lo[s['Theta_hat']], hi[s['Theta_hat']] = -b.Theta_abs, b.Theta_abs
        diag = np.eye(n, dtype=bool).ravel()
        ups_lo = np.where(diag, b.Upsilon_diag[0], -b.Upsilon_offdiag_abs)
        ups_hi = np.where(diag, b.Upsilon_diag[1], b.Upsilon_offdiag_abs)
        lo[s['Upsilon_hat']], hi[s['Upsilon_hat']] = ups_lo, ups_hi
        return lo, hi

    # -- state ------------------------------------------------------------------------------
    def initial_state(self) -> FloatArray:
        """Return the initial estimates theta_hat(0), beta_hat(0), Theta_hat(0), Upsilon_hat(0)."""
        P = self.P
        c = np.empty(self.dim)
        c[self.slices['theta_hat']] = P.theta_hat0
        c[self.slices['beta_hat']] = P.beta_hat0
        c[self.slices['Theta_hat']] = P.Theta_hat0
        c[self.slices['Upsilon_hat']] = np.diag(P.Upsilon_hat0).ravel()
        return c

    def unpack(self, c: FloatArray) -> tuple[FloatArray, float, FloatArray, FloatArray]:
        """Return views theta_hat, beta_hat, Theta_hat, Upsilon_hat (n, n) of a flat state."""
        s = self.slices
        return (c[s['theta_hat']], float(c[s['beta_hat']][0]), c[s['Theta_hat']],
                c[s['Upsilon_hat']].reshape(self.n, self.n))

    def labels(self) -> list[tuple[str, int]]:
        """(label, size) segments of the flat state, for the recorded adaptive_state topic."""
        return [(k, v.stop - v.start) for k, v in self.slices.items()]

    # -- law --------------------------------------------------------------------------------
    def evaluate(self, q: FloatArray, qd: FloatArray, x: FloatArray, x_des: FloatArray,
                 xd_des: FloatArray, c: FloatArray, feedthrough: bool = False) -> Evaluation:
        """
        Evaluate (13)-(27) at one instant (:func:`adaptive_law`).

        Returns the command (locked joints zeroed, then ``command_limit``), the estimate rates
        (24)-(27) and the errors; with ``feedthrough`` also ``K_v``
        (:func:`feedthrough_gain`).
        """
        q = np.ascontiguousarray(q, dtype=float)
        units = self._units(q)
        B = self.excitation.gamma.basis_from(q, units[self.p:])    # the Gamma model's own
        u, rate, x_tilde, z, qdr, U = adaptive_law(q, qd, x, x_des, xd_des, c, units, B,
                                                   self._law)
        u, scale = limit_command(u, self.P.command_limit)
        K_v = feedthrough_gain(c, B, U, z, self._law) * scale if feedthrough else None
        return Evaluation(u, rate, x_tilde, z, qdr, K_v)

    def project(self, c: FloatArray) -> FloatArray:
        """Box projection of the estimates, in place (no-op without bounds)."""
        if self._box is not None:
            np.clip(c, *self._box, out=c)
        return c

    def step(self, dt: float, q, qd, x, x_des, xd_des, c,
             t: float | None = None) -> tuple[Evaluation, FloatArray]:
        """
        Sampled-data step: evaluate the law, integrate (24)-(27) over dt (Euler), project.

        Returns the evaluation (command to hold for the next period) and the new estimates.
        """
        ev = self.evaluate(q, qd, x, x_des, xd_des, c)
        return ev, self.project(c + dt * ev.rate)

    def step_rows(self, dt: float, Q, QD, X, x_des, xd_des, C) -> tuple[FloatArray, FloatArray]:
        """Take :meth:`step` for each row, compiled (:func:`adaptive_step_rows`)."""
        f64 = lambda a: np.ascontiguousarray(a, dtype=float)  # noqa: E731
        Q = f64(Q)
        units = self._units.rows(Q)
        B = self.excitation.gamma.basis_from_rows(Q, units[:, self.p:])
        lo, hi = self._box if self._box is not None else self._no_box
        return adaptive_step_rows(float(dt), Q, f64(QD), f64(X), f64(x_des), f64(xd_des),
                                  f64(C), units, np.ascontiguousarray(B), self._law,
                                  float(self.P.command_limit), lo, hi)
