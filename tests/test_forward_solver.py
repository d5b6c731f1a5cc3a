"""Forward model: the step solver (predictor, Jacobian reuse, statics as step 0).

The solver changed how it starts and when it recomputes its Jacobian, not what it solves:
every step still ends with its scaled residual below 1e-9. These tests compare its
outputs with the previous solver's on the cases of ``tests/data/make_solver_snapshot.py``
(stored: ``tests/data/solver_snapshot.npz``, see the note inside), check that the
initial equilibrium solved inside the step loop is ``RodModel.statics``' and that its
fallback gives the same run, and count the shots.
"""

import hashlib
import importlib.util
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tailload.actuated import rod_stepping
from tailload.actuated.rod import RodModel

DATA = Path(__file__).parent / "data"
SNAPSHOT = DATA / "solver_snapshot.npz"
SRC = Path(rod_stepping.__file__).resolve().parents[2]


def _maker():
    spec = importlib.util.spec_from_file_location(
        "make_solver_snapshot", DATA / "make_solver_snapshot.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


MAKER = _maker()


@pytest.fixture(scope="module")
def runs():
    return {name: run() for name, run in MAKER.CASES.items()}


@pytest.fixture(scope="module")
def snapshot():
    return dict(np.load(SNAPSHOT))


@pytest.mark.parametrize("case", list(MAKER.CASES))
@pytest.mark.parametrize(
    ("key", "attr"),
    [
        ("tip", "tip_position"),
        ("base_force", "base_force"),
        ("base_moment", "base_moment"),
        ("actuator_force", "actuator_force"),
    ],
)
def test_outputs_agree_with_the_previous_solver_within_its_tolerance(
    runs, snapshot, case, key, attr
):
    # Two solutions of a step whose scaled residuals are below 1e-9 differ by that times
    # the conditioning of the shot (up to about 1e5 at 5 ms on the paper's tail, more
    # with short steps, where the segments of multiple shooting keep it bounded); over
    # the run the differences stay at that level (measured at most 4e-9 of the series'
    # peak: 7e-11 m of tip path, 4.6e-6 N of tensions up to 1974 N on the example).
    new, old = getattr(runs[case], attr), snapshot[f"{case}_{key}"]
    assert new.shape == old.shape
    if old.size == 0:  # no actuators
        return
    peak = float(np.abs(old).max())
    assert float(np.abs(new - old).max()) <= 1e-7 * peak


def test_fewer_shots_per_step_than_the_previous_solver(runs, snapshot):
    # the example's 1000 steps: 6.61 shots per step before, 5.50 now (counts, not times)
    for case in ("example_position", "example_force"):
        new = runs[case].iterations[1:].mean()
        old = snapshot[f"{case}_shots"][1:].mean()
        assert new < 0.9 * old


def test_the_impulsive_start_needs_and_gets_a_new_jacobian(runs):
    # gravity switched on at rest: the first step's start is far off, the Jacobian of
    # the statics is no use; it is recomputed (6 unknowns: at least 6 shots more)
    sol = runs["cantilever_10ms"]
    assert sol.iterations[1] >= 6 + 2
    assert np.all(np.isfinite(sol.tip_position))


def test_step_0_is_the_statics_of_the_first_inputs(runs):
    actuated = MAKER.example("position")
    rod = RodModel(
        tail=actuated.case.tail,
        material=actuated.material,
        actuation=actuated.actuation,
        nodes=actuated.simulation.nodes,
    )
    fw = runs["example_position"]
    st = rod.statics(displacements=fw.actuator_displacement[0]).state
    # both solve the same equations to 1e-12 of the scaled residual
    assert np.abs(fw.position[0] - st.position).max() < 1e-12
    assert np.abs(fw.base_force[0] - st.base_force).max() < 1e-9 * np.abs(st.base_force).max()
    assert np.abs(fw.base_moment[0] - st.base_moment).max() < 1e-9 * np.abs(st.base_force).max()
    tau = st.actuator_force
    assert np.abs(fw.actuator_force[0] - tau).max() < 1e-9 * np.abs(tau).max()
    assert np.all(fw.velocity[0] == 0.0) and np.all(fw.angular_velocity[0] == 0.0)
    assert fw.iterations[0] > 0  # its shots are counted at step 0


#: Run in plain Python (no numba): count the shots and optionally fail the step-0 statics.
COUNT = r"""
import json, sys
import numpy as np
from tailload import Segment, Tail
from tailload.actuated import rod_stepping
from tailload.actuated.actuation import Actuation, SegmentActuation
from tailload.actuated.material import Material
from tailload.actuated.rod import RodModel
calls = [0]
shoot = rod_stepping.shoot_residual
def counted(*args):
    calls[0] += 1
    return shoot(*args)
rod_stepping.shoot_residual = counted
if sys.argv[1] == "fail":
    def fail(target, position_control, solver, g, grid, work, memory, start):
        return False, 0, 1.0, start
    rod_stepping.solve_statics = fail
tail = Tail(segments=(Segment(length=0.25, mass=1.0), Segment(length=0.25, mass=1.0)))
mat = Material(youngs_modulus=200e9, poisson_ratio=0.3, core_radius=0.002)
act = Actuation(segments=(SegmentActuation(kind="rod", count=3, radius=0.008),
                          SegmentActuation(kind="cable", count=3, radius=0.008, offset=1.0)))
rod = RodModel(tail=tail, material=mat, actuation=act, nodes=9)
pull = lambda t: 1e-3 * t / 0.04 * np.array([1.0, -0.5, -0.5, 1.0, 0.0, 0.0])
sol = rod.simulate(duration=0.04, time_step=0.01, displacements=pull)
print(json.dumps({"calls": calls[0], "iterations": sol.iterations.tolist(),
                  "tip": sol.tip_position.tolist(), "tension": sol.actuator_force.tolist()}))
"""


def _count(mode):
    env = dict(os.environ, TAILLOAD_NO_NUMBA="1", PYTHONPATH=str(SRC))
    out = subprocess.run(
        [sys.executable, "-c", COUNT, mode], capture_output=True, text=True, env=env, check=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def counted_runs():
    return {mode: _count(mode) for mode in ("count", "fail")}


def test_iterations_count_every_shot_of_the_run(counted_runs):
    run = counted_runs["count"]
    assert sum(run["iterations"]) == run["calls"]
    assert all(k >= 2 for k in run["iterations"][1:])  # the start and at least one update


def test_a_failed_step_0_falls_back_to_the_statics_with_the_same_run(counted_runs):
    run, fallback = counted_runs["count"], counted_runs["fail"]
    assert fallback["iterations"][0] == 0  # step 0 by RodModel.statics (not counted)
    tip, tip_fb = np.array(run["tip"]), np.array(fallback["tip"])
    tau, tau_fb = np.array(run["tension"]), np.array(fallback["tension"])
    assert np.abs(tip - tip_fb).max() < 1e-10
    assert np.abs(tau - tau_fb).max() < 1e-7 * np.abs(tau).max()


def test_the_kernels_digest_matches_rod_kernels():
    # numba caches a function by its own file's contents: rod_stepping's compiled
    # functions hold copies of rod_kernels' and must be recompiled when it changes
    source = (Path(rod_stepping.__file__).parent / "rod_kernels.py").read_bytes()
    assert rod_stepping.KERNELS_DIGEST == hashlib.sha256(source).hexdigest(), (
        "update rod_stepping.KERNELS_DIGEST to the SHA-256 of rod_kernels.py"
    )


def test_small_solve_of_a_singular_matrix_gives_nan_not_a_division_error():
    """A column without a non-zero pivot: x is nan (a failed step for the callers' checks);
    a regular system: -a^-1 b as numpy solves it (numba's kernel: the plain function is
    the subject of the uncompiled runs)."""
    from tailload.actuated import rod_kernels

    assert rod_kernels.compile_kernels()
    solve_small = rod_kernels.solve_small
    assert hasattr(solve_small, "py_func")  # numba's dispatcher

    rng = np.random.default_rng(3)
    a = rng.normal(size=(6, 6))
    b = rng.normal(size=6)
    x = np.empty(6)
    solve_small(a.copy(), b.copy(), x)
    np.testing.assert_allclose(x, -np.linalg.solve(a, b), rtol=1e-12, atol=1e-12)
    for col in (0, 3, 5):
        singular = a.copy()
        singular[:, col] = 0.0
        x[:] = 0.0
        solve_small(singular, b.copy(), x)
        assert np.isnan(x).all()
    dependent = a.copy()
    dependent[:, 4] = 0.0
    dependent[:, 2] = 0.0
    solve_small(dependent, b.copy(), x)
    assert np.isnan(x).all()


def _loops_without_reference_counting():
    """numba's builds of the shot and of the four sample loops (all kernels compiled)."""
    from tailload.actuated import rod_kernels
    from tailload.model import loading_kernel

    assert rod_kernels.compile_kernels()
    loading_kernel.jit_helpers()
    loading_kernel.jit_vector_kernels()
    return (
        rod_kernels.shoot,
        loading_kernel._samples,
        loading_kernel._samples_moving,
        loading_kernel._samples_vector,
        loading_kernel._samples_moving_vector,
    )


@pytest.mark.skipif(bool(os.environ.get("TAILLOAD_NO_NUMBA")), reason="numba's builds")
def test_the_shot_and_the_sample_loops_run_without_reference_counting():
    """The per-shot and per-sample loops are numba's no-reference-counting builds (what
    makes them fast), and such a build refuses to allocate instead of leaking."""
    import numba

    from tailload.actuated import rod_kernels
    from tailload.model import loading_kernel

    loops = _loops_without_reference_counting()
    for loop in loops:
        assert loop.targetoptions.get("_nrt") is False, loop
    for plain in (rod_kernels.shoot_residual, loading_kernel._JIT_VECTOR["run_moving"]):
        assert plain.targetoptions.get("_nrt", True) is not False

    def allocates(x):
        work = np.empty(x.shape[0])
        x[0] = work[0]

    def copies(x, y):  # a slice copy may need a temporary (overlap): an allocation too
        x[:] = y

    borrowing = numba.njit(**rod_kernels._NO_REFERENCE_COUNTING)
    refused = "NRT required|Only accept returning of array passed"
    with pytest.raises(numba.core.errors.NumbaError, match=refused):
        borrowing(allocates)(np.ones(3))
    with pytest.raises(numba.core.errors.NumbaError, match=refused):
        borrowing(copies)(np.ones(3), np.zeros(3))


@pytest.mark.skipif(bool(os.environ.get("TAILLOAD_NO_NUMBA")), reason="numba's builds")
def test_the_loops_without_reference_counting_call_only_inlined_functions():
    """numba refuses an allocation written in such a loop or inlined into it, not one made by
    a separately compiled function it calls (which would leak): every compiled function
    these loops call, and every one those call, is inlined into them or is itself built
    without reference counting (and so refuses to allocate too)."""
    from numba.core.registry import CPUDispatcher

    def callees(kernel):
        names = kernel.py_func.__code__.co_names
        found = (kernel.py_func.__globals__.get(name) for name in names)
        return [f for f in found if isinstance(f, CPUDispatcher)]

    for loop in _loops_without_reference_counting():
        seen, todo = set(), callees(loop)
        assert todo, loop  # the walk finds the helpers
        while todo:
            f = todo.pop()
            if id(f) in seen:
                continue
            seen.add(id(f))
            inlined = f.targetoptions.get("inline") == "always"
            assert inlined or f.targetoptions.get("_nrt") is False, (loop, f)
            todo.extend(callees(f))
