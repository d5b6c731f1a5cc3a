"""Entire functions of the squared rotation angle used by the closed-form kinematics.

``F_m(x) = sum_n (-x)^n / (2n + m)!`` with ``x = theta^2``, so that

- ``F_0 = cos(theta)``, ``F_1 = sin(theta)/theta``,
- ``F_2 = (1 - cos(theta))/theta^2``, ``F_3 = (theta - sin(theta))/theta^3``,
- ``F_m = (1/(m-2)! - F_{m-2}) / x``  (upward recurrence),
- ``dF_m/dx = (m F_{m+2} - F_{m+1}) / 2``  (no division, exact).

For ``x < 4`` the power series gives the two highest indices and the downward
recurrence ``F_m = 1/m! - x F_{m+2}`` the rest; beyond, the closed forms with the
upward recurrence, where it loses no accuracy; the result is accurate to a few
ulp for every ``x >= 0``: stable at zero curvature, with no epsilon shifts.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["angle_functions"]

_SERIES_LIMIT = 4.0  # x = theta^2 below which the power series is summed
_SERIES_TERMS = 16  # 4^16 / 32! < 1e-25


def angle_functions(x: NDArray[np.float64], m_max: int = 6) -> NDArray[np.float64]:
    """Evaluate ``F_0 .. F_{m_max}`` at ``x = theta^2 >= 0``.

    Parameters
    ----------
    x : ndarray
        Squared angle [rad^2], any shape, all >= 0.
    m_max : int
        Highest index wanted.

    Returns
    -------
    ndarray
        Shape ``(m_max + 1, *x.shape)``; entry ``m`` is ``F_m(x)``.
    """
    x = np.asarray(x, dtype=float)
    out = np.empty((m_max + 1,) + x.shape)
    small = x < _SERIES_LIMIT
    xs = np.where(small, x, 0.0)
    # power series (Horner, nested ratios) for the two highest indices only ...
    for m in (m_max - 1, m_max):
        acc = np.ones_like(xs)
        for n in range(_SERIES_TERMS, 0, -1):
            acc = 1.0 - xs * acc / ((2 * n + m) * (2 * n + m - 1))
        out[m] = acc / math.factorial(m)
    # ... and the downward recurrence F_m = 1/m! - x F_{m+2}, stable for x < 4
    for m in range(m_max - 2, -1, -1):
        out[m] = 1.0 / math.factorial(m) - xs * out[m + 2]
    if np.any(~small):
        xl = np.where(small, _SERIES_LIMIT, x)
        theta = np.sqrt(xl)
        big = [np.cos(theta), np.sin(theta) / theta]
        for m in range(2, m_max + 1):
            big.append((1.0 / math.factorial(m - 2) - big[m - 2]) / xl)
        for m in range(m_max + 1):
            out[m] = np.where(small, out[m], big[m])
    return out


def angle_function_jets(
    x: NDArray[np.float64], x_t: NDArray[np.float64], x_tt: NDArray[np.float64], m: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``F_m`` and its first and second time derivatives along ``x(t)``.

    Parameters
    ----------
    x, x_t, x_tt : ndarray
        ``theta^2`` and its first and second time derivatives.
    m : int
        Index of the function.

    Returns
    -------
    f, f_t, f_tt, table : ndarray
        ``F_m``, ``dF_m/dt``, ``d^2F_m/dt^2`` and the table of ``F_0 .. F_{m+4}``.

    Notes
    -----
    ``F_m' = (m F_{m+2} - F_{m+1})/2`` and
    ``F_m'' = (F_{m+2} - (2m+1) F_{m+3} + m(m+2) F_{m+4})/4``;
    then ``f_t = F' x_t`` and ``f_tt = F'' x_t^2 + F' x_tt``.
    """
    table = angle_functions(x, m + 4)
    d1 = 0.5 * (m * table[m + 2] - table[m + 1])
    d2 = 0.25 * (table[m + 2] - (2 * m + 1) * table[m + 3] + m * (m + 2) * table[m + 4])
    return table[m], d1 * x_t, d2 * x_t * x_t + d1 * x_tt, table
