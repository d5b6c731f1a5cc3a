"""The entire functions F_m behind the closed-form kinematics (tailload.model.special_functions)."""

import math

import numpy as np
import pytest

from tailload.model.special_functions import angle_functions


def _series(x: float, m: int) -> float:
    """Reference: the defining power series summed in exact rational arithmetic order."""
    from fractions import Fraction

    xf = Fraction(x)
    total = Fraction(0)
    term_n = 0
    while True:
        term = (-xf) ** term_n / math.factorial(2 * term_n + m)
        total += term
        if abs(term) < Fraction(1, 10**30) and term_n > 5:
            return float(total)
        term_n += 1


@pytest.mark.parametrize(
    "x", [0.0, 1e-300, 1e-12, 1e-4, 0.3, 1.0, 2.5, 3.999, 4.0, 4.001, 9.0, 30.0]
)
def test_matches_power_series(x):
    table = angle_functions(np.array([x]), 6)[:, 0]
    for m in range(7):
        ref = _series(x, m)
        assert table[m] == pytest.approx(ref, rel=2e-14, abs=1e-300)


def test_closed_forms_for_large_angles():
    theta = np.array([2.0, 5.0, 2 * np.pi, 7.5 * np.pi, 40.0])
    f = angle_functions(theta**2, 3)
    np.testing.assert_allclose(f[0], np.cos(theta), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(f[1], np.sin(theta) / theta, rtol=1e-13, atol=1e-16)
    np.testing.assert_allclose(f[2], (1 - np.cos(theta)) / theta**2, rtol=1e-13)
    np.testing.assert_allclose(f[3], (theta - np.sin(theta)) / theta**3, rtol=1e-13)


def test_derivative_identity():
    """dF_m/dx = (m F_{m+2} - F_{m+1})/2, checked by central differences."""
    x = np.array([0.0, 0.5, 3.9, 4.1, 20.0]) + 1e-3
    h = 1e-6
    hi, lo, mid = angle_functions(x + h, 6), angle_functions(x - h, 6), angle_functions(x, 6)
    for m in range(4):
        fd = (hi[m] - lo[m]) / (2 * h)
        exact = 0.5 * (m * mid[m + 2] - mid[m + 1])
        np.testing.assert_allclose(fd, exact, rtol=1e-7, atol=1e-10)
