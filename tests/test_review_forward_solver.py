"""Review of the forward step solver: Newton's method on residuals built to break it.

:func:`tailload.actuated.rod_stepping.newton` is run as Python (``py_func`` of the compiled
function, or the function itself without numba) on small residuals with known roots, put
in place of the shot: a first guess whose shot is not finite, a root that Newton's method
approaches only linearly (so the iteration budget runs out above the tolerance), and a
zero step.
"""

import numpy as np
import pytest

from tailload.actuated import rod_stepping


def _python(f):
    return getattr(f, "py_func", f)


@pytest.fixture
def solve(monkeypatch):
    """``solve(F, guesses, max_iterations) -> (converged, calls, norm, x)`` by ``newton``."""

    def run(fun, guesses, max_iterations=30, tol=1e-9, accept=1e-6, jac=None):
        def residual(xs, args, out):
            out[:] = fun(np.asarray(xs, dtype=float))
            return float(np.max(np.abs(out)))

        monkeypatch.setattr(rod_stepping, "_residual", residual)
        monkeypatch.setattr(rod_stepping, "_fd_jacobian", _python(rod_stepping._fd_jacobian))
        guesses = np.atleast_2d(np.asarray(guesses, dtype=float))
        n = guesses.shape[1]
        has_jac = np.array([jac is not None])
        jac = np.zeros((n, n)) if jac is None else np.array(jac, dtype=float)
        x = np.empty(n)
        newton = _python(rod_stepping.newton)
        ok, calls, norm, _current = newton(
            guesses, guesses.shape[0], jac, has_jac, tol, max_iterations, accept, (), x
        )
        return ok, calls, norm, x

    return run


def test_a_first_guess_with_a_non_finite_shot_tries_the_others(solve):
    # the shot overflows beyond x = 5 (NaN residual); the second guess is near the root 1
    def fun(x):
        return np.where(x > 5.0, np.nan, x - 1.0)

    ok, _calls, norm, x = solve(fun, [[10.0, 10.0], [1.1, 0.9]])
    assert ok and norm < 1e-9
    np.testing.assert_allclose(x, 1.0, rtol=0, atol=1e-9)


def test_a_non_finite_residual_is_never_converged(solve):
    ok, _calls, norm, _x = solve(lambda x: np.full_like(x, np.nan), [[1.0, 2.0]])
    assert not ok and not norm < 1e-9


def test_running_out_of_iterations_above_the_tolerance_is_not_convergence(solve):
    # a root of multiplicity 6: each Newton step multiplies the residual by (5/6)^6 = 0.335,
    # so from 1 the 14 iterations end near 2e-7, between the tolerance and the floor that
    # a stalled (round-off) iteration may accept; that is not a stall: no convergence
    ok, _calls, norm, _x = solve(lambda x: x**6, [[1.0]], max_iterations=14)
    assert 1e-9 < norm < 1e-6
    assert not ok


def test_the_same_root_with_enough_iterations_converges_to_the_tolerance(solve):
    ok, _calls, norm, x = solve(lambda x: x**6, [[1.0]], max_iterations=40)
    assert ok and norm < 1e-9
    assert abs(x[0]) < (1e-9) ** (1 / 6)


def test_a_start_at_the_root_takes_no_step(solve):
    # the guess is the root: converged with the first shot, no Jacobian, no update
    ok, calls, norm, x = solve(lambda x: x - 2.0, [[2.0, 2.0]], jac=np.eye(2))
    assert ok and calls == 1 and norm == 0.0
    np.testing.assert_array_equal(x, [2.0, 2.0])


def test_a_broyden_update_with_a_zero_step_leaves_the_jacobian():
    jac = np.array([[2.0, 0.5], [0.0, 1.0]])
    before = jac.copy()
    _python(rod_stepping._broyden)(jac, np.zeros(2), np.ones(2), np.full(2, 0.5))
    np.testing.assert_array_equal(jac, before)
