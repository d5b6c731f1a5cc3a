"""Review of the forward step solver: Newton's method on residuals built to break it.

:func:`tailload.actuated.rod_stepping.newton` is run as Python (``py_func`` of the compiled
function, or the function itself without numba) on small residuals with known roots, put
in place of the shot: a first guess whose shot is not finite, a root that Newton's method
approaches only linearly (so the iteration budget runs out above the tolerance), and a
zero step. Then the initial statics solved as step 0 of the step loop against
``RodModel.statics`` on rods other than the example's (no actuators, force control,
bodies, one segment with slack cables, compliant actuators, other node counts), and its
fallback forced under force control and for a rod without actuators.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tailload import Segment, Tail
from tailload.actuated import rod_stepping
from tailload.actuated.actuation import Actuation, SegmentActuation
from tailload.actuated.material import Material
from tailload.actuated.rod import RodModel
from tailload.model.tail import Body

SRC = Path(rod_stepping.__file__).resolve().parents[2]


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


MAT = Material(youngs_modulus=200e9, poisson_ratio=0.3, core_radius=0.002)
PULL = np.array([1.0, -0.5, -0.5, 1.0, 0.0, 0.0])
PUSH = np.array([20.0, 0.0, 0.0, 30.0, 0.0, 5.0])


def _two_segments(nodes=9, bodies=(), stiffness=None):
    tail = Tail(
        segments=(Segment(length=0.25, mass=1.0), Segment(length=0.25, mass=1.0)), bodies=bodies
    )
    act = Actuation(
        segments=(
            SegmentActuation(kind="rod", count=3, radius=0.008, stiffness=stiffness),
            SegmentActuation(kind="cable", count=3, radius=0.008, offset=1.0, stiffness=stiffness),
        )
    )
    return RodModel(tail=tail, material=MAT, actuation=act, nodes=nodes)


def _one_segment(kind):
    tail = Tail(segments=(Segment(length=0.4, mass=1.0),))
    act = Actuation(segments=(SegmentActuation(kind=kind, count=3, radius=0.008),))
    return RodModel(tail=tail, material=MAT, actuation=act, nodes=7)


def _cantilever(nodes):
    steel = Material(youngs_modulus=200e9, poisson_ratio=0.3, core_radius=0.0025)
    tail = Tail(segments=(Segment(length=0.5, mass=2.25),), radius=0.0025, gravity=9.81)
    return RodModel(tail=tail, material=steel, nodes=nodes)


BODIES = (Body(s=0.25, mass=0.3, inertia=(1e-4, 1e-4, 2e-4)), Body(s=0.5, mass=0.5))
STATICS_CASES = {
    "cantilever_8_nodes": (lambda: _cantilever(8), None, None),
    "cantilever_51_nodes": (lambda: _cantilever(51), None, None),
    "force_control": (_two_segments, PUSH, None),
    "force_control_bodies": (lambda: _two_segments(bodies=BODIES[1:]), PUSH, None),
    "position_30_nodes": (lambda: _two_segments(nodes=30), None, 1e-3 * PULL),
    "position_bodies": (lambda: _two_segments(bodies=BODIES), None, 2e-3 * PULL),
    "position_compliant": (lambda: _two_segments(stiffness=2e5), None, 2e-3 * PULL),
    "position_at_zero": (_two_segments, None, np.zeros(6)),
    "one_segment_slack_cables": (lambda: _one_segment("cable"), None, [2e-3, -1e-3, -1e-3]),
    "one_segment_rods": (lambda: _one_segment("rod"), None, [2e-3, -1e-3, -1e-3]),
    "one_segment_cables_force": (lambda: _one_segment("cable"), [40.0, 0.0, 10.0], None),
}


@pytest.mark.parametrize("case", list(STATICS_CASES))
def test_step_0_is_the_statics_on_other_rods(case):
    make, forces, displacements = STATICS_CASES[case]
    rod = make()
    kw = {}
    if forces is not None:
        kw["forces"] = lambda t: np.asarray(forces, dtype=float)
    if displacements is not None:
        kw["displacements"] = lambda t: np.asarray(displacements, dtype=float)
    fw = rod.simulate(duration=0.01, time_step=0.005, **kw)
    st = rod.statics(forces=forces, displacements=displacements).state
    assert fw.iterations[0] > 0  # solved by the step loop, not by the fallback
    # both solve the same equations to 1e-12 of the scaled residual
    scale = float(np.abs(st.base_moment).max() + np.abs(st.base_force).max())
    assert np.abs(fw.position[0] - st.position).max() < 1e-12
    assert np.abs(fw.base_force[0] - st.base_force).max() < 1e-9 * scale
    assert np.abs(fw.base_moment[0] - st.base_moment).max() < 1e-9 * scale
    if st.actuator_force.size:
        tau = st.actuator_force
        assert np.abs(fw.actuator_force[0] - tau).max() < 1e-9 * np.abs(tau).max()
        # the same cables slack in both (a cable on the neutral axis may hold 1e-31 N)
        slack = 1e-9 * np.abs(tau).max()
        np.testing.assert_array_equal(fw.actuator_force[0] <= slack, tau <= slack)
    assert np.all(fw.velocity[0] == 0.0) and np.all(fw.angular_velocity[0] == 0.0)


#: Run in plain Python (no numba), the step-0 statics optionally made to fail.
FALLBACK = r"""
import json, sys
import numpy as np
from tailload import Segment, Tail
from tailload.model.tail import Body
from tailload.actuated import rod_stepping
from tailload.actuated.actuation import Actuation, SegmentActuation
from tailload.actuated.material import Material
from tailload.actuated.rod import RodModel
case, mode = sys.argv[1], sys.argv[2]
if mode == "fail":
    def fail(target, position_control, solver, g, grid, work, memory, start):
        return False, 0, 1.0, start
    rod_stepping.solve_statics = fail
mat = Material(youngs_modulus=200e9, poisson_ratio=0.3, core_radius=0.002)
if case == "cantilever":
    tail = Tail(segments=(Segment(length=0.5, mass=2.25),), radius=0.002, gravity=9.81)
    rod = RodModel(tail=tail, material=mat, nodes=7)
    kw = {}
else:
    tail = Tail(segments=(Segment(length=0.25, mass=1.0), Segment(length=0.25, mass=1.0)),
                bodies=(Body(s=0.5, mass=0.4),))
    act = Actuation(segments=(SegmentActuation(kind="rod", count=3, radius=0.008),
                              SegmentActuation(kind="cable", count=3, radius=0.008, offset=1.0)))
    rod = RodModel(tail=tail, material=mat, actuation=act, nodes=7)
    kw = {"forces": lambda t: (5.0 + 400.0 * t) * np.array([1.0, 0.0, 0.5, 2.0, 0.0, 0.0])}
sol = rod.simulate(duration=0.03, time_step=0.01, **kw)
print(json.dumps({"iterations": sol.iterations.tolist(), "tip": sol.tip_position.tolist(),
                  "force": sol.base_force.tolist(), "moment": sol.base_moment.tolist()}))
"""


def _fallback_run(case, mode):
    env = dict(os.environ, TAILLOAD_NO_NUMBA="1", PYTHONPATH=str(SRC))
    out = subprocess.run(
        [sys.executable, "-c", FALLBACK, case, mode],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    return {k: np.array(v) for k, v in json.loads(out.stdout.strip().splitlines()[-1]).items()}


@pytest.mark.parametrize("case", ["cantilever", "force_control"])
def test_the_forced_fallback_gives_the_same_run(case):
    run, fallback = _fallback_run(case, "count"), _fallback_run(case, "fail")
    assert run["iterations"][0] > 0 and fallback["iterations"][0] == 0
    assert np.abs(run["tip"] - fallback["tip"]).max() < 1e-10
    scale = np.abs(run["force"]).max() + np.abs(run["moment"]).max()
    assert np.abs(run["force"] - fallback["force"]).max() < 1e-9 * scale
    assert np.abs(run["moment"] - fallback["moment"]).max() < 1e-9 * scale
