"""
The paper's adaptive neural task-space velocity controller, eqs. (13)-(27).

The controller sees only what a user of a closed robot has: measured q, qd, the task-space
position x, the reference x_des and xd_des, and the nominal DH table.  It never sees the inner
loop.  Each equation is one function below; :class:`AdaptiveNNController` composes them.
"""

from dataclasses import dataclass
from typing import Any, Mapping

from numba import njit
import numpy as np
from numpy.typing import NDArray

from .kernels import (
    dh_axes,
    excitation_G,
    excitation_Q,
    kinematic_terms,
    paper_basis,
    unit_jacobians,
)
from .params import section
from .rbf import rbf_basis, RBFNetwork
from .regressors import ExcitationRegressor, KinematicRegressor, make_gamma, UnitJacobians
from .robot import Robot, RobotDescription
from .schema import Section

FloatArray = NDArray[np.float64]


# --------------------------------------------------------------------------- equations

@njit(cache=True)
def psi(x_tilde: FloatArray, varrho1: float, varpi: FloatArray) -> FloatArray:
    """Evaluate the performance function (14): ``varrho1 diag(exp(x~_j^2 - varpi_j^2)) x~``."""
    return varrho1 * np.exp(x_tilde ** 2 - varpi ** 2) * x_tilde


@njit(cache=True)
def pinv(J_hat: FloatArray, damping: float = 0.0) -> FloatArray:
    """``J^T (J J^T + damping^2 I)^-1``: the pseudo-inverse of (13) (damping 0 = literal)."""
    A = J_hat @ J_hat.T + damping ** 2 * np.eye(J_hat.shape[0])
    return np.linalg.solve(A, J_hat).T


@njit(cache=True)
def qd_r(J_hat_pinv: FloatArray, xd_des: FloatArray, varrho0: FloatArray,
         psi_x: FloatArray) -> FloatArray:
    """Joint reference velocity (13): ``J^+ (xd_des - varrho0 psi(x~))``."""
    return J_hat_pinv @ (xd_des - varrho0 * psi_x)


@njit(cache=True)
def z_error(qd: FloatArray, qd_ref: FloatArray) -> FloatArray:
    """Joint velocity tracking error (15): ``z = qd - qd_r``."""
    return qd - qd_ref


@njit(cache=True)
def U_vector(S: FloatArray, n: int) -> FloatArray:
    """(23): ``U_i = |S_i(Z_bar)| + 1`` (one network shared by the n joints), shape (n,)."""
    return np.full(n, np.linalg.norm(S) + 1.0)


@njit(cache=True)
def U_bar(U: FloatArray, z: FloatArray, eps: FloatArray) -> FloatArray:
    """(22): ``U_bar_i = U_i tanh(U_i z_i / eps_i)``."""
    return U * np.tanh(U * z / eps)


@njit(cache=True)
def vartheta(beta_hat: float, Ub: FloatArray, J_hat: FloatArray, x_tilde: FloatArray,
             Q_Theta: FloatArray, varrho2: float) -> FloatArray:
    """(20): ``beta_hat U_bar + J_hat^T x~ + Q(q, z) Theta_hat / (4 varrho2)``."""
    return beta_hat * Ub + J_hat.T @ x_tilde + Q_Theta / (4.0 * varrho2)


@njit(cache=True)
def qd_c(qd_ref: FloatArray, Upsilon_hat: FloatArray, vt: FloatArray) -> FloatArray:
    """Velocity command (19): ``qd_c = qd_r - Upsilon_hat vartheta``."""
    return qd_ref - Upsilon_hat @ vt


def limit_command(u: FloatArray, limit: float) -> tuple[FloatArray, float]:
    """
    Not in the paper: scale ``u`` uniformly so that ``max |u_i| <= limit`` (0 = no limit).

    Keeps the direction of the joint velocity command; returns the scaled command and the
    factor applied.
    """
    peak = float(np.abs(u).max()) if u.size else 0.0
    if limit <= 0 or peak <= limit:
        return u, 1.0
    return u * (limit / peak), limit / peak


@njit(cache=True)
def theta_hat_rate(lam1: float, Y: FloatArray, x_tilde: FloatArray, gam1: float,
                   theta_hat: FloatArray) -> FloatArray:
    """(24): ``lambda1 Y^T(q, qd) x~ - gamma1 theta_hat``."""
    return lam1 * (Y.T @ x_tilde) - gam1 * theta_hat


@njit(cache=True)
def beta_hat_rate(lam2: float, z: FloatArray, Ub: FloatArray, gam2: float,
                  beta_hat: float) -> float:
    """(25): ``lambda2 z^T U_bar - gamma2 beta_hat``."""
    return lam2 * np.dot(z, Ub) - gam2 * beta_hat


@njit(cache=True)
def Theta_hat_rate(lam3: float, varrho2: float, Q: FloatArray, z: FloatArray, gam3: float,
                   Theta_hat: FloatArray) -> FloatArray:
    """(26): ``lambda3 / (4 varrho2) Q^T(q, z) z - gamma3 Theta_hat``."""
    return lam3 / (4.0 * varrho2) * (Q.T @ z) - gam3 * Theta_hat


@njit(cache=True)
def Upsilon_hat_rate(lam4: FloatArray, vt: FloatArray, z: FloatArray, gam4: FloatArray,
                     Upsilon_hat: FloatArray) -> FloatArray:
    """(27), all columns at once: column i is ``lambda4i vartheta_i z - gamma4i Upsilon_hat_i``."""
    return np.outer(z, lam4 * vt) - Upsilon_hat * gam4


@njit(cache=True)
def adaptive_law(q, qd, x, x_des, xd_des, c, alpha, idx, mask, p, paper, iu0, iu1, varpi,
                 varrho0, eps, lam4, gam4, active, centres, inv_eta2, sc):
    """
    Evaluate the whole law (13)-(27) at one instant, from the equation functions above.

    ``sc = [varrho1, varrho2, lambda1, lambda2, lambda3, gamma1, gamma2, gamma3, damping]``.
    Returns ``qd_c, rates, x_tilde, z, qd_r, K_v`` with ``K_v = d qd_c / d qd``.
    """
    n, m = q.shape[0], iu0.shape[0]
    varrho1, varrho2, lam1, lam2, lam3, gam1, gam2, gam3, damping = (
        sc[0], sc[1], sc[2], sc[3], sc[4], sc[5], sc[6], sc[7], sc[8])
    theta_hat = c[:p].copy()
    beta_hat = c[p]
    Theta_hat = c[p + 1:p + 1 + m].copy()
    Ups = c[p + 1 + m:].copy().reshape(n, n)
    z_ax, R = dh_axes(q, alpha)
    units = unit_jacobians(z_ax, R, idx, mask)                   # (K, n, 3)
    J_hat, Y = kinematic_terms(units, theta_hat, qd)
    B = paper_basis(q) if paper else -units[p:]
    x_tilde = x - x_des
    qdr = qd_r(pinv(J_hat, damping), xd_des, varrho0, psi(x_tilde, varrho1, varpi))
    z = z_error(qd, qdr)
    U = U_vector(rbf_basis(np.concatenate((q, qdr)), centres, inv_eta2), n)
    Ub = U_bar(U, z, eps)
    Q = excitation_Q(B, z, iu0, iu1)
    vt = vartheta(beta_hat, Ub, J_hat, x_tilde, Q @ Theta_hat, varrho2)
    u = qd_c(qdr, Ups, vt) * active
    rate = np.empty(c.shape[0])
    rate[:p] = theta_hat_rate(lam1, Y, x_tilde, gam1, theta_hat)
    rate[p] = beta_hat_rate(lam2, z, Ub, gam2, beta_hat)
    rate[p + 1:p + 1 + m] = Theta_hat_rate(lam3, varrho2, Q, z, gam3, Theta_hat)
    rate[p + 1 + m:] = Upsilon_hat_rate(lam4, vt, z, gam4, Ups).ravel()
    # feedthrough: -Ups (beta_hat diag(U^2/eps sech^2(U z/eps)) + G/(4 varrho2)), Q Theta = G z
    D = excitation_G(B, Theta_hat, iu0, iu1) / (4.0 * varrho2)
    for i in range(n):
        D[i, i] += beta_hat * U[i] ** 2 / eps[i] / np.cosh(U[i] * z[i] / eps[i]) ** 2
    K_v = -(Ups @ D)
    for i in range(n):
        K_v[i, :] *= active[i]
    return u, rate, x_tilde, z, qdr, K_v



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

    @classmethod
    def from_mapping(cls, p: Mapping[str, Any], n: int,
                     theta_nominal: FloatArray) -> 'AdaptiveParams':
        """
        Validate and build from the ``controller`` section.

        Defaults and ranges are :mod:`robot_vib_ctrl.core.schema`'s; every error names its
        parameter.
        """
        S = Section('controller')
        theta0 = S.get(p, 'theta_hat0')
        if isinstance(theta0, str):
            if theta0 != 'nominal':
                raise ValueError("parameter controller.theta_hat0 must be numbers or 'nominal'")
            theta0 = theta_nominal.copy()
        else:
            theta0 = S.vector(p, 'theta_hat0', len(theta_nominal))
        rbf, proj = section(p, 'rbf'), section(p, 'projection')
        R, B = S.sub('rbf'), S.sub('projection')
        bounds = None
        if B.get(proj, 'enabled'):
            lo, hi = B.scalar(proj, 'theta_rel_min'), B.scalar(proj, 'theta_rel_max')
            bounds = Bounds((lo * theta_nominal, hi * theta_nominal),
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
            command_limit=S.scalar(p, 'command_limit'), bounds=bounds)


# --------------------------------------------------------------------------- controller

@dataclass
class Evaluation:
    """Everything one evaluation of the law produced (for logging and the integrator)."""

    qd_c: FloatArray
    rate: FloatArray
    x_tilde: FloatArray
    z: FloatArray
    qd_r: FloatArray


class AdaptiveNNController:
    """
    Adaptive RBF-NN task-space velocity controller (13)-(27).

    The estimates live in one flat vector ``c = [theta_hat (p), beta_hat, Theta_hat (m_bar),
    Upsilon_hat (n*n, row-major)]`` so that the offline continuous mode integrates them with the
    plant and the sampled mode with :meth:`step`.

    Parameters
    ----------
    robot_params : mapping
        Nominal kinematics (``joints``, ``d``, ``a``, ``alpha``) as a datasheet gives them.
    params : mapping
        Controller parameters (the ``controller`` section of a config file).

    """

    name = 'adaptive_nn'

    def __init__(self, robot_params: Mapping[str, Any], params: Mapping[str, Any]):
        desc = RobotDescription.kinematic(robot_params)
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
        self._structure = (
            self.robot._alpha, self._units.idx, self._units.mask, p, P.gamma_model == 'paper',
            *self.excitation.iu,
            f64(P.varpi), f64(P.varrho0), f64(P.eps), f64(P.lam4), f64(P.gam4), f64(self.active),
            self.net.centres, self.net._inv_eta2,
            f64([P.varrho1, P.varrho2, P.lam1, P.lam2, P.lam3, P.gam1, P.gam2, P.gam3,
                 P.pinv_damping]))
        self._K_v = np.zeros((n, n))
        self._box = self._box_bounds()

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
                 xd_des: FloatArray, c: FloatArray) -> Evaluation:
        """
        Evaluate (13)-(27) at one instant (:func:`adaptive_law`).

        Returns the command (locked joints zeroed), the estimate rates (24)-(27) and the errors.
        """
        u, rate, x_tilde, z, qdr, K_v = adaptive_law(q, qd, x, x_des, xd_des, c,
                                                     *self._structure)
        u, scale = limit_command(u, self.P.command_limit)
        self._K_v = K_v * scale
        return Evaluation(u, rate, x_tilde, z, qdr)

    def feedthrough(self) -> FloatArray:
        """
        ``d qd_c / d qd`` at the last evaluation, shape (n, n).

        ``-Upsilon_hat (beta_hat diag(U^2/eps sech^2(U z/eps)) + G_hat / (4 varrho2))`` with
        ``Q(q, z) Theta_hat = G_hat z``: the direct gain that limits sampled implementations.
        """
        return self._K_v

    def project(self, c: FloatArray) -> FloatArray:
        """Box projection of the estimates, in place (no-op without bounds)."""
        if self._box is not None:
            np.clip(c, *self._box, out=c)
        return c

    def step(self, dt: float, q, qd, x, x_des, xd_des, c) -> tuple[Evaluation, FloatArray]:
        """
        Sampled-data step: evaluate the law, integrate (24)-(27) over dt (Euler), project.

        Returns the evaluation (command to hold for the next period) and the new estimates.
        """
        ev = self.evaluate(q, qd, x, x_des, xd_des, c)
        return ev, self.project(c + dt * ev.rate)
