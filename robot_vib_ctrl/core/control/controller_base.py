"""
What every task-space velocity controller of the package is: the :class:`Controller` protocol.

A controller maps what the user of a closed robot measures (q, qd, the task-space position x)
and the reference (x_des, xd_des) to a joint velocity command, with an internal state ``c``
(its estimates, flat, labelled by :meth:`Controller.labels`).  It is functional: ``evaluate``
and ``step`` never change the controller, so one object can serve any number of loops.  The
registry of the implementations is :mod:`robot_vib_ctrl.core.control.controllers`; one conformance
test runs over all of them (test/test_controllers.py).
"""

from dataclasses import dataclass
from functools import lru_cache
import inspect
from typing import Protocol

from numba import njit
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass
class Evaluation:
    """
    Everything one evaluation of a law produced.

    Attributes
    ----------
    qd_c : ndarray, shape (n,)
        Joint velocity command [rad/s].
    rate : ndarray, shape (dim,)
        Time derivative of the estimates ``c``.
    x_tilde : ndarray, shape (3,)
        Task-space error x - x_des [m].
    z : ndarray, shape (n,)
        Joint velocity tracking error (the law's sliding variable) [rad/s].
    qd_r : ndarray, shape (n,)
        Joint reference velocity [rad/s].
    K_v : ndarray, shape (n, n), or None
        Direct feedthrough ``d qd_c / d qd`` (asked for with ``feedthrough=True``): what the
        continuous reference mode puts in the implicit part of its step, and what limits a
        sampled implementation.

    """

    qd_c: FloatArray
    rate: FloatArray
    x_tilde: FloatArray
    z: FloatArray
    qd_r: FloatArray
    K_v: FloatArray | None = None


class Controller(Protocol):
    """The interface of a controller (see module docstring)."""

    #: the ``controller.type`` it is registered under
    name: str
    #: joint names, the command order
    joints: tuple[str, ...]
    #: size of the estimate vector ``c``
    dim: int
    #: whether it runs in the continuous reference mode (an ODE with the plant)
    continuous_time: bool
    #: whether it has estimates (``labels()`` not empty): known without building one
    has_estimates: bool

    def initial_state(self) -> FloatArray:
        """
        Return the estimates at t = 0.

        Returns
        -------
        ndarray, shape (dim,)
            Initial ``c``.

        """
        ...

    def labels(self) -> list[tuple[str, int]]:
        """Return the (label, size) segments of ``c`` (the recorded adaptive state)."""
        ...

    def evaluate(self, q: FloatArray, qd: FloatArray, x: FloatArray, x_des: FloatArray,
                 xd_des: FloatArray, c: FloatArray, feedthrough: bool = False) -> Evaluation:
        """
        Evaluate the law at one instant (``feedthrough``: also ``K_v``).

        Parameters
        ----------
        q : ndarray, shape (n,)
            Measured joint positions [rad].
        qd : ndarray, shape (n,)
            Measured joint velocities [rad/s].
        x : ndarray, shape (3,)
            Measured task-space (end-effector) position [m].
        x_des : ndarray, shape (3,)
            Reference position [m].
        xd_des : ndarray, shape (3,)
            Reference velocity [m/s].
        c : ndarray, shape (dim,)
            Estimates.
        feedthrough : bool, optional
            Also compute ``Evaluation.K_v``.

        Returns
        -------
        Evaluation
            Command, estimate rates and intermediate signals.

        """
        ...

    def project(self, c: FloatArray) -> FloatArray:
        """
        Project estimates onto their admissible set (in place; identity if none).

        Parameters
        ----------
        c : ndarray, shape (dim,)
            Estimates, modified in place.

        Returns
        -------
        ndarray, shape (dim,)
            ``c``, projected.

        """
        ...

    def step(self, dt: float, q: FloatArray, qd: FloatArray, x: FloatArray,
             x_des: FloatArray, xd_des: FloatArray, c: FloatArray,
             t: float | None = None) -> tuple[Evaluation, FloatArray]:
        """
        Take one sampled step: the command to hold for ``dt`` and the next estimates.

        Parameters
        ----------
        dt : float
            Sample period [s].
        q, qd, x, x_des, xd_des, c
            As in :meth:`evaluate`.
        t : float, optional
            Time of the measurement [s] (the built-in laws do not need it; a plugin does).

        Returns
        -------
        ev : Evaluation
            The law at this sample; ``ev.qd_c`` is the command to hold [rad/s].
        c_next : ndarray, shape (dim,)
            Estimates at ``t + dt``.

        """
        ...


    def step_rows(self, dt: float, Q: FloatArray, QD: FloatArray, X: FloatArray,
                  x_des: FloatArray, xd_des: FloatArray,
                  C: FloatArray) -> tuple[FloatArray, FloatArray]:
        """
        Take :meth:`step` for each row: the arms of a batch, one shared reference.

        :func:`step_each` does it row by row; a controller may do it at once (compiled), with
        the same numbers.

        Parameters
        ----------
        dt : float
            Sample period [s].
        Q, QD : ndarray, shape (N, n)
            Measured joint positions [rad] and velocities [rad/s].
        X : ndarray, shape (N, 3)
            Measured task-space positions [m].
        x_des, xd_des : ndarray, shape (3,)
            Reference [m] and its velocity [m/s], the same for every row.
        C : ndarray, shape (N, dim)
            Estimates.

        Returns
        -------
        U : ndarray, shape (N, n)
            Commands to hold for ``dt`` [rad/s].
        C_next : ndarray, shape (N, dim)
            Next estimates.

        """
        ...


@lru_cache(maxsize=None)
def _takes_time(cls: type) -> bool:
    try:
        return 't' in inspect.signature(cls.step).parameters
    except (TypeError, ValueError):
        return False


def step_at(ctrl: Controller, t: float, dt: float, q: FloatArray, qd: FloatArray,
            x: FloatArray, x_des: FloatArray, xd_des: FloatArray,
            c: FloatArray) -> tuple[Evaluation, FloatArray]:
    """
    Call :meth:`Controller.step` for the measurement at time ``t`` [s].

    ``t`` is passed to controllers whose ``step`` takes it (a plugin needs it); one written
    before it existed (``step(dt, q, qd, x, x_des, xd_des, c)``) is called as it expects.
    """
    if _takes_time(type(ctrl)):
        return ctrl.step(dt, q, qd, x, x_des, xd_des, c, t=t)
    return ctrl.step(dt, q, qd, x, x_des, xd_des, c)


def step_each(ctrl: Controller, dt: float, Q: FloatArray, QD: FloatArray, X: FloatArray,
              x_des: FloatArray, xd_des: FloatArray,
              C: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Return :meth:`Controller.step_rows` by one :meth:`Controller.step` per row."""
    U = np.empty(Q.shape)
    C_next = np.empty(C.shape)
    for b in range(Q.shape[0]):
        ev, C_next[b] = ctrl.step(dt, Q[b], QD[b], X[b], x_des, xd_des, C[b])
        U[b] = ev.qd_c
    return U, C_next


@njit(cache=True, inline='always')
def pinv(J_hat: FloatArray, damping: float = 0.0) -> FloatArray:
    """
    Return ``J^T (J J^T + damping^2 I)^-1``: the pseudo-inverse of (13) (0 = literal).

    ``J`` is 3 x n (a task-space Jacobian): the symmetric 3 x 3 ``A = J J^T + damping^2 I`` is
    inverted by its adjugate (numba compiles LAPACK calls for seconds; this, at once).

    Parameters
    ----------
    J_hat : ndarray, shape (3, n)
        Task-space Jacobian (estimate) [m/rad].
    damping : float, optional
        Damping of the least squares, in the units of ``J_hat`` [m/rad]; 0: plain
        pseudo-inverse.

    Returns
    -------
    ndarray, shape (n, 3)
        ``J_hat^+`` [rad/m].

    """
    n = J_hat.shape[1]
    A = np.zeros((3, 3))
    for i in range(3):
        for j in range(i, 3):
            for k in range(n):
                A[i, j] += J_hat[i, k] * J_hat[j, k]
    a, b, c = A[0, 0] + damping ** 2, A[0, 1], A[0, 2]
    d, e, f = A[1, 1] + damping ** 2, A[1, 2], A[2, 2] + damping ** 2
    co0, co1, co2 = d * f - e * e, c * e - b * f, b * e - c * d
    det = a * co0 + b * co1 + c * co2
    inv = np.empty((3, 3))
    inv[0, 0], inv[0, 1], inv[0, 2] = co0, co1, co2
    inv[1, 0], inv[1, 1], inv[1, 2] = co1, a * f - c * c, b * c - a * e
    inv[2, 0], inv[2, 1], inv[2, 2] = co2, b * c - a * e, a * d - b * b
    out = np.zeros((n, 3))
    for k in range(n):
        for j in range(3):
            for i in range(3):
                out[k, j] += J_hat[i, k] * inv[i, j]
            out[k, j] /= det
    return out


@njit(cache=True)
def limit_command(u: FloatArray, limit: float) -> tuple[FloatArray, float]:
    """
    Scale ``u`` uniformly so that ``max |u_i| <= limit`` (0 = no limit): not in the paper.

    Keeps the direction of the joint velocity command.

    Parameters
    ----------
    u : ndarray, shape (n,)
        Joint velocity command [rad/s].
    limit : float
        Largest allowed ``|u_i|`` [rad/s]; <= 0: no limit.

    Returns
    -------
    u : ndarray, shape (n,)
        Scaled command [rad/s] (``u`` itself if within the limit).
    factor : float
        Scale applied, in (0, 1].

    """
    peak = 0.0                                    # max |u_i|, NaN if any is NaN: a loop,
    for i in range(u.shape[0]):                   # not np.abs(u).max(), compiles in a tenth
        a = abs(u[i])
        if a > peak or a != a:
            peak = a
            if a != a:
                break
    if limit <= 0 or peak <= limit:
        return u, 1.0
    return u * (limit / peak), limit / peak
