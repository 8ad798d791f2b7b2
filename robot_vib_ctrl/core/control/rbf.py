"""Gaussian radial basis function network, eq. (3)."""

from numba import njit
import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@njit(cache=True, inline='always')
def rbf_basis(y, centres, inv_eta2):
    """
    Evaluate the basis vector S(y) of (3): ``s_k(y) = exp(-|y - mu_k|^2 / eta^2)``.

    Parameters
    ----------
    y : ndarray, shape (l,)
        Network input (the controller's ``Z_bar = (q, qd_r)``, l = 2n: [rad] and [rad/s]).
    centres : ndarray, shape (iota, l)
        Gaussian centres mu_k, in the units of ``y``.
    inv_eta2 : float
        ``1 / eta^2`` of the width eta, in the inverse squared units of ``y``.

    Returns
    -------
    ndarray, shape (iota,)
        Activations s_k(y) in (0, 1] (dimensionless).

    """
    out = np.empty(centres.shape[0])
    for k in range(centres.shape[0]):
        d2 = 0.0
        for i in range(y.shape[0]):
            d2 += (y[i] - centres[k, i]) ** 2
        out[k] = np.exp(-d2 * inv_eta2)
    return out


class RBFNetwork:
    """
    Basis vector ``S(y)`` of (3): ``s_k(y) = exp(-|y - mu_k|^2 / eta^2)``.

    Parameters
    ----------
    centres : ndarray, shape (iota, l)
        Gaussian centres mu_k.
    width : float
        Width eta (> 0).

    """

    def __init__(self, centres: FloatArray, width: float):
        centres = np.ascontiguousarray(np.atleast_2d(np.asarray(centres, dtype=float)))
        if not np.all(np.isfinite(centres)):
            raise ValueError('RBF centres must be finite')
        if not (np.isfinite(width) and width > 0):
            raise ValueError('parameter controller.rbf.width must be positive')
        self.centres, self.width = centres, float(width)
        self.inv_eta2 = 1.0 / self.width ** 2    #: 1 / eta^2, as rbf_basis takes it

    @classmethod
    def diagonal(cls, nodes: int, dim: int, span: float, width: float) -> 'RBFNetwork':
        """
        Build a network of ``nodes`` centres ``c 1_l``, c evenly spaced in [-span, span].

        Parameters
        ----------
        nodes : int
            Number of centres iota (>= 1; a single one sits at 0).
        dim : int
            Input dimension l.
        span : float
            Half-range of the centres, in the units of the input.
        width : float
            Width eta (> 0), in the units of the input.

        Returns
        -------
        RBFNetwork
            Centres of shape (nodes, dim).

        """
        if int(nodes) < 1:
            raise ValueError('parameter controller.rbf.nodes must be >= 1')
        c = np.linspace(-span, span, int(nodes)) if nodes > 1 else np.zeros(1)
        return cls(np.outer(c, np.ones(dim)), width)
