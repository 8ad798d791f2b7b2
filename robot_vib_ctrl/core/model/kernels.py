"""
Compiled (numba) kernels of the hot paths: the regressor algebra and small dense solves.

They are plain loops over small arrays, compiled once (``cache=True`` keeps the machine code
in ``__pycache__``).  The tests check them through the regressor classes and the controller
that call them (test_model.py: the kinematic and excitation regressors against their
definitions, (6) and (8), over random states).
"""

from numba import njit
import numpy as np


@njit(cache=True, inline='always')
def mv(A, x):
    """
    Return ``A @ x`` by a plain loop.

    For the small arrays of the laws this is several times faster than the BLAS call numba
    makes of ``@``.

    Parameters
    ----------
    A : ndarray, shape (r, c)
        Matrix.
    x : ndarray, shape (c,)
        Vector.

    Returns
    -------
    ndarray, shape (r,)

    """
    r, c = A.shape
    out = np.zeros(r)
    for i in range(r):
        s = 0.0
        for j in range(c):
            s += A[i, j] * x[j]
        out[i] = s
    return out


@njit(cache=True, inline='always')
def mtv(A, x):
    """
    Return ``A.T @ x`` by a plain loop (see :func:`mv`).

    Parameters
    ----------
    A : ndarray, shape (r, c)
        Matrix.
    x : ndarray, shape (r,)
        Vector.

    Returns
    -------
    ndarray, shape (c,)

    """
    r, c = A.shape
    out = np.zeros(c)
    for i in range(r):
        for j in range(c):
            out[j] += A[i, j] * x[i]
    return out


@njit(cache=True)
def chain_axes(q, P, B):
    """
    Compute the orientation chain of a revolute arm: joint axes and body frame orientations.

    ``F_i = G_{i-1} P_i Rz(q_i)``, ``G_i = F_i B_i`` from the base frame (``G_{-1} = I``);
    ``z[i]`` is the axis of joint i+1, the z column of ``F_i`` (see
    :mod:`~.description`: a DH table has ``P_i = I``, ``B_i = Rx(alpha_i)``).  Tested
    against Pinocchio's joint placements.

    Parameters
    ----------
    q : ndarray, shape (n,)
        Joint positions [rad].
    P, B : ndarray, shape (n, 3, 3)
        Fixed rotations before and after each joint's rotation.

    Returns
    -------
    z : ndarray, shape (n, 3)
        Unit joint axes in the base frame.
    R : ndarray, shape (n, 3, 3)
        Rotation of body frame ``G_i`` in the base frame (row i).

    """
    n = q.shape[0]
    z = np.empty((n, 3))
    R = np.empty((n, 3, 3))
    for i in range(n):
        c, s = np.cos(q[i]), np.sin(q[i])
        for k in range(3):                     # row k of G_{i-1} P_i (the base frame first)
            g0 = R[i - 1, k, 0] if i else (1.0 if k == 0 else 0.0)
            g1 = R[i - 1, k, 1] if i else (1.0 if k == 1 else 0.0)
            g2 = R[i - 1, k, 2] if i else (1.0 if k == 2 else 0.0)
            p0 = g0 * P[i, 0, 0] + g1 * P[i, 1, 0] + g2 * P[i, 2, 0]
            p1 = g0 * P[i, 0, 1] + g1 * P[i, 1, 1] + g2 * P[i, 2, 1]
            p2 = g0 * P[i, 0, 2] + g1 * P[i, 1, 2] + g2 * P[i, 2, 2]
            x = c * p0 + s * p1                # row k of F_i = G_{i-1} P_i Rz(q_i)
            y = -s * p0 + c * p1
            z[i, k] = p2
            for m in range(3):                 # ... times B_i
                R[i, k, m] = x * B[i, 0, m] + y * B[i, 1, m] + p2 * B[i, 2, m]
    return z, R


@njit(cache=True)
def unit_jacobians(z, R, idx, mask):
    """
    Return the Jacobians of body-fixed unit vectors: ``out[k, j] = (z_j x u_k) mask[k, j]``.

    ``u_k`` is row ``idx[k]`` of the table ``[z_0..z_{n-1}, R_0[:,0], R_0[:,1], R_0[:,2], ...]``.

    Parameters
    ----------
    z : ndarray, shape (n, 3)
        Joint axes (:func:`chain_axes`).
    R : ndarray, shape (n, 3, 3)
        Body frame orientations (:func:`chain_axes`).
    idx : ndarray of int64, shape (K,)
        Row of each unit vector in the table above.
    mask : ndarray, shape (K, n)
        1.0 where joint j moves vector k, else 0.0.

    Returns
    -------
    ndarray, shape (K, n, 3)
        ``d u_k / d q_j`` [1/rad].

    """
    n = z.shape[0]
    K = idx.shape[0]
    out = np.zeros((K, n, 3))
    for k in range(K):
        i = idx[k]
        if i < n:
            u0, u1, u2 = z[i, 0], z[i, 1], z[i, 2]
        else:
            f, a = (i - n) // 3, (i - n) % 3
            u0, u1, u2 = R[f, 0, a], R[f, 1, a], R[f, 2, a]
        for j in range(n):
            if mask[k, j] != 0.0:
                out[k, j, 0] = z[j, 1] * u2 - z[j, 2] * u1
                out[k, j, 1] = z[j, 2] * u0 - z[j, 0] * u2
                out[k, j, 2] = z[j, 0] * u1 - z[j, 1] * u0
    return out


@njit(cache=True, inline='always')
def kinematic_terms(units, theta, qd):
    """
    Return ``J_hat = sum_k theta_k dU_k`` (3, n) and ``Y(q, qd)`` (3, p) of (6).

    Both from the unit Jacobians of the p kinematic vectors (the first p rows of ``units``).

    Parameters
    ----------
    units : ndarray, shape (K, n, 3)
        Unit Jacobians (:func:`unit_jacobians`), K >= p [1/rad].
    theta : ndarray, shape (p,)
        Kinematic parameters (DH lengths) [m].
    qd : ndarray, shape (n,)
        Joint velocities [rad/s].

    Returns
    -------
    J_hat : ndarray, shape (3, n)
        Jacobian for ``theta`` [m/rad].
    Y : ndarray, shape (3, p)
        Kinematic regressor, ``Y theta = J qd`` [1/s].

    """
    p, n = theta.shape[0], units.shape[1]
    J = np.zeros((3, n))
    Y = np.zeros((3, p))
    for k in range(p):
        for j in range(n):
            for r in range(3):
                J[r, j] += units[k, j, r] * theta[k]
                Y[r, k] += units[k, j, r] * qd[j]
    return J, Y


@njit(cache=True, inline='always')
def excitation_Q(B, y, iu0, iu1):
    """
    Return the regressor Q(q, y) of (8) from the basis ``B`` of Gamma(q).

    Column (k, l): ``Gamma_k Gamma_l^T y (+ Gamma_l Gamma_k^T y if k != l)``.

    Parameters
    ----------
    B : ndarray, shape (r, n, 3)
        Basis ``Gamma_k(q)`` of ``Gamma = sum_k p_k Gamma_k`` (p in [kg m]).
    y : ndarray, shape (n,)
        Joint-space vector (the controller's z [rad/s]).
    iu0, iu1 : ndarray of int64, shape (m_bar,)
        k and l of each column, k <= l (``numpy.triu_indices(r)``).

    Returns
    -------
    ndarray, shape (n, m_bar)
        Q(q, y), in the units of ``y``.

    """
    r, n = B.shape[0], B.shape[1]
    g = np.zeros((r, 3))                       # Gamma_k^T y
    for k in range(r):
        for i in range(n):
            for c in range(3):
                g[k, c] += B[k, i, c] * y[i]
    m = iu0.shape[0]
    Q = np.zeros((n, m))
    for col in range(m):
        k, kk = iu0[col], iu1[col]
        for i in range(n):
            s = 0.0
            for c in range(3):
                s += B[k, i, c] * g[kk, c]
                if k != kk:
                    s += B[kk, i, c] * g[k, c]
            Q[i, col] = s
    return Q


@njit(cache=True)
def excitation_G(B, Theta, iu0, iu1):
    """
    Return the matrix G with ``Q(q, y) Theta = G y`` for all y (Q of (8)).

    Parameters
    ----------
    B : ndarray, shape (r, n, 3)
        Basis ``Gamma_k(q)``, as in :func:`excitation_Q`.
    Theta : ndarray, shape (m_bar,)
        Coefficients (estimates of the products ``p_k p_l`` [kg^2 m^2]).
    iu0, iu1 : ndarray of int64, shape (m_bar,)
        As in :func:`excitation_Q`.

    Returns
    -------
    ndarray, shape (n, n)
        G, in the units of ``Theta``.

    """
    n = B.shape[1]
    G = np.zeros((n, n))
    for col in range(iu0.shape[0]):
        k, kk = iu0[col], iu1[col]
        w = Theta[col]
        for i in range(n):
            for j in range(n):
                s = 0.0
                for c in range(3):
                    s += B[k, i, c] * B[kk, j, c]
                    if k != kk:
                        s += B[kk, i, c] * B[k, j, c]
                G[i, j] += w * s
    return G


@njit(cache=True)
def paper_basis(q):
    """
    Return the basis of the paper's Gamma, eqs. (31)-(32).

    Parameters
    ----------
    q : ndarray, shape (5,)
        Joint positions [rad].

    Returns
    -------
    ndarray, shape (7, 5, 3)
        ``Gamma_k(q)``, one per grouped parameter of :class:`regressors.PaperGamma`.

    """
    s1, s2, s3, s4 = np.sin(q[0]), np.sin(q[1]), np.sin(q[2]), np.sin(q[3])
    c1, c2, c3 = np.cos(q[0]), np.cos(q[1]), np.cos(q[2])
    B = np.zeros((7, 5, 3))
    c23 = c2 * c3 - s2 * s3
    B[0, 0, 0], B[0, 0, 1] = s1, -c1
    B[1, 0, 0], B[1, 0, 1], B[1, 0, 2] = (c1 * c2 * c3 * s4 * c23, s1 * c2 * c3 * s4 * c23,
                                          s4 * s2 * c3 * c23)
    B[2, 0, 0], B[2, 0, 1], B[2, 0, 2] = (c1 * c2 * c2 * c3 * s4, s1 * c2 * c2 * c3 * s4,
                                          s2 * c2 * c3 * s4)
    B[3, 0, 0], B[3, 0, 1], B[3, 0, 2] = c1 * c2 * c3 * s4, s1 * c2 * c3 * s4, s2 * c3 * s4
    for row in (1, 2):
        B[4, row, 0], B[4, row, 1], B[4, row, 2] = -c1 * c2 * s3, -s1 * c2 * s3, -s2 * s3
    B[5, 1, 0], B[5, 1, 1], B[5, 1, 2] = -c1 * c2 * s3 * c3, -s1 * c2 * s3 * c3, -s2 * s3 * c3
    B[6, 1, 0], B[6, 1, 1], B[6, 1, 2] = c1 * s2, s1 * s2, -c2
    return B


@njit(cache=True)
def basis_times(p, B, xi):
    """
    Return ``Gamma(q) xi = sum_k p_k B_k xi`` for a basis B of Gamma(q) (see (1)).

    Parameters
    ----------
    p : ndarray, shape (r,)
        Grouped parameters [kg m].
    B : ndarray, shape (r, n, 3)
        Basis ``Gamma_k(q)``.
    xi : ndarray, shape (3,)
        Base acceleration [m/s^2].

    Returns
    -------
    ndarray, shape (n,)
        Generalised vibration force [N m].

    """
    out = np.zeros(B.shape[1])
    for k in range(B.shape[0]):
        for i in range(B.shape[1]):
            out[i] += p[k] * (B[k, i, 0] * xi[0] + B[k, i, 1] * xi[1] + B[k, i, 2] * xi[2])
    return out


# ------------------------------------------------------- the same, over the rows of a batch

@njit(cache=True)
def unit_jacobians_rows(Q, P, B, idx, mask):
    """
    Return :func:`unit_jacobians` at each row of Q (the arms of a batch).

    Parameters
    ----------
    Q : ndarray, shape (N, n)
        Joint positions [rad].
    P, B : ndarray, shape (n, 3, 3)
        The orientation chain's fixed rotations (:func:`chain_axes`).
    idx, mask
        As :func:`unit_jacobians` takes them.

    Returns
    -------
    ndarray, shape (N, K, n, 3)
        Unit Jacobians [1/rad].

    """
    N = Q.shape[0]
    K, n = mask.shape
    out = np.empty((N, K, n, 3))
    for b in range(N):
        z, R = chain_axes(Q[b], P, B)
        out[b] = unit_jacobians(z, R, idx, mask)
    return out


@njit(cache=True)
def paper_basis_rows(Q):
    """
    Return :func:`paper_basis` at each row of Q.

    Parameters
    ----------
    Q : ndarray, shape (N, 5)
        Joint positions [rad].

    Returns
    -------
    ndarray, shape (N, 7, 5, 3)
        The basis of (31)-(32) per arm.

    """
    out = np.empty((Q.shape[0], 7, 5, 3))
    for b in range(Q.shape[0]):
        out[b] = paper_basis(Q[b].copy())
    return out


@njit(cache=True)
def basis_times_rows(p, B, XI):
    """
    Return :func:`basis_times` for each arm of a batch.

    Parameters
    ----------
    p : ndarray, shape (r,)
        Grouped parameters [kg m].
    B : ndarray, shape (N, r, n, 3)
        Basis per arm.
    XI : ndarray, shape (N, 3)
        Base acceleration per arm [m/s^2].

    Returns
    -------
    ndarray, shape (N, n)
        Generalised vibration forces [N m].

    """
    out = np.empty((B.shape[0], B.shape[2]))
    for b in range(B.shape[0]):
        out[b] = basis_times(p, B[b], XI[b].copy())
    return out
