"""
Random base vibration, eq. (33): ``b_i xi_i' = -xi_i + w_i``, ``xi_i(0) = 0``.

``w_i`` is Simulink's "band-limited white noise" of power ``A_i`` and sample time ``t_c``:
independent Gaussian samples of variance ``A_i / t_c``, each held for ``t_c``.  Between samples
(33) is linear with constant input, so ``xi`` is integrated exactly at any time.
"""

from dataclasses import dataclass
import math
from typing import Any, Mapping

import numpy as np
from numpy.typing import NDArray

from .schema import Section

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class VibrationParams:
    """
    Parameters of (33).

    Attributes
    ----------
    b : ndarray, shape (r,)
        Time constants [s].
    power : ndarray, shape (r,)
        Noise power A_i (PSD height) [(m/s^2)^2 s].
    t_c : float
        Noise sample (hold) time [s].
    enabled : bool
        False gives xi = 0.

    """

    b: FloatArray
    power: FloatArray
    t_c: float
    enabled: bool = True

    @classmethod
    def from_mapping(cls, p: Mapping[str, Any]) -> 'VibrationParams':
        """
        Build from ``b``, ``power``, ``t_c``, ``enabled``: the ``sim_robot.vibration`` section.

        Defaults and ranges are :mod:`robot_vib_ctrl.core.schema`'s; ValueError names a bad
        parameter.

        Parameters
        ----------
        p : mapping
            ``b`` (3 values) [s], ``power`` (3 values) [(m/s^2)^2 s], ``t_c`` [s] and
            ``enabled``.

        Returns
        -------
        VibrationParams

        """
        S = Section('sim_robot', 'vibration.')
        S.check(p)
        return cls(S.vector(p, 'b', 3, broadcast=False), S.vector(p, 'power', 3, broadcast=False),
                   S.scalar(p, 't_c'), S.get(p, 'enabled'))


def stationary_mean_square(params: VibrationParams) -> FloatArray:
    """
    Return the analytic stationary E[xi_i^2] of (33) driven by held noise, over a hold period.

    With ``a = exp(-t_c/b)`` and ``s2 = A/t_c``, the value at sample instants is
    ``s2 (1-a)/(1+a)``; inside a hold ``xi(tau) = w + (xi_k - w) e^{-tau/b}``, whose mean square
    is averaged over ``tau`` in [0, t_c).  Tends to the white-noise value ``A / (2 b)`` as
    ``t_c -> 0``.  (The paper's 0.7143 is ``A/(pi b) atan(pi b / (50 t_c))``: see docs/model.md.)

    Parameters
    ----------
    params : VibrationParams
        ``b`` [s], ``power`` [(m/s^2)^2 s] and ``t_c`` [s].

    Returns
    -------
    ndarray, shape (3,)
        Mean square of each xi_i [(m/s^2)^2].

    """
    b, tc = params.b, params.t_c
    s2 = params.power / tc
    a = np.exp(-tc / b)
    v_k = s2 * (1 - a) / (1 + a)
    # mean over tau of (1 - e)^2 s2 + e^2 v_k with e = exp(-tau/b)
    m1 = b / tc * (1 - a)                  # mean of e
    m2 = b / (2 * tc) * (1 - a ** 2)       # mean of e^2
    return s2 * (1 - 2 * m1 + m2) + v_k * m2


def paper_mean_square(params: VibrationParams) -> FloatArray:
    """
    Return the paper's stated E[xi_i^2] = A/(pi b) atan(pi b / (50 t_c)) (Sec. V).

    Parameters
    ----------
    params : VibrationParams
        ``b`` [s], ``power`` [(m/s^2)^2 s] and ``t_c`` [s].

    Returns
    -------
    ndarray, shape (3,)
        Mean square of each xi_i [(m/s^2)^2].

    """
    return params.power / (np.pi * params.b) * np.arctan(np.pi * params.b / (50 * params.t_c))


class BaseVibration:
    """
    Sample path of (33) with a seeded generator; query ``xi(t)`` at non-decreasing times.

    Parameters
    ----------
    params : VibrationParams
    rng : numpy.random.Generator
        The only source of randomness.

    """

    def __init__(self, params: VibrationParams, rng: np.random.Generator):
        self.params = params
        self.rng = rng
        self._sigma = np.sqrt(params.power / params.t_c)
        self._decay = np.exp(-params.t_c / params.b)
        self._inv_b = 1.0 / params.b
        self._k = 0
        self._xi_k = np.zeros(3)           # xi at the start of hold interval k
        self._w = self._draw()

    def _draw(self) -> FloatArray:
        return self._sigma * self.rng.standard_normal(3)

    def xi(self, t: float) -> FloatArray:
        """
        Return the base acceleration of (33) at time ``t``.

        Parameters
        ----------
        t : float
            Time [s], not below that of the previous query.

        Returns
        -------
        ndarray, shape (3,)
            xi [m/s^2] (zeros if not ``enabled``).

        """
        if not self.params.enabled:
            return np.zeros(3)
        tc = self.params.t_c
        k = math.floor(t / tc + 1e-9)
        if k < self._k:
            raise ValueError(f'vibration queried backwards in time (t={t})')
        while self._k < k:
            self._xi_k = self._w + (self._xi_k - self._w) * self._decay
            self._w = self._draw()
            self._k += 1
        e = np.exp((k * tc - t) * self._inv_b)
        return self._w + (self._xi_k - self._w) * e
