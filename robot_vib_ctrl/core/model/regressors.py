"""
Linear parametrisations derived from the robot description.

* Kinematic regressor (6):  ``J(q) qd = Y(q, qd) theta``, theta = the lengths that move x.
* Random excitation matrix Gamma(q) of (1) as ``Gamma = sum_k p_k Gamma_k(q)`` (grouped
  parameters p), physically (``-sum_i m_i J_ci^T``) or as the paper's explicit (31)-(32).
* Regressor of Lemma 5 (8):  ``Q(q, y) Theta = Gamma Gamma^T y`` with Theta = products p_k p_l.

Everything follows from one fact: a vector ``u`` fixed in body ``b`` changes with joint j <= b as
``du/dq_j = z_j x u`` (``z_j`` the joint axis).  Point positions are sums of such vectors times
lengths, so their Jacobians are linear in the lengths with q-only "unit" Jacobians.
"""

import numpy as np
from numpy.typing import NDArray

from .description import BodyVector, RobotDescription
from .kernels import (
    basis_times,
    basis_times_rows,
    excitation_G,
    excitation_Q,
    kinematic_terms,
    paper_basis,
    paper_basis_rows,
    unit_jacobians,
    unit_jacobians_rows,
)
from .robot import Robot

FloatArray = NDArray[np.float64]

#: number of random configurations used to find identically-zero or dependent columns
_PROBE_SAMPLES = 24


class UnitJacobians:
    """
    Jacobians of unit vectors fixed in bodies: ``out[k, :, j] = z_j x u_k`` for j <= body(k).

    Built once for a list of :class:`BodyVector`; evaluation is a few vectorised numpy calls.

    Parameters
    ----------
    robot : Robot
        Gives the joint axes.
    vectors : list of BodyVector
        The K vectors u_k.

    """

    def __init__(self, robot: Robot, vectors: list[BodyVector]):
        n = robot.n
        self.robot = robot
        # u_k is row idx[k] of the stacked (z_0..z_{n-1}, columns of R_0..R_{n-1}) table
        self.idx = np.array([v.body if v.frame < 0 else n + 3 * v.frame + v.axis
                             for v in vectors], dtype=np.int64)
        self.mask = np.array([[j <= v.body for j in range(n)] for v in vectors], float)

    def __call__(self, q: FloatArray) -> FloatArray:
        """
        Return the unit Jacobians at q.

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].

        Returns
        -------
        ndarray, shape (K, n, 3)
            ``out[k, j] = d u_k / dq_j`` [1/rad].

        """
        return self.from_axes(*self.robot.joint_axes(q))

    def from_axes(self, z: FloatArray, R: FloatArray) -> FloatArray:
        """
        Return the unit Jacobians from precomputed :meth:`Robot.joint_axes` output.

        Parameters
        ----------
        z : ndarray, shape (n, 3)
            Joint axes.
        R : ndarray, shape (n, 3, 3)
            Body frame orientations.

        Returns
        -------
        ndarray, shape (K, n, 3)
            As :meth:`__call__` [1/rad].

        """
        return unit_jacobians(z, R, self.idx, self.mask)

    def rows(self, Q: FloatArray) -> FloatArray:
        """
        Return the unit Jacobians at each row of Q (the arms of a batch).

        Parameters
        ----------
        Q : ndarray, shape (N, n)
            Joint positions [rad].

        Returns
        -------
        ndarray, shape (N, K, n, 3)
            :meth:`__call__` per row [1/rad].

        """
        return unit_jacobians_rows(np.ascontiguousarray(Q, dtype=float), self.robot.axes_P,
                                   self.robot.axes_B, self.idx, self.mask)


def _unit_jacobians(robot: Robot, q: FloatArray, vectors: list[BodyVector]) -> FloatArray:
    """Return the unit Jacobians as (K, 3, n): ``out[k, :, j] = z_j x u_k``."""
    return UnitJacobians(robot, vectors)(q).transpose(0, 2, 1)


def _nonzero_columns(robot: Robot, vectors: list[BodyVector], rng: np.random.Generator) -> list:
    keep = np.zeros(len(vectors), bool)
    for _ in range(_PROBE_SAMPLES):
        keep |= np.abs(_unit_jacobians(robot, rng.uniform(-np.pi, np.pi, robot.n),
                                       vectors)).max(axis=(1, 2)) > 1e-12
    return [v for v, k in zip(vectors, keep, strict=True) if k]


class KinematicRegressor:
    """
    Kinematic regressor of Proposition 3, eq. (6): ``J(q) qd = Y(q, qd) theta``.

    ``theta`` holds the lengths that move the end effector with q
    (:meth:`~.description.ArmDescription.kinematic_vectors`: the non-zero DH lengths ``a_i``,
    ``d_i``, or the components of a URDF's joint placements and tool offset); those whose
    Jacobian column is identically zero (the base offset ``d_1``) are dropped.  The structure
    comes from the joint axes and fixed rotations only; the lengths' values never enter ``Y``.

    Parameters
    ----------
    robot : Robot
        Nominal model (its description says which lengths are non-zero).
    rng : numpy.random.Generator, optional
        Draws the probe configurations (default: seed 0).

    """

    def __init__(self, robot: Robot, rng: np.random.Generator | None = None):
        candidates = robot.desc.kinematic_vectors()
        value = dict(candidates)
        self.robot = robot
        self.vectors = _nonzero_columns(robot, [v for v, _ in candidates],
                                        rng or np.random.default_rng(0))
        self.names = [v.name for v in self.vectors]
        self.theta_true = np.array([value[v] for v in self.vectors])
        self._unit = UnitJacobians(robot, self.vectors)

    @property
    def p(self) -> int:
        """Number of kinematic parameters."""
        return len(self.vectors)

    def Y(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        """
        Return the kinematic regressor of (6) (the controller's kernel).

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].
        qd : ndarray, shape (n,)
            Joint velocities [rad/s].

        Returns
        -------
        ndarray, shape (3, p)
            ``Y(q, qd)`` with ``Y theta = J(q) qd`` [1/s].

        """
        return kinematic_terms(self._unit(q), np.zeros(self.p),
                               np.ascontiguousarray(qd, dtype=float))[1]

    def J_hat(self, q: FloatArray, theta_hat: FloatArray) -> FloatArray:
        """
        Return the estimated Jacobian built from theta_hat (used in (13)).

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].
        theta_hat : ndarray, shape (p,)
            Estimated kinematic parameters [m].

        Returns
        -------
        ndarray, shape (3, n)
            ``J_hat(q)`` [m/rad].

        """
        return kinematic_terms(self._unit(q), np.ascontiguousarray(theta_hat, dtype=float),
                               np.zeros(self.robot.n))[0]


class GammaModel:
    """
    Random excitation matrix ``Gamma(q) = sum_k p_k Gamma_k(q)`` of (1), with grouped parameters p.

    Subclasses supply ``basis(q)``, shape (r, n, 3), and the true ``p`` of a description.
    """

    name = 'abstract'
    p: FloatArray

    def basis(self, q: FloatArray) -> FloatArray:
        """
        Return the basis ``Gamma_k(q)``.

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].

        Returns
        -------
        ndarray, shape (r, n, 3)
            ``Gamma_k(q)`` (p is in [kg m]).

        """
        raise NotImplementedError

    def basis_from(self, q: FloatArray, units: FloatArray) -> FloatArray:
        """
        Return the basis at q given the unit Jacobians of its ``vectors`` (if it has any).

        The controller computes those Jacobians with its kinematic ones, once; a model without
        body vectors ignores them.

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].
        units : ndarray, shape (len(vectors), n, 3)
            Unit Jacobians of the model's ``vectors`` at q (:class:`UnitJacobians`) [1/rad];
            (0, n, 3) for a model without them.

        Returns
        -------
        ndarray, shape (r, n, 3)
            ``Gamma_k(q)``.

        """
        return self.basis(q)

    def gamma(self, q: FloatArray) -> FloatArray:
        """
        Return the random excitation matrix Gamma(q) of (1).

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].

        Returns
        -------
        ndarray, shape (n, 3)
            Gamma(q) [N m / (m/s^2)].

        """
        return np.tensordot(self.p, self.basis(q), axes=1)

    def times(self, q: FloatArray, xi: FloatArray) -> FloatArray:
        """
        Return the generalised vibration force Gamma(q) xi of (1).

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].
        xi : ndarray, shape (3,)
            Base acceleration [m/s^2].

        Returns
        -------
        ndarray, shape (n,)
            Gamma(q) xi [N m].

        """
        return basis_times(self.p, self.basis(q), xi)

    def basis_rows(self, Q: FloatArray) -> FloatArray:
        """
        Return :meth:`basis` at each row of Q.

        Parameters
        ----------
        Q : ndarray, shape (N, n)
            Joint positions [rad].

        Returns
        -------
        ndarray, shape (N, r, n, 3)
            ``Gamma_k(q)`` per arm.

        """
        return np.stack([self.basis(q) for q in Q])

    def basis_from_rows(self, Q: FloatArray, units: FloatArray) -> FloatArray:
        """
        Return :meth:`basis_from` at each row of Q.

        Parameters
        ----------
        Q : ndarray, shape (N, n)
            Joint positions [rad].
        units : ndarray, shape (N, len(vectors), n, 3)
            Unit Jacobians of the model's ``vectors`` per arm [1/rad].

        Returns
        -------
        ndarray, shape (N, r, n, 3)
            ``Gamma_k(q)`` per arm.

        """
        return self.basis_rows(Q)

    def times_rows(self, Q: FloatArray, XI: FloatArray) -> FloatArray:
        """
        Return :meth:`times` for each arm of a batch.

        Parameters
        ----------
        Q : ndarray, shape (N, n)
            Joint positions [rad].
        XI : ndarray, shape (N, 3)
            Base accelerations [m/s^2].

        Returns
        -------
        ndarray, shape (N, n)
            Gamma(q) xi per arm [N m].

        """
        return basis_times_rows(self.p, self.basis_rows(Q), np.ascontiguousarray(XI))

    @property
    def r(self) -> int:
        """Number of grouped parameters."""
        return len(self.p)


class PhysicalGamma(GammaModel):
    """
    Physical Gamma(q) = -sum_i m_i J_vci(q)^T: a base acceleration acts like extra gravity.

    The grouped parameters are first moments
    (:meth:`~.description.ArmDescription.moment_vectors`): each length times the mass it
    carries, and ``m_i c_i`` for each centre-of-mass component.  They are reduced to a base set
    (QR with pivoting over random configurations) so that the basis is linearly independent.

    Parameters
    ----------
    robot : Robot
        True model (masses, centres of mass, geometry).
    rng : numpy.random.Generator, optional
        Draws the probe configurations (default: seed 1).

    """

    name = 'physical'

    def __init__(self, robot: Robot, rng: np.random.Generator | None = None):
        rng = rng or np.random.default_rng(1)
        n = robot.n
        moments = robot.desc.moment_vectors()
        vecs, p_full = [v for v, _ in moments], [p for _, p in moments]
        self.robot = robot
        probes = [rng.uniform(-np.pi, np.pi, n) for _ in range(_PROBE_SAMPLES)]
        W = np.concatenate([_unit_jacobians(robot, q, vecs).reshape(len(vecs), -1).T
                            for q in probes])
        # Imported here, not at the top: only this model needs it (every node's start-up).
        import scipy.linalg

        _, Rq, piv = scipy.linalg.qr(W, mode='economic', pivoting=True)
        tol = abs(Rq[0, 0]) * 1e-10
        rank = int(np.sum(np.abs(np.diag(Rq)) > tol))
        base, dep = np.sort(piv[:rank]), piv[rank:]
        K = np.linalg.lstsq(W[:, base], W[:, dep], rcond=None)[0] if len(dep) else None
        p_full = np.asarray(p_full)
        self.vectors = [vecs[k] for k in base]
        self.names = [v.name for v in self.vectors]
        self.p = p_full[base] + (K @ p_full[dep] if K is not None else 0.0)
        self._unit = UnitJacobians(robot, self.vectors)

    def basis(self, q: FloatArray) -> FloatArray:
        """
        Return the basis ``Gamma_k(q) = -J_k(q)^T``.

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].

        Returns
        -------
        ndarray, shape (r, n, 3)
            ``Gamma_k(q)`` [1/rad].

        """
        return -self._unit(q)

    def basis_from(self, q: FloatArray, units: FloatArray) -> FloatArray:
        """
        Return the basis from the unit Jacobians of :attr:`vectors`: ``-units``.

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad] (unused).
        units : ndarray, shape (r, n, 3)
            Unit Jacobians of :attr:`vectors` at q [1/rad].

        Returns
        -------
        ndarray, shape (r, n, 3)
            ``Gamma_k(q)`` [1/rad].

        """
        return -units

    def basis_from_rows(self, Q: FloatArray, units: FloatArray) -> FloatArray:
        """Return ``-units`` (:meth:`basis_from` of every row)."""
        return -units

    def gamma(self, q: FloatArray) -> FloatArray:
        """
        Return the physical Gamma(q) = -m J_com(q)^T, straight from Pinocchio.

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].

        Returns
        -------
        ndarray, shape (n, 3)
            Gamma(q) [N m / (m/s^2)].

        """
        return -self.robot.total_mass * self.robot.com_jacobian(q).T

    def times(self, q: FloatArray, xi: FloatArray) -> FloatArray:
        """
        Return Gamma(q) xi = -m J_com^T xi.

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].
        xi : ndarray, shape (3,)
            Base acceleration [m/s^2].

        Returns
        -------
        ndarray, shape (n,)
            Gamma(q) xi [N m].

        """
        return -self.robot.total_mass * (xi @ self.robot.com_jacobian(q))


class PaperGamma(GammaModel):
    """
    The paper's explicit Gamma(q), eqs. (31)-(32), for the 5-DOF arm of Table 1.

    Grouped parameters (7, hence Theta in R^28): ``m1 (l1 - lc1), m4 l3, m4 l2, m4 l1,
    m3 (l3 - lc3), m3 l2, m2 (l2 - lc2)``, with ``l_ci`` the distance of link i's centre of mass
    from joint i along the link (``l_i + com_x``).  Rows 4 and 5 are zero, as in the paper.

    Parameters
    ----------
    desc : RobotDescription
        True description of a 5-joint arm (masses [kg], ``a`` and ``com`` [m]).

    """

    name = 'paper'

    def __init__(self, desc: RobotDescription):
        if desc.kind != 'dh' or desc.n != 5:
            raise ValueError(
                "gamma model 'paper' is the paper's (31)-(32), written for the 5-DOF arm of "
                f'Table 1 given as its DH table; this arm ({desc.name}, {desc.n} joints, from '
                f"{'a DH table' if desc.kind == 'dh' else 'a URDF'}) needs gamma_model: physical "
                '(-sum_i m_i J_ci^T, built for any arm)')
        m, l_ = desc.mass, desc.a
        lc = desc.a + desc.com[:, 0]
        self.names = ['m1(l1-lc1)', 'm4 l3', 'm4 l2', 'm4 l1', 'm3(l3-lc3)', 'm3 l2', 'm2(l2-lc2)']
        self.p = np.array([m[0] * (l_[0] - lc[0]), m[3] * l_[2], m[3] * l_[1], m[3] * l_[0],
                           m[2] * (l_[2] - lc[2]), m[2] * l_[1], m[1] * (l_[1] - lc[1])])

    def basis(self, q: FloatArray) -> FloatArray:
        """
        Return the basis of (31)-(32).

        Parameters
        ----------
        q : ndarray, shape (5,)
            Joint positions [rad].

        Returns
        -------
        ndarray, shape (7, 5, 3)
            ``Gamma_k(q)``.

        """
        return paper_basis(np.ascontiguousarray(q, dtype=float))

    def basis_rows(self, Q: FloatArray) -> FloatArray:
        """Return :meth:`basis` at each row of Q, compiled: shape (N, 7, 5, 3)."""
        return paper_basis_rows(np.ascontiguousarray(Q, dtype=float))


def make_gamma(kind: str, robot: Robot, name: str = 'gamma') -> GammaModel:
    """
    Build the Gamma model by name: ``'physical'`` (default) or ``'paper'`` ((31)-(32)).

    Parameters
    ----------
    kind : str
        ``'physical'`` or ``'paper'``.
    robot : Robot
        Model whose description gives the true grouped parameters.
    name : str, optional
        Parameter named by the ValueError on a bad ``kind``.

    Returns
    -------
    GammaModel

    """
    if kind == 'physical':
        return PhysicalGamma(robot)
    if kind == 'paper':
        return PaperGamma(robot.desc)
    raise ValueError(f"parameter {name} must be 'physical' or 'paper', got {kind!r}")


class ExcitationRegressor:
    """
    Regressor of Lemma 5, eq. (8): ``Q(q, y) Theta = Gamma(q) Gamma(q)^T y``.

    With ``Gamma = sum_k p_k Gamma_k``, ``Gamma Gamma^T y = sum_{k<=l} p_k p_l c_kl`` where
    ``c_kk = Gamma_k Gamma_k^T y`` and ``c_kl = (Gamma_k Gamma_l^T + Gamma_l Gamma_k^T) y``.
    So Theta = (p_k p_l)_{k<=l} (length r(r+1)/2) and the columns of Q are the c_kl.

    Parameters
    ----------
    gamma : GammaModel
        Structure of Gamma(q) (and its true p, for :meth:`Theta_true`).

    """

    def __init__(self, gamma: GammaModel):
        self.gamma = gamma
        self.iu = tuple(np.ascontiguousarray(i, dtype=np.int64) for i in np.triu_indices(gamma.r))

    @property
    def m_bar(self) -> int:
        """Dimension of Theta."""
        return len(self.iu[0])

    def Theta_true(self) -> FloatArray:
        """
        Return Theta of (8) for the model's true grouped parameters.

        Returns
        -------
        ndarray, shape (m_bar,)
            ``p_k p_l``, k <= l [kg^2 m^2].

        """
        return np.outer(self.gamma.p, self.gamma.p)[self.iu]

    def Q_from_basis(self, B: FloatArray, y: FloatArray) -> FloatArray:
        """
        Return Q(q, y) of (8) from a precomputed basis ``B = gamma.basis(q)``.

        Parameters
        ----------
        B : ndarray, shape (r, n, 3)
            Basis ``Gamma_k(q)``.
        y : ndarray, shape (n,)
            Joint-space vector.

        Returns
        -------
        ndarray, shape (n, m_bar)
            Q(q, y), in the units of ``y``.

        """
        return excitation_Q(B, np.ascontiguousarray(y, dtype=float), *self.iu)

    def Q(self, q: FloatArray, y: FloatArray) -> FloatArray:
        """
        Return the excitation regressor Q of (8) at (q, y).

        Parameters
        ----------
        q : ndarray, shape (n,)
            Joint positions [rad].
        y : ndarray, shape (n,)
            Joint-space vector.

        Returns
        -------
        ndarray, shape (n, m_bar)
            Q(q, y), in the units of ``y``.

        """
        return self.Q_from_basis(self.gamma.basis(q), y)

    def G_hat(self, B: FloatArray, Theta_hat: FloatArray) -> FloatArray:
        """
        Return the matrix ``G`` with ``Q(q, y) Theta_hat = G y`` for all y (Q is linear in y).

        Parameters
        ----------
        B : ndarray, shape (r, n, 3)
            Basis ``Gamma_k(q)``.
        Theta_hat : ndarray, shape (m_bar,)
            Estimate of Theta of (8).

        Returns
        -------
        ndarray, shape (n, n)
            G, in the units of ``Theta_hat``.

        """
        return excitation_G(B, np.ascontiguousarray(Theta_hat, dtype=float), *self.iu)
