"""The sweep kernel against the general path it replaces in the sweeps.

:func:`tailload.sweeps.metrics.case_metrics` computes the loads at the joints with
:func:`tailload.model.loading.joint_loading_pass` (the layout built in one compiled call,
each segment's nodes several at a time) and the Simpson weights compiled;
:func:`tailload.sweeps.metrics.case_metrics_reference` keeps the general path
(:func:`tailload.model.loading.loading_pass`: the numpy layout, then the same loading loop;
numpy Simpson weights). Both do the same operations in the same order: the layouts are asserted
identical, the metrics within 1e-13 of each metric's scale (they are identical bit for bit
on the machines tested; a peak time may move only between ties), on random designs with
density jumps and tapers, bodies, one to three segments, bends on both branches of the
angle functions, uneven time grids and the base series.
"""

from __future__ import annotations

import numpy as np
import pytest

from tailload import Body, FunctionTrajectory, QuadratureOptions, Segment, Tail, WaypointTrajectory
from tailload.cases.tail_case import Case
from tailload.model import loading
from tailload.model.loading_kernel import compiled, vector_kernels, with_waypoints
from tailload.sweeps.metrics import (
    STATISTICS,
    _case_result,
    _fast_weights,
    _parts,
    case_metrics,
    case_metrics_reference,
    metric_attributes,
    metric_names,
    sample_times,
    simpson_weights,
)

needs_numba = pytest.mark.skipif(not compiled(), reason="numba switched off (TAILLOAD_NO_NUMBA)")


def random_case(rng: np.random.Generator, n_seg: int, bend: str) -> Case:
    """A random tail and waypoint motion.

    ``bend``: ``"paper"`` (each segment within pi/2, the series branch of the angle
    functions at every node), ``"strong"`` (up to 3.5 rad: some nodes past it, on the
    trigonometric branch) or ``"wild"`` (up to 40 rad: many quadrature pieces).
    """
    lengths = rng.uniform(0.06, 0.4, n_seg)
    masses = rng.uniform(0.2, 1.6, n_seg)
    if rng.random() < 0.3:  # no density jump at the joints
        masses[:] = masses[0]
        lengths[:] = lengths[0]
    segments = []
    for length, mass in zip(lengths, masses):
        density = (1.0, 1.0) if rng.random() < 0.6 else tuple(rng.uniform(0.1, 2.0, 2))
        segments.append(Segment(length=float(length), mass=float(mass), density=density))
    total = float(lengths.sum())
    bodies = []
    for _ in range(int(rng.integers(0, 3))):
        where = rng.choice(["joint", "tip", "any"])
        s = {"joint": float(np.cumsum(lengths)[0]), "tip": total, "any": rng.uniform(0, total)}
        bodies.append(
            Body(
                s=float(s[where]),
                mass=float(rng.uniform(0.0, 0.3)),
                inertia=tuple(rng.uniform(0, 1e-3, 3)),
            )
        )
    tail = Tail(
        segments=tuple(segments),
        radius=float(rng.choice([0.0, 0.01, 0.03])),
        gravity=float(rng.choice([9.81, 0.0, 3.7])),
        blend=float(rng.choice([0.0, 0.01, 0.02])),
        bodies=tuple(bodies),
    )
    n_span = int(rng.integers(1, 4))
    top = {"paper": np.pi / 2, "strong": 3.5, "wild": 40.0}[bend]
    angle = rng.uniform(-top, top, (n_seg, n_span + 1, 2)) / np.sqrt(2)
    if rng.random() < 0.3:
        angle[:, :, 1] = 0.0  # planar
    waypoints = angle / lengths[:, None, None]
    traj = WaypointTrajectory(durations=tuple(rng.uniform(0.2, 3.0, n_span)), waypoints=waypoints)
    return Case(tail=tail, trajectory=traj, samples=int(rng.integers(2, 300)))


def _designs(seed: int, count: int) -> list[Case]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        bend = ("paper", "paper", "strong", "wild")[i % 4]
        out.append(random_case(rng, int(rng.integers(1, 4)), bend))
    return out


def _unit_scales(names: tuple[str, ...], ref: np.ndarray) -> np.ndarray:
    """Per metric: the largest finite |value| among the case's metrics of the same unit."""
    units = [metric_attributes(n)["units"] for n in names]
    scale: dict[str, float] = {}
    for u, v in zip(units, ref):
        if np.isfinite(v):
            scale[u] = max(scale.get(u, 0.0), abs(v))
    return np.array([max(scale.get(u, 0.0), 1e-300) for u in units])


def assert_metrics_agree(t, got, ref, names, series, joint_mag) -> bool:
    """Every metric within 1e-13 of its scale; a peak time may move only between ties.

    The scale of a statistic of a force or moment component is the peak of that vector
    (same part; a component at round-off level is compared at the scale of its vector),
    times the duration for an impulse; ``range_pct`` carries the round-off of ``|v(t0)|``
    it is divided by. ``series (n_t, 18)``: the reference base series; ``joint_mag()``:
    the reference ``(|n|, |m|)`` at the joints, ``(n_t, n_joints)`` each. Returns whether
    every metric is equal bit for bit.
    """
    np.testing.assert_array_equal(np.isnan(got), np.isnan(ref))
    n_stat = len(STATISTICS)
    duration = t[-1] - t[0]
    for k, name in enumerate(names):
        a, b = got[k], ref[k]
        if a == b or (np.isnan(a) and np.isnan(b)):
            continue
        if name == "tip_path_length":
            assert abs(a - b) <= 1e-13 * abs(b), name
            continue
        if name.startswith("joint"):
            j = int(name[5 : name.index("_")])
            assert not name.endswith("_s"), name  # the joints' arc lengths are copied
            mag = joint_mag()[0 if "_force_" in name else 1][:, j]
            tol = 1e-13 * max(mag.max(), 1e-300)
            if name.endswith("peak_time"):  # the peak reached at both times (a tie)
                for when in (a, b):
                    assert mag[np.searchsorted(t, when)] >= mag.max() - tol, name
                continue
            assert abs(a - b) <= tol, (name, a, b)
            continue
        col, stat = k // n_stat, STATISTICS[k % n_stat]
        v = series[:, col]
        size = max(np.abs(series[:, 3 * (col // 3) : 3 * (col // 3) + 3]).max(), 1e-300)
        if stat == "peak_time":
            for when in (a, b):
                assert abs(v[np.searchsorted(t, when)]) >= np.abs(v).max() - 1e-13 * size, name
            continue
        if stat == "impulse":
            scale = size * duration
        elif stat == "range_pct":  # both finite: |v(t0)| > 1e-9 of the peak
            scale = (100.0 + abs(b)) * size / abs(v[0])
        else:
            scale = size
        assert abs(a - b) <= 1e-13 * scale, (name, a, b)
    return bool(np.array_equal(got, ref, equal_nan=True))


def _reference_loads(tail, traj, t):
    """The general path at the joints: what :func:`loading.joint_loading_pass` replaces."""
    return loading.loading_pass(tail, traj, t, np.asarray(tail.joints[:-1]))


@needs_numba
def test_case_metrics_equal_the_general_path_on_random_designs():
    """300 random designs, base series included: identical to round-off (here: bit for bit)."""
    identical = 0
    cases = _designs(11, 300)
    for case in cases:
        got = case_metrics(case, series=True)
        ref = case_metrics_reference(case, series=True)
        np.testing.assert_array_equal(got.time, ref.time)
        assert got.series is not None and ref.series is not None
        scale = np.abs(ref.series).max(axis=0)
        assert np.all(np.abs(got.series - ref.series) <= 1e-13 * np.maximum(scale, 1e-300))
        names = metric_names(len(case.tail.segments))

        def joint_mag(case=case, t=ref.time):
            il, _ = _reference_loads(case.tail, case.trajectory, t)
            return np.linalg.norm(il.total.force, axis=-1), np.linalg.norm(il.total.moment, axis=-1)

        identical += assert_metrics_agree(
            ref.time, got.values, ref.values, names, ref.series, joint_mag
        )
    print(f"{identical} of {len(cases)} designs identical bit for bit")


@needs_numba
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_joint_loads_equal_the_general_path_on_uneven_times(seed):
    """Random, uneven times (some before the start and after the end of the motion): the
    loads at the joints and the tip velocity, then the metrics with both Simpson weights."""
    rng = np.random.default_rng(seed)
    for i in range(40):
        case = random_case(rng, 1 + i % 3, ("paper", "strong", "wild")[i % 3])
        duration = case.trajectory.duration
        n_t = int(rng.integers(2, 200))
        t = np.sort(rng.uniform(-0.2, duration + 0.3, n_t))
        t[0] = -0.25  # distinct samples
        il, tip = loading.joint_loading_pass(case.tail, case.trajectory, t)
        ref, ref_tip = _reference_loads(case.tail, case.trajectory, t)
        for a, b in (
            (il.total.force, ref.total.force),
            (il.total.moment, ref.total.moment),
            (il.gravity.force, ref.gravity.force),
            (il.gravity.moment, ref.gravity.moment),
            (il.inertia.force, ref.inertia.force),
            (il.inertia.moment, ref.inertia.moment),
            (tip, ref_tip),
        ):
            assert a.shape == b.shape
            assert np.abs(a - b).max() <= 1e-14 * max(np.abs(b).max(), 1e-300)
        np.testing.assert_array_equal(il.s, ref.s)
        joints = np.asarray(case.tail.joints[:-1])
        got = _case_result(t, _parts(il), tip, joints, True, _fast_weights)
        want = _case_result(t, _parts(ref), ref_tip, joints, True, None)
        assert want.series is not None

        def joint_mag(ref=ref):
            return np.linalg.norm(ref.total.force, axis=-1), np.linalg.norm(
                ref.total.moment, axis=-1
            )

        names = metric_names(len(case.tail.segments))
        assert_metrics_agree(t, got.values, want.values, names, want.series, joint_mag)


def _general_layout(tail: Tail, traj: WaypointTrajectory, options: QuadratureOptions):
    joints = np.asarray(tail.joints[:-1])
    k_max = np.asarray(traj.max_curvature(), dtype=float)
    lay = loading._layout(tail, k_max, loading.internal_arc_lengths(tail, joints), options)
    return with_waypoints(
        lay.ints, lay.floats, np.asarray(traj.durations, float), np.asarray(traj.waypoints, float)
    )


def _joint_layout(tail: Tail, traj: WaypointTrajectory, options: QuadratureOptions):
    bodies = sorted(tail.bodies, key=lambda b: b.s)
    gl_x, gl_w = loading._gauss_legendre(options.nodes)
    segments = [(s.length, s.mass, *s.density) for s in tail.segments]
    status, ints, floats = vector_kernels()["checked_layout"](
        np.zeros(1),
        np.inf,
        float(tail.gravity),
        0.25 * tail.radius**2,
        np.array(segments, dtype=float),
        tail.joints,
        tail.length,
        float(tail.blend),
        float(options.max_piece_angle),
        gl_x,
        gl_w,
        np.array([b.s for b in bodies], dtype=float),
        np.array([b.mass for b in bodies], dtype=float),
        np.array([b.inertia for b in bodies], dtype=float).reshape(-1, 3),
        np.asarray(traj.durations, dtype=float),
        np.ascontiguousarray(traj.waypoints, dtype=float),
    )
    assert status == 0
    return ints, floats


@needs_numba
@pytest.mark.parametrize(
    "options",
    [
        QuadratureOptions(),
        QuadratureOptions(nodes=3, max_piece_angle=0.2),
        QuadratureOptions(nodes=13),
    ],
)
def test_compiled_layout_is_the_general_layout(options):
    """The packed layout of the joints, integers and floats, identical to the numpy one
    (more than 128 nodes in a segment too: numpy's pairwise sum of the mass beyond)."""
    rng = np.random.default_rng(options.nodes)
    most = 0
    for i in range(60):
        case = random_case(rng, 1 + i % 3, ("paper", "strong", "wild")[i % 3])
        ints, floats = _joint_layout(case.tail, case.trajectory, options)
        ref_ints, ref_floats = _general_layout(case.tail, case.trajectory, options)
        np.testing.assert_array_equal(ints, ref_ints)
        np.testing.assert_array_equal(floats, ref_floats)
        most = max(most, int(ints[1]) // len(case.tail.segments))
    assert most > 128


@needs_numba
def test_compiled_layout_declines_too_many_pieces():
    """Beyond a million pieces the compiled layout returns nothing (the general one decides)."""
    tail = Tail.uniform(length=0.5, mass=1.0)
    traj = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 3.0]])
    ints, floats = _joint_layout(tail, traj, QuadratureOptions(max_piece_angle=1e-7))
    assert ints.shape == (0,) and floats.shape == (0,)


@needs_numba
@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7, 8, 11, 64, 501, 1000])
def test_compiled_simpson_weights_are_numpys(n):
    rng = np.random.default_rng(n)
    for t in (np.linspace(0.0, 2.5, n), np.cumsum(rng.uniform(0.01, 1.0, n)) - 3.0):
        w = _fast_weights(t)
        assert w is not None
        np.testing.assert_array_equal(w, simpson_weights(t))
    assert _fast_weights(np.array([0.0, 1.0, 1.0])) is None
    assert _fast_weights(np.array([0.0, np.nan, 2.0])) is None


@needs_numba
def test_joint_layout_arrays_are_the_joint_loading_pass():
    """The arrays the sweep metrics take apart (the joint layout run) are those of the
    joint loading pass, and the case metrics from them those from its InternalLoading,
    bit for bit."""
    rng = np.random.default_rng(5)
    for i in range(12):
        case = random_case(rng, 1 + i % 3, ("paper", "strong", "wild")[i % 3])
        t = case.times()
        layout = loading.joint_layout(case.tail, case.trajectory, t)
        il, tip = loading.joint_loading_pass(case.tail, case.trajectory, t)
        if layout is None:  # a joint inside a piece: both on the general path
            continue
        t_arr, joints = layout.times, layout.joints
        out, tip_arrays = loading.run_joint_layout(layout)
        np.testing.assert_array_equal(joints, case.tail.joints)
        np.testing.assert_array_equal(t_arr, t)
        np.testing.assert_array_equal(tip_arrays, tip)
        for k, part in enumerate((il.gravity, il.inertia)):
            np.testing.assert_array_equal(out[:, k], part.force)
            np.testing.assert_array_equal(out[:, 2 + k], part.moment)
        np.testing.assert_array_equal(out[:, 4], il.total.force)
        np.testing.assert_array_equal(out[:, 5], il.total.moment)
        joint_values = _case_result(t, _parts(il), tip, joints[:-1], False, _fast_weights).values
        np.testing.assert_array_equal(case_metrics(case).values, joint_values)


def test_other_trajectories_take_the_general_path():
    tail = Tail.uniform(length=0.5, mass=2.0, segments=2)

    def motion(t):
        c = np.zeros((np.size(t), 2, 2))
        c[:, 0, 0] = 3.0 * np.sin(np.asarray(t))
        return c, 0 * c, 0 * c

    traj = FunctionTrajectory(function=motion, n_segments=2, duration=1.0)
    t = np.linspace(0.0, 1.0, 7)
    il, tip = loading.joint_loading_pass(tail, traj, t)
    ref, ref_tip = _reference_loads(tail, traj, t)
    np.testing.assert_array_equal(il.total.force, ref.total.force)
    np.testing.assert_array_equal(il.total.moment, ref.total.moment)
    np.testing.assert_array_equal(tip, ref_tip)


def test_motion_too_fast_is_named_as_on_the_general_path():
    tail = Tail.uniform(length=0.5, mass=1.0)
    traj = WaypointTrajectory.from_beta(durations=[1e-200, 1.0], beta=[[0.0, 3.0, 0.0]])
    for run in (loading.joint_loading_pass, _reference_loads):
        with pytest.raises(ValueError, match=r"trajectory: the motion is too fast .* t = 5e-201 s"):
            run(tail, traj, [0.0, 0.5e-200])


def test_bend_limit_is_named_as_on_the_general_path():
    tail = Tail.uniform(length=0.5, mass=1.0)
    traj = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 3000.0]])
    for run in (loading.joint_loading_pass, _reference_loads):
        with pytest.raises(ValueError, match=r"trajectory.segments\[0\]: bends segment 0 by"):
            run(tail, traj, [0.0, 1.0])


def test_uncompiled_metrics_equal_the_compiled_ones(plain_and_compiled):
    """TAILLOAD_NO_NUMBA=1: the general path in plain Python and numpy, the same metrics."""
    code = (
        "import json\n"
        "from tailload import Body, Segment, Tail, WaypointTrajectory\n"
        "from tailload.cases.tail_case import Case\n"
        "from tailload.sweeps.metrics import case_metrics\n"
        "tail = Tail(segments=(Segment(length=0.3, mass=1.2), "
        "Segment(length=0.2, mass=0.5, density=(1.0, 0.3))), "
        "bodies=(Body(s=0.1, mass=0.05, inertia=(1e-4, 2e-4, 3e-4)),))\n"
        "traj = WaypointTrajectory.from_beta(durations=[0.5, 0.4], beta=[[0, 5, 1], [0, -7, 2]], "
        "gamma=[[0, 2, 0], [0, 4, 1]])\n"
        "m = case_metrics(Case(tail=tail, trajectory=traj, samples=9), series=True)\n"
        "print(json.dumps([m.values.tolist(), m.series.tolist()]))\n"
    )
    (plain, plain_series), (fast, fast_series) = (
        (np.array(values, dtype=float), np.array(series))
        for values, series in plain_and_compiled(code)
    )
    names = metric_names(2)
    np.testing.assert_array_equal(np.isnan(plain), np.isnan(fast))
    scale = _unit_scales(names, fast)
    ok = np.isfinite(fast)
    assert np.all(np.abs(plain[ok] - fast[ok]) <= 1e-13 * scale[ok])
    assert np.abs(plain_series - fast_series).max() <= 1e-14 * np.abs(fast_series).max()


@pytest.mark.parametrize("seed", [0, 1, 7, 12345, 2**40])
def test_latin_hypercube_is_scipys(seed):
    """The sweeps' Latin hypercube (scipy.stats not imported) gives SciPy's numbers."""
    from scipy.stats import qmc

    from tailload.sweeps.design import latin_hypercube

    for n in (1, 2, 7, 1000):
        for d in (1, 2, 6):
            want = qmc.LatinHypercube(d=d, seed=np.random.default_rng(seed)).random(n)
            np.testing.assert_array_equal(latin_hypercube(n, d, seed), want)
    unit = latin_hypercube(50, 3, None)  # unseeded: still one point in every stratum
    for j in range(3):
        np.testing.assert_array_equal(np.sort(np.floor(unit[:, j] * 50)), np.arange(50))


@pytest.mark.parametrize("samples", [0, 1, 2, 3, 7, 501, 1000, 4097])
def test_sample_times_are_numpys_linspace(samples):
    """The sweep's time samples: numpy.linspace(0, duration, samples) bit for bit, for random
    durations and the edge cases numpy handles itself (zero, subnormal, huge, negative)."""
    rng = np.random.default_rng(samples)
    durations = [*rng.uniform(0.01, 10.0, 200), *(10.0 ** rng.uniform(-300, 300, 100))]
    durations += [0.0, 5e-324, 1e-310, 1.7e308, -2.5, 2.5]
    for d in durations:
        got, want = sample_times(float(d), samples), np.linspace(0.0, float(d), samples)
        assert got.dtype == want.dtype and got.flags.writeable
        np.testing.assert_array_equal(got, want)
        assert np.array_equal(np.signbit(got), np.signbit(want))


@needs_numba
def test_checked_joint_layout_is_the_joint_layout():
    """The layout checked in the compiled call (times, bends; the largest curvatures found
    there) is the general layout of the largest curvatures numpy finds, integers and
    floats; the times and bends refused as before."""
    rng = np.random.default_rng(17)
    options = QuadratureOptions()
    for i in range(60):
        case = random_case(rng, 1 + i % 3, ("paper", "strong", "wild")[i % 3])
        layout = loading.joint_layout(case.tail, case.trajectory, case.times())
        if layout is None:
            continue
        ints, floats = _general_layout(case.tail, case.trajectory, options)
        np.testing.assert_array_equal(layout.ints, ints)
        np.testing.assert_array_equal(layout.floats, floats)
    tail = Tail.uniform(length=0.5, mass=1.0, segments=2)
    bent = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 1.0], [0.0, 4001.0]])
    calm = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 1.0], [0.0, 2.0]])
    for t in ([0.0, np.nan], [np.inf, 1.0]):
        for traj in (bent, calm):  # the times are named first
            with pytest.raises(ValueError, match=r"^t: must be finite"):
                loading.joint_layout(tail, traj, t)
    with pytest.raises(ValueError, match=r"trajectory.segments\[1\]: bends segment 1 by"):
        loading.joint_layout(tail, bent, [0.0, 1.0])
    with pytest.raises(ValueError, match=r"^t: must be one-dimensional"):
        loading.joint_layout(tail, calm, [[0.0, 1.0]])
    with pytest.raises(ValueError, match=r"need one per tail segment"):
        loading.joint_layout(Tail.uniform(length=0.5, mass=1.0), calm, [0.0, 1.0])


@needs_numba
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_fixed_base_loop_equals_the_scalar_reference(seed):
    """The engine's fixed-base loop (each segment's nodes several at a time) against the
    scalar loop it replaced, kept as its reference: random tails with bodies, density jumps
    and tapers, one to three segments, bends on both branches of the angle functions and
    past many pieces; sections at the base, at the joints, inside pieces, in order and out
    of it (four or more of a segment's sections in order take the branch-free positions);
    waypoint motions and the same motion given as a curvature state (a trajectory of any
    other kind). Loads
    and tip velocities within 1e-13 of their peaks (bit for bit where the compiler fuses
    the same multiply-adds)."""

    _loop_equals_its_reference(seed, "run")


@needs_numba
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_moving_base_loop_equals_the_scalar_reference(seed):
    """The moving base's loop (each segment's nodes several at a time) against its scalar
    reference, as the fixed base's above, every sample with its own random base motion:
    angular velocity and acceleration, base-point acceleration and a gravity vector in
    any direction."""
    _loop_equals_its_reference(seed, "run_moving")


def _loop_equals_its_reference(seed, name):
    from tailload.model.loading_kernel import kernels, reference_kernels

    run, ref = kernels()[name], reference_kernels()[name]
    rng = np.random.default_rng(100 + seed + (0 if name == "run" else 50))
    for case in _designs(seed + 40, 40):
        tail, traj = case.tail, case.trajectory
        t = np.sort(rng.uniform(-0.2, traj.duration + 0.2, int(rng.integers(1, 60))))
        base = ()
        if name == "run_moving":  # Omega [rad/s], dOmega [rad/s^2], a0, g_B [m/s^2]
            scales = np.repeat([3.0, 10.0, 5.0, 10.0], 3)
            base = (rng.uniform(-1.0, 1.0, (t.shape[0], 12)) * scales,)
        sections = [np.zeros(1), np.asarray(tail.joints[:-1])]
        sections.append(np.sort(rng.uniform(0.0, tail.length, int(rng.integers(1, 18)))))
        sections.append(rng.permutation(np.r_[sections[-1], rng.uniform(0.0, tail.length, 9)]))
        for s in sections:
            s = loading.internal_arc_lengths(tail, s)
            prep = loading._prepare(tail, traj, t, s, QuadratureOptions())
            state = np.array(traj.evaluate(t), dtype=float)
            no_spans = prep.ints.copy()
            no_spans[6] = 0  # the curvature state given instead of the waypoints
            for ints, st_ in ((prep.ints, loading._NO_STATE), (no_spans, state)):
                got = [np.empty((t.shape[0], 6, s.shape[0], 3)), np.empty((t.shape[0], 3))]
                want = [np.empty_like(got[0]), np.empty_like(got[1])]
                assert run(t, st_, ints, prep.floats, *base, *got) == -1
                assert ref(t, st_, ints, prep.floats, *base, *want) == -1
                for part in ([0, 1, 4], [2, 3, 5]):  # forces, then moments
                    peak = max(np.abs(want[0][:, part]).max(), 1e-300)
                    assert np.abs(got[0][:, part] - want[0][:, part]).max() <= 1e-13 * peak
                peak = max(np.abs(want[1]).max(), 1e-300)
                assert np.abs(got[1] - want[1]).max() <= 1e-13 * peak
