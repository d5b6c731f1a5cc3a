"""Base and internal loading against closed forms and the rod equations (paper Eqs. 1-5)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from tailload import (
    Body,
    QuadratureOptions,
    Segment,
    Tail,
    WaypointTrajectory,
    base_loading,
    compute_kinematics,
    internal_loading,
)

G = 9.81


def _static(beta_gamma, n_seg=1):
    wp = np.repeat(np.asarray(beta_gamma, float).reshape(n_seg, 1, 2), 2, axis=1)
    return WaypointTrajectory(durations=(1.0,), waypoints=wp)


def _peak_scale(load):
    return np.abs(load.total.force).max(), np.abs(load.total.moment).max()


def test_table1_straight_tail():
    """closed form: f = (-M g, 0, 0), m = (0, -M g L/2, 0); Table 1: -22.0725 N, -5.518125 N m."""
    tail = Tail.uniform(length=0.5, mass=2.25, segments=2)
    load = base_loading(tail, _static([[0, 0], [0, 0]], 2), [0.0, 0.5])
    np.testing.assert_allclose(load.total.force, [[-22.0725, 0, 0]] * 2, rtol=1e-15, atol=1e-14)
    np.testing.assert_allclose(load.total.moment, [[0, -5.518125, 0]] * 2, rtol=1e-15, atol=1e-14)
    np.testing.assert_array_equal(load.inertia.force, 0.0)


@pytest.mark.parametrize("k, phi", [(3.0, 0.0), (9.0, 0.7), (20.0, -2.0), (40.0, np.pi)])
@pytest.mark.parametrize("density", [(1.0, 1.0), (1.0, 0.0), (0.3, 2.0)])
def test_static_arc_against_independent_quadrature(k, phi, density):
    """Static arc with linear density: base wrench = -int rhoA p x g x ds, by scipy.quad."""
    length, mass = 0.6, 1.7
    tail = Tail(segments=(Segment(length=length, mass=mass, density=density),), radius=0.02)
    load = base_loading(tail, _static([[k * np.cos(phi), k * np.sin(phi)]]), [0.0])
    a, b = density
    rho = lambda s: mass * (a + (b - a) * s / length) / (length * (a + b) / 2)  # noqa: E731

    def pos(s):
        r = (1 - np.cos(k * s)) / k
        return np.array([r * np.cos(phi), r * np.sin(phi), np.sin(k * s) / k])

    def component(i):
        return -quad(
            lambda s: rho(s) * np.cross(pos(s), [G, 0, 0])[i],
            0,
            length,
            epsabs=1e-13,
            epsrel=1e-12,
            limit=200,
        )[0]

    moment = [component(i) for i in range(3)]
    np.testing.assert_allclose(load.total.force[0], [-mass * G, 0, 0], atol=1e-13)
    np.testing.assert_allclose(load.total.moment[0], moment, atol=1e-12)
    np.testing.assert_array_equal(load.inertia.moment, 0.0)


@pytest.mark.parametrize("length", [0.3, 0.4, 0.5, 0.6, 0.7, 1.3])
def test_quarter_circle_moment_drop_is_18_94_percent(length):
    """Paper Fig. 12a: the gravity moment drops by 18.94 % for every L.

    The closed form is 1 - 8/pi^2 = 0.189431 (not 1 - 4/pi^2: the
    COM lever arm goes from L/2 to 4 L/pi^2)."""
    tail = Tail.uniform(length=length, mass=2.25)
    k = np.pi / (2 * length)
    traj = WaypointTrajectory.from_beta(durations=[2.5, 2.5], beta=[[0.0, k, 0.0]])
    my = base_loading(tail, traj, [0.0, 2.5]).gravity.moment[:, 1]
    np.testing.assert_allclose(my[0], -2.25 * G * length / 2, rtol=1e-15)
    assert (my[1] - my[0]) / my[0] == pytest.approx(-(1 - 8 / np.pi**2), rel=1e-13)
    assert round(100 * (1 - my[1] / my[0]), 2) == 18.94


def test_inertial_force_is_minus_mass_times_com_acceleration():
    """Newton: f_inr = -M d^2(p_com)/dt^2, p_com of a uniform arc in closed form."""
    length, mass = 0.5, 2.25
    tail = Tail.uniform(length=length, mass=mass)
    traj = WaypointTrajectory.from_beta(durations=[0.8], beta=[[0.0, 11.0]])
    t = np.linspace(0.15, 0.65, 11)  # away from theta -> 0, where the reference cancels

    def com(tt):
        theta = traj.evaluate(tt).curvature[:, 0, 0] * length
        x = length * (theta - np.sin(theta)) / theta**2
        z = length * (1 - np.cos(theta)) / theta**2
        return np.stack([x, 0 * x, z], -1)

    h = 2e-3  # 6th-order central second difference
    c = [2 / 180, -27 / 180, 270 / 180, -490 / 180, 270 / 180, -27 / 180, 2 / 180]
    acc = sum(ci * com(t + (j - 3) * h) for j, ci in enumerate(c)) / h**2
    load = base_loading(tail, traj, t)
    np.testing.assert_allclose(
        load.inertia.force, -mass * acc, atol=1e-8 * np.abs(mass * acc).max()
    )


def _general_case():
    tail = Tail(
        segments=(
            Segment(length=0.2, mass=1.0, density=(1.0, 0.3)),
            Segment(length=0.35, mass=0.8, density=(2.0, 0.1)),
            Segment(length=0.1, mass=0.3),
        ),
        radius=0.03,
        bodies=(
            Body(s=0.3, mass=0.1, inertia=(1e-4, 2e-4, 3e-4)),
            Body(s=0.65, mass=0.2, inertia=(1e-3, 1e-3, 2e-3)),
        ),
    )
    traj = WaypointTrajectory.from_beta(
        durations=[0.3, 0.4, 0.5],
        beta=[[0, 30, -20, 5], [0, -15, 25, 3], [0, 40, -40, 0]],
        gamma=[[0, 10, 5, -30], [3, -20, 15, 0], [0, -40, 60, 1]],
    )
    return tail, traj


def test_rest_to_rest_spans_have_zero_mean_inertial_load():
    """docs/conventions.md: over every rest-to-rest span the time mean of the inertial load vanishes."""
    tail, traj = _general_case()
    x, w = np.polynomial.legendre.leggauss(60)
    edges = traj.boundaries
    for t0, t1 in zip(edges[:-1], edges[1:]):
        t = 0.5 * (t0 + t1) + 0.5 * (t1 - t0) * x
        load = base_loading(tail, traj, t)
        mean_f = (w[:, None] * load.inertia.force).sum(0) / 2
        mean_m = (w[:, None] * load.inertia.moment).sum(0) / 2
        f_scale, m_scale = _peak_scale(load)
        assert np.abs(mean_f).max() < 1e-11 * np.abs(load.inertia.force).max()
        assert np.abs(mean_m).max() < 1e-11 * np.abs(load.inertia.moment).max()


def test_split_gravity_and_inertia():
    """Inertia = the loading with g = 0; gravity = the loading of the frozen shape."""
    tail, traj = _general_case()
    t = np.linspace(0, traj.duration, 23)
    load = base_loading(tail, traj, t)
    weightless = base_loading(
        Tail(segments=tail.segments, radius=tail.radius, bodies=tail.bodies, gravity=0.0), traj, t
    )
    np.testing.assert_allclose(load.inertia.force, weightless.total.force, atol=1e-12)
    np.testing.assert_allclose(load.inertia.moment, weightless.total.moment, atol=1e-12)
    frozen = WaypointTrajectory(
        durations=(1.0,), waypoints=np.repeat(traj.evaluate([0.5]).curvature[0][:, None], 2, 1)
    )
    static = base_loading(tail, frozen, [0.2])
    at = base_loading(tail, traj, [0.5])
    np.testing.assert_allclose(at.gravity.force, static.total.force, atol=1e-13)
    np.testing.assert_allclose(at.gravity.moment, static.total.moment, atol=1e-13)
    np.testing.assert_allclose(load.total.force, load.gravity.force + load.inertia.force, atol=0)


def test_internal_loads_satisfy_eq2_differentially():
    """n_s = rhoA (p_tt + g x), m_s = R rhoJ R^T w_t + w x R rhoJ R^T w - p_s x n (Eq. 2)."""
    tail, traj = _general_case()
    t = [0.21, 0.9]
    s0 = np.array([0.05, 0.25, 0.45, 0.6])  # away from joints and bodies
    h = 1e-5
    s = (s0[:, None] + h * np.array([-2, -1, 0, 1, 2])).ravel()
    il = internal_loading(tail, traj, t, s)
    kin = compute_kinematics(tail, traj, t, s0)

    def ds(a):
        a = a.reshape(len(t), len(s0), 5, 3)
        return (a[:, :, 0] - 8 * a[:, :, 1] + 8 * a[:, :, 3] - a[:, :, 4]) / (12 * h)

    rho = tail.linear_density(s0)[None, :, None]
    n_s = rho * (kin.acceleration + G * np.array([1.0, 0, 0]))
    np.testing.assert_allclose(ds(il.total.force), n_s, atol=1e-6 * np.abs(n_s).max())
    R, w, wt = kin.rotation, kin.angular_velocity, kin.angular_acceleration
    J = rho[..., None] * tail.radius**2 / 4 * np.diag([1.0, 1.0, 2.0])
    Jw = R @ J @ R.transpose(0, 1, 3, 2)
    n = il.total.force.reshape(len(t), len(s0), 5, 3)[:, :, 2]
    m_s = (
        (Jw @ wt[..., None])[..., 0]
        + np.cross(w, (Jw @ w[..., None])[..., 0])
        - np.cross(R[..., 2], n)
    )
    np.testing.assert_allclose(ds(il.total.moment), m_s, atol=1e-6 * np.abs(m_s).max())


def test_free_tip_and_body_jumps():
    tail, traj = _general_case()
    t = [0.2, 0.77]
    eps = 1e-12
    il = internal_loading(tail, traj, t, [0.3 - eps, 0.3, 0.3 + eps, 0.65 - eps])
    kin = compute_kinematics(tail, traj, t, [0.3])
    body = tail.bodies[0]
    jump = il.total.force[:, 0] - il.total.force[:, 2]
    np.testing.assert_allclose(jump, -body.mass * (kin.acceleration[:, 0] + [G, 0, 0]), atol=1e-9)
    np.testing.assert_allclose(il.total.force[:, 1], il.total.force[:, 0], atol=1e-9)
    R = kin.rotation[:, 0]
    Ib = R @ np.diag(body.inertia) @ R.transpose(0, 2, 1)
    w, wt = kin.angular_velocity[:, 0], kin.angular_acceleration[:, 0]
    h = (Ib @ wt[..., None])[..., 0] + np.cross(w, (Ib @ w[..., None])[..., 0])
    np.testing.assert_allclose(il.total.moment[:, 0] - il.total.moment[:, 2], -h, atol=1e-9)
    # just before a tip body: only the body's own load remains
    tip_kin = compute_kinematics(tail, traj, t, [0.65])
    np.testing.assert_allclose(
        il.total.force[:, 3], -0.2 * (tip_kin.acceleration[:, 0] + [G, 0, 0]), atol=1e-9
    )
    free = Tail(segments=tail.segments, radius=tail.radius)
    end = internal_loading(free, traj, t, [free.length])
    np.testing.assert_array_equal(end.total.force, 0.0)
    np.testing.assert_array_equal(end.total.moment, 0.0)


def test_base_loading_equals_internal_loading_at_zero():
    tail, traj = _general_case()
    t = np.linspace(0, 1.2, 9)
    a = base_loading(tail, traj, t)
    b = internal_loading(tail, traj, t, [0.0, 0.4])
    # the section at s = 0.4 doubles the nodes of the piece holding it: equal to round-off
    np.testing.assert_allclose(a.total.force, b.total.force[:, 0], rtol=0, atol=1e-13)
    np.testing.assert_allclose(a.total.moment, b.total.moment[:, 0], rtol=0, atol=1e-13)


def test_exponential_convergence_in_nodes():
    """Gauss-Legendre: the error falls at least geometrically with the node count."""
    tail, traj = _general_case()
    t = np.linspace(0, 1.2, 31)
    ref = base_loading(tail, traj, t, options=QuadratureOptions(nodes=24, max_piece_angle=0.5))
    fs, ms = _peak_scale(ref)
    errors = []
    for nodes in (2, 3, 4, 5):
        opt = QuadratureOptions(nodes=nodes, max_piece_angle=1.6)
        got = base_loading(tail, traj, t, options=opt)
        errors.append(
            max(
                np.abs(got.total.force - ref.total.force).max() / fs,
                np.abs(got.total.moment - ref.total.moment).max() / ms,
            )
        )
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all(ratios > 20), (errors, ratios)  # each extra node gains > 1.3 digits
    default = base_loading(tail, traj, t)
    assert np.abs(default.total.force - ref.total.force).max() / fs < 1e-13
    assert np.abs(default.total.moment - ref.total.moment).max() / ms < 1e-13


def test_chunking_does_not_change_results():
    tail, traj = _general_case()
    t = np.linspace(0, 1.2, 101)
    a = base_loading(tail, traj, t, options=QuadratureOptions(chunk=7))
    b = base_loading(tail, traj, t)
    # equal to round-off (BLAS may sum in another order for another block size)
    scale = np.abs(b.total.moment).max()
    np.testing.assert_allclose(a.total.moment, b.total.moment, rtol=0, atol=1e-14 * scale)
    np.testing.assert_allclose(a.inertia.force, b.inertia.force, rtol=0, atol=1e-14 * scale)


@settings(max_examples=25, deadline=None)
@given(st.floats(-np.pi, np.pi), st.floats(0.5, 12.0), st.floats(0.3, 3.0))
def test_bending_plane_symmetries(phi, k, duration):
    """Paper Fig. 10: f_z independent of phi; m_z(phi) = m_z(pi - phi) = -m_z(-phi)."""
    tail = Tail.uniform(length=0.5, mass=2.25)
    t = np.linspace(0, 2 * duration, 9)

    def run(angle):
        traj = WaypointTrajectory.from_curvature_plane(
            durations=[duration, duration], curvature=[[0.0, k, 0.0]], plane=angle
        )
        return base_loading(tail, traj, t).total

    a, b, c, d = run(phi), run(np.pi - phi), run(-phi), run(0.0)
    tol = 1e-12 * (1 + np.abs(a.moment).max())
    np.testing.assert_allclose(
        a.force[:, 2], d.force[:, 2], atol=1e-12 * (1 + np.abs(a.force).max())
    )
    np.testing.assert_allclose(a.moment[:, 2], b.moment[:, 2], atol=tol)
    np.testing.assert_allclose(a.moment[:, 2], -c.moment[:, 2], atol=tol)


@settings(max_examples=20, deadline=None)
@given(st.floats(-np.pi, np.pi), st.integers(0, 10_000))
def test_weightless_loading_rotates_with_the_bending_plane(psi, seed):
    """Without gravity, turning every waypoint's plane by psi turns the base wrench about z."""
    rng = np.random.default_rng(seed)
    tail = Tail(
        segments=(Segment(length=0.2, mass=1.0, density=(1.0, 0.5)), Segment(length=0.3, mass=0.7)),
        gravity=0.0,
        blend=0.02,
    )
    wp = rng.normal(0, 10, (2, 3, 2))
    wp[0] = wp[0] * [1, 1]
    # only the first segment's plane needs turning: later segments ride in its frame
    c, s_ = np.cos(psi), np.sin(psi)
    turned = wp.copy()
    turned[0] = wp[0] @ np.array([[c, s_], [-s_, c]])
    turned[1] = wp[1] @ np.array([[c, s_], [-s_, c]])
    t = np.linspace(0, 1.0, 7)
    base = base_loading(tail, WaypointTrajectory(durations=(0.4, 0.6), waypoints=wp), t).total
    rot = base_loading(tail, WaypointTrajectory(durations=(0.4, 0.6), waypoints=turned), t).total
    Rz = np.array([[c, -s_, 0], [s_, c, 0], [0, 0, 1]])
    scale = 1e-12 * (1 + np.abs(base.force).max() + np.abs(base.moment).max())
    np.testing.assert_allclose(rot.force, base.force @ Rz.T, atol=scale)
    np.testing.assert_allclose(rot.moment, base.moment @ Rz.T, atol=scale)


def test_progress_callback_counts_every_sample():
    tail, traj = _general_case()
    seen = []
    t = np.linspace(0, 1.2, 2500)
    base_loading(
        tail,
        traj,
        t,
        options=QuadratureOptions(chunk=1000),
        progress=lambda d, n: seen.append((d, n)),
    )
    assert seen == [(1000, 2500), (2000, 2500), (2500, 2500)]


def test_progress_reports_do_not_change_the_loads():
    """With progress reports the samples run chunk by chunk; without, in one call: the
    same numbers, fixed and moving base."""
    from tailload import BaseMotion

    tail, traj = _general_case()
    t = np.linspace(0, 1.2, 2500)
    spin = BaseMotion(angular_velocity=[0.3, -0.2, 1.1], gravity=[-9.0, 1.0, 2.0])
    for motion in (None, spin):
        whole = base_loading(tail, traj, t, base_motion=motion)
        parts = base_loading(
            tail,
            traj,
            t,
            options=QuadratureOptions(chunk=700),
            progress=lambda d, n: None,
            base_motion=motion,
        )
        for a, b in ((whole.gravity, parts.gravity), (whole.inertia, parts.inertia)):
            assert np.array_equal(a.force, b.force) and np.array_equal(a.moment, b.moment)


def test_unbounded_bending_is_refused():
    """A bend beyond MAX_BEND_ANGLE would need unbounded quadrature pieces: a named error."""
    from tailload import FunctionTrajectory
    from tailload.model.loading import MAX_BEND_ANGLE

    tail = Tail.uniform(length=0.5, mass=1.0)
    k = 2.5 * MAX_BEND_ANGLE  # 1.25 x the limit over 0.5 m

    def spin(t):
        c = np.stack([k * np.ones_like(t), 0 * t], -1)[:, None, :]
        return c, 0 * c, 0 * c

    traj = FunctionTrajectory(function=spin, n_segments=1, duration=1.0)
    with pytest.raises(
        ValueError, match=r"trajectory.segments\[0\]: bends segment 0 by 1.25e\+03 rad"
    ):
        base_loading(tail, traj, [0.0, 1.0])


def test_motion_too_fast_to_represent_is_named():
    """Rates of 1e200 1/(m s) square to overflow: one named error, not inf loads or warnings."""
    tail = Tail.uniform(length=0.5, mass=1.0)
    traj = WaypointTrajectory.from_beta(durations=[1e-200, 1.0], beta=[[0.0, 3.0, 0.0]])
    with pytest.raises(ValueError, match=r"trajectory: the motion is too fast .* t = 5e-201 s"):
        base_loading(tail, traj, [0.0, 0.5e-200])  # tau = 1/2: finite rate, zero acceleration


@pytest.mark.parametrize("loop", ["vector", "scalar", "moving", "moving scalar"])
@pytest.mark.parametrize("sections", [[0.0], [0.0, 0.13, 0.3, 0.41, 0.5]])
def test_compiled_loop_returns_the_first_sample_that_is_not_finite(loop, sections):
    """An inf at sample 7 and a nan at sample 11 (every other sample finite): 7, loads kept.

    For the fixed and the moving base's loops and their scalar references.
    """
    from tailload.model import loading as L
    from tailload.model.loading_kernel import kernels, reference_kernels

    moving = loop.startswith("moving")

    tail, traj = _general_case()
    t = np.linspace(0.0, traj.duration, 20)
    s = L.internal_arc_lengths(tail, sections)
    prep = L._prepare(tail, traj, t, s, L.QuadratureOptions())
    ints = prep.ints.copy()
    ints[6] = 0  # no waypoint spans packed: the loop reads the curvature state given
    state = np.array(traj.evaluate(t), dtype=float)
    runs = {}
    for label, bad_at in (("clean", ()), ("inf", (7,)), ("both", (7, 11)), ("nan", (11,))):
        st_ = state.copy()
        if 7 in bad_at:
            st_[1, 7, 0, 0] = 1e300  # a rate whose square overflows
        if 11 in bad_at:
            st_[1, 11, 0, 1] = np.nan
        out = np.empty((t.shape[0], 6, s.shape[0], 3))
        tip = np.empty((t.shape[0], 3))
        if moving:
            base = np.tile([0.1, -0.2, 0.3, 0.0, 0.5, 0.0, 1.0, 0.0, 0.0, -9.81, 0.0, 0.0], (20, 1))
            table = reference_kernels() if loop.endswith("scalar") else kernels()
            first = table["run_moving"](t, st_, ints, prep.floats, base, out, tip)
        else:
            run = (reference_kernels() if loop.endswith("scalar") else kernels())["run"]
            first = run(t, st_, ints, prep.floats, out, tip)
        runs[label] = (first, out)
    assert runs["clean"][0] == -1 and np.isfinite(runs["clean"][1]).all()
    assert runs["inf"][0] == 7 and runs["both"][0] == 7 and runs["nan"][0] == 11
    assert not np.isfinite(runs["both"][1][11]).all()  # later samples are still computed
    clean = runs["clean"][1]
    keep = np.setdiff1d(np.arange(20), [7, 11])
    np.testing.assert_array_equal(runs["both"][1][keep], clean[keep])


def test_finite_check_reads_every_value_of_the_sample_and_no_other():
    """The loops' check of one sample's loads: a nan, inf or -inf at any position of
    ``out[t]`` (sections, components and the six parts), and nothing from the samples
    beside it; a non-contiguous ``out`` is refused rather than checked through a copy
    (the compiled loops are compiled for contiguous arrays only)."""
    from tailload.model import loading_kernel as K

    # the Python functions (once compiled, the module holds numba's inline versions)
    rows_of, finite = (getattr(f, "py_func", f) for f in (K._rows, K._finite))
    out = np.zeros((3, 6, 4, 3))
    rows = rows_of(out)
    assert finite(rows, 1)
    for index in np.ndindex(6, 4, 3):
        for bad in (np.nan, np.inf, -np.inf):
            out[1][index] = bad
            assert not finite(rows, 1), (index, bad)
            assert finite(rows, 0) and finite(rows, 2)
            out[1][index] = 0.0
    out[1, 5, 3, 2] = np.finfo(float).max  # large but finite
    assert finite(rows, 1)
    with pytest.raises(ValueError, match="out: must be C-contiguous"):
        rows_of(np.zeros((3, 6, 4, 6))[..., ::2])


def test_partial_sums_are_the_weighted_sums_in_any_order():
    """The vector loops' sums over the part of a piece beyond a section (compiled allowing
    reassociation): every row's weighted sum within round-off of the sum taken in order,
    for every length from none to past the vector width, with the weights row longer than
    the piece (a section's row holds the widest piece's count) and values of mixed signs
    and magnitudes; the uncompiled functions agree too. Exactly the sum in order where
    that sum is exact (small integers)."""
    from tailload.model import loading_kernel as K

    if K.compiled():
        K.jit_helpers()  # numba's builds of the two helpers (with their own flags)
    plain = [getattr(f, "py_func", f) for f in (K._partial_sums, K._partial_sum)]
    rng = np.random.default_rng(5)
    for fn_sums, fn_one in ((K._partial_sums, K._partial_sum), plain):
        for n in range(0, 41):
            w = rng.standard_normal(n + 5) * 10.0 ** rng.uniform(-3, 3, n + 5)
            v = rng.standard_normal((9, n)) * 10.0 ** rng.uniform(-3, 3, (9, n))
            got = np.array(fn_sums(w, *v[:8]) + (fn_one(w, v[8]),))
            ordered = np.array([math.fsum(w[:n] * row) for row in v])
            scale = np.abs(w[:n] * v).sum(axis=1)
            assert np.all(np.abs(got - ordered) <= 4 * n * np.finfo(float).eps * scale), n
            wi, vi = rng.integers(-8, 9, n + 5).astype(float), rng.integers(-8, 9, (9, n))
            exact = np.array(fn_sums(wi, *vi[:8].astype(float)) + (fn_one(wi, vi[8] * 1.0),))
            np.testing.assert_array_equal(exact, (wi[:n] * vi).sum(axis=1))


@pytest.mark.parametrize("case", ["m4", "density_jump", "bodies"])
def test_runs_of_sections_match_the_scalar_loop(case):
    """Sections in runs of eight or more inside a 16-node piece take their partial sums
    together (:func:`_partial_block`, several sections per instruction, padding after the
    run); shorter runs, other node counts and sections in any order take them one by one.
    Every arrangement within round-off of the scalar reference loop, and the runs found
    are the ones expected."""
    from peers import cases
    from tailload.model import loading as L
    from tailload.model import loading_kernel as K

    tail, traj = getattr(cases, case)()
    t = np.linspace(0.0, traj.duration, 41)
    rng = np.random.default_rng(11)
    state = np.array(traj.evaluate(t), dtype=float)
    for n_s, options, fewest, most in (
        (101, QuadratureOptions(), 2, 9),  # at least a run per segment
        (23, QuadratureOptions(), 0, 9),
        (7, QuadratureOptions(), 0, 0),
        (101, QuadratureOptions(nodes=5), 0, 0),  # pieces of 10 nodes: one by one
        (64, QuadratureOptions(max_piece_angle=0.3), 0, 99),
    ):
        grid = np.linspace(0.0, tail.length, n_s)
        for s in (grid, rng.permutation(grid), np.concatenate([grid[::2], grid[1::2]])):
            s_arr = L.internal_arc_lengths(tail, s)
            prep = L._prepare(tail, traj, t, s_arr, options)
            lay = K._unpack(prep.ints, prep.floats)[0]
            groups, blocked = (np.asarray(a) for a in K._section_groups(lay[11], lay[7]))
            if s is grid:
                assert fewest <= groups.shape[0] <= most, groups
            for a, b, p in groups:  # each run: one piece of 16 nodes, eight sections or more
                assert b - a >= 8 and np.all(lay[11][a:b] == p)
                assert lay[7][p + 1] - lay[7][p] == 16
            assert blocked.sum() == sum(b - a for a, b, _ in groups)
            # the runs of loads: every section once, in order, each run one first piece and
            # one first body, and maximal (the next section differs in one of them)
            runs = np.asarray(K._output_runs(lay[10], lay[13]))
            key = np.stack([lay[10], lay[13]], axis=1)
            assert runs[0, 0] == 0 and runs[-1, 1] == s_arr.size
            assert np.array_equal(runs[1:, 0], runs[:-1, 1])
            for a, b in runs:
                assert np.all(key[a:b] == key[a])
                assert b == s_arr.size or np.any(key[b] != key[a])
            ref = np.empty((t.size, 6, s_arr.size, 3))
            K.reference_kernels()["run"](
                t, state, prep.ints, prep.floats, ref, np.empty((t.size, 3))
            )
            got = internal_loading(tail, traj, t, s, options=options)
            peak = np.abs(ref).max()
            for i, part in enumerate(
                (got.gravity.force, got.inertia.force, got.gravity.moment, got.inertia.moment)
            ):
                assert np.abs(part - ref[:, i]).max() <= 1e-14 * peak, (n_s, i)


@pytest.mark.parametrize("case", ["m4", "bodies"])
def test_tiles_of_loads_match_the_scalar_loop(case):
    """Runs of eight or more sections with one first piece and one first body have their
    loads written eight at a time (the last tile overlapping the one before it): with runs
    of 8 to 33 sections, split by bodies or not, the scalar reference loop's numbers within
    1e-14 of the peak, and the structural zeros exact."""
    from peers import cases
    from tailload.model import loading as L
    from tailload.model import loading_kernel as K

    tail, traj = getattr(cases, case)()
    t = np.linspace(0.0, traj.duration, 23)
    state = np.array(traj.evaluate(t), dtype=float)
    lengths = set()
    for n_s in (9, 17, 18, 19, 25, 33, 34, 40, 66):
        s_arr = L.internal_arc_lengths(tail, np.linspace(0.0, tail.length, n_s))
        prep = L._prepare(tail, traj, t, s_arr, QuadratureOptions())
        lay = K._unpack(prep.ints, prep.floats)[0]
        lengths |= {int(b - a) for a, b in np.asarray(K._output_runs(lay[10], lay[13]))}
        got = np.empty((t.size, 6, n_s, 3))
        K.kernels()["run"](t, state, prep.ints, prep.floats, got, np.empty((t.size, 3)))
        ref = np.empty((t.size, 6, n_s, 3))
        K.reference_kernels()["run"](t, state, prep.ints, prep.floats, ref, np.empty((t.size, 3)))
        assert np.abs(got - ref).max() <= 1e-14 * np.abs(ref).max(), n_s
        np.testing.assert_array_equal(got[:, 0, :, 1:], 0.0)  # gravity force along x
        np.testing.assert_array_equal(got[:, 2, :, 0], 0.0)  # gravity moment about x
        assert not np.any(np.signbit(got) & (got == 0.0))  # zeros, never negative zeros
    # runs of exactly one tile, and longer ones whose last tile overlaps the one before
    assert 8 in lengths and any(n > 8 and n % 8 for n in lengths), sorted(lengths)


def test_the_kernel_names_the_tiles_it_was_compiled_with():
    # numba caches a function by its own file's contents: the compiled loops of
    # loading_kernel hold copies of loading_tiles' functions and must be recompiled when
    # it changes
    import hashlib
    from pathlib import Path

    from tailload.model import loading_kernel as K

    source = (Path(K.__file__).parent / "loading_tiles.py").read_bytes()
    assert hashlib.sha256(source).hexdigest() == K.TILES_DIGEST, (
        "update loading_kernel.TILES_DIGEST to the SHA-256 of loading_tiles.py"
    )
    if K.compiled():  # the sizes the kernel pads and splits by are the tiles' own
        from tailload.model import loading_tiles as T

        assert (K._TILE, K._OUTPUT_TILE, K._BLOCK_NODES) == (T.TILE, T.OUTPUT_TILE, T._NODES)


def test_output_tiles_give_the_loop_numbers_and_write_only_their_run():
    """The vector code of the loads (eight sections per instruction) against the one-by-one
    loop compiled as the kernels are, on random sums, bodies and positions and on a run of
    zeros (whose loads would be negative zeros before their normalisation): runs of 8 to
    33 sections at any start, the same numbers bit for bit, nothing written outside the run
    or for another sample, and a run shorter than a tile refused."""
    from tailload.model import loading_kernel as K

    if not K.compiled():
        pytest.skip("the tiles are compiled code")
    from tailload.model import loading_tiles as T

    K.jit_vector_kernels()  # the one-by-one loop becomes numba's (inlined) function
    rng = np.random.default_rng(5)
    n_t, n_s = 3, 60
    part = rng.standard_normal((8, n_s + 16))
    part[:, 40:] = 0.0
    pos = rng.standard_normal((3, n_s)) * 0.3
    mass = rng.uniform(0.0, 2.0, n_s)
    mass[40:] = 0.0
    pieces = np.vstack([rng.standard_normal((4, 8)) * 10.0, np.zeros(8)])
    bodies = np.vstack([rng.standard_normal((2, 9)), np.zeros(9)])
    runs = ((0, 8, 1, 2), (3, 12, 0, 0), (5, 21, 2, 1), (27, 60, 3, 2), (1, 17, 1, 0))
    for a, b, pf, fb in runs + ((40, 57, 4, 2),):  # the last: every sum zero
        tiled = np.full((n_t, 6, n_s, 3), np.nan)
        loop = np.full((n_t, 6, n_s, 3), np.nan)
        args = (part, pos, mass, pieces, pf, bodies, fb, 9.81)
        T.output_tiles(tiled, 1, a, b, *args)
        K._section_outputs(loop, 1, a, b, *args)
        inside = np.zeros((n_t, 6, n_s, 3), bool)
        inside[1, :, a:b] = True
        assert np.all(np.isnan(tiled[~inside])) and np.all(np.isnan(loop[~inside]))
        np.testing.assert_array_equal(tiled[inside], loop[inside])
        assert not np.any(np.signbit(tiled[inside]) & (tiled[inside] == 0.0))
    with pytest.raises(ValueError, match="fewer sections than a tile"):
        T.output_tiles(np.zeros((n_t, 6, n_s, 3)), 1, 3, 10, *args)


def test_partial_block_tiles_give_the_loop_numbers_and_stop_at_their_padding():
    """The vector code of a run's sums over its partial piece (16 sections per tile)
    against the Python loop compiled with contractions, as the kernels compile it: the same
    numbers bit for bit for runs of 1 to 40 sections at any start and pieces at any node,
    written up to the next multiple of 16 sections and not beyond."""
    import importlib.util

    from tailload.model import loading_kernel as K

    if not K.compiled():
        pytest.skip("the tiles are compiled code")
    import numba

    from tailload.model import loading_tiles as T

    spec = importlib.util.spec_from_file_location("loading_kernel_plain", K.__file__)
    plain = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(plain)  # the module's Python functions, not numba's
    loop = numba.njit(fastmath={"contract"}, error_model="numpy")(plain._partial_block)
    rng = np.random.default_rng(8)
    n_s = 80
    wt = rng.standard_normal((16, n_s + 16))
    vals = rng.standard_normal((8, 48)) * 10.0 ** rng.uniform(-3, 3, (8, 48))
    for a, b, n0 in ((0, 1, 0), (3, 19, 16), (10, 50, 7), (64, 80, 32), (17, 33, 5)):
        tiled = np.full((8, n_s + 16), np.nan)
        ref = np.full((8, n_s + 16), np.nan)
        T.partial_block(wt, vals, n0, a, b, tiled)
        loop(wt, vals, n0, a, b, ref)
        end = a + 16 * -(-(b - a) // 16)
        np.testing.assert_array_equal(tiled[:, a:end], ref[:, a:end])
        assert np.all(np.isnan(tiled[:, :a])) and np.all(np.isnan(tiled[:, end:]))


@pytest.mark.parametrize("n", [2, 5, 8, 16])
def test_partial_weights_integrate_polynomials_exactly(n):
    """int_u^1 of the interpolating polynomial through n Gauss nodes: exact to degree n - 1."""
    from tailload.model.loading_kernel import partial_weights

    x, _ = np.polynomial.legendre.leggauss(n)
    u = np.array([-1.0, -0.7, -0.123, 0.0, 0.4, 0.99, 1.0])
    w = partial_weights(n, u)
    for k in range(n):
        exact = (1.0 - u ** (k + 1)) / (k + 1)
        np.testing.assert_allclose(w @ x**k, exact, rtol=0, atol=2e-15)
    # u = -1: the Gauss weights; u = 1: nothing
    np.testing.assert_allclose(w[0], np.polynomial.legendre.leggauss(n)[1], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(w[-1], 0.0)
    # the nodes' part is computed once per n and shared: read-only, and a call one limit at
    # a time gives the rows of the call with all of them, bit for bit
    from tailload.model.loading_kernel import _legendre_nodes

    assert not any(a.flags.writeable for a in _legendre_nodes(n))
    for k, uk in enumerate(u):
        np.testing.assert_array_equal(partial_weights(n, np.array([uk]))[0], w[k])


def test_sections_inside_pieces_converge_to_a_fine_quadrature():
    """Partial pieces (interpolatory weights) agree with a much finer Gauss quadrature."""
    tail, traj = _general_case()
    t = np.linspace(0, 1.2, 13)
    s = np.linspace(0.003, 0.497, 29)  # none on a piece edge
    fine = QuadratureOptions(nodes=20, max_piece_angle=0.3)
    ref = internal_loading(tail, traj, t, s, options=fine)
    got = internal_loading(tail, traj, t, s)
    fs, ms = _peak_scale(ref)
    assert np.abs(got.total.force - ref.total.force).max() < 1e-14 * fs
    assert np.abs(got.total.moment - ref.total.moment).max() < 1e-14 * ms


def test_uncompiled_loop_gives_the_same_loads(plain_and_compiled):
    """TAILLOAD_NO_NUMBA=1 runs the loop as plain Python: the same numbers."""
    code = (
        "import json, numpy as np\n"
        "from tailload import Body, Segment, Tail, WaypointTrajectory, internal_loading\n"
        "tail = Tail(segments=(Segment(length=0.3, mass=1.2), "
        "Segment(length=0.2, mass=0.5, density=(1.0, 0.3))), "
        "bodies=(Body(s=0.1, mass=0.05, inertia=(1e-4, 2e-4, 3e-4)),))\n"
        "traj = WaypointTrajectory.from_beta(durations=[0.5], beta=[[0, 9], [0, -7]], "
        "gamma=[[0, 2], [0, 4]])\n"
        "il = internal_loading(tail, traj, [0.1, 0.27, 0.4], [0.0, 0.1, 0.2, 0.33])\n"
        "run = internal_loading(tail, traj, [0.1, 0.4], np.linspace(0.0, 0.5, 40))\n"
        "print(json.dumps([il.total.force.tolist(), il.total.moment.tolist(),\n"
        "                  run.total.force.tolist(), run.total.moment.tolist()]))\n"
    )
    plain, compiled = plain_and_compiled(code)
    for a, b in zip(plain, compiled):  # the few sections, then the runs of forty
        a, b = np.array(a), np.array(b)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-15 * np.abs(b).max())


@pytest.mark.parametrize("n", [1, 5, 32, 33, 2000])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf, "both"])
def test_non_finite_times_are_refused_at_every_size(n, bad):
    """A NaN or infinite time is refused whether the times are few (summed as Python
    floats) or many (a numpy sum), also when an inf and a -inf cancel to NaN."""
    tail, trajectory = Tail.uniform(length=0.5, mass=2.25), _static([[3.0, 1.0]])
    t = np.linspace(0.0, 1.0, n)
    if bad == "both":
        if n == 1:
            pytest.skip("needs two times")
        t[0], t[-1] = np.inf, -np.inf
    else:
        t[n // 2] = bad
    with pytest.raises(ValueError, match=r"^t: must be finite"):
        base_loading(tail, trajectory, t)


def test_times_whose_sum_overflows_are_accepted():
    """Finite times whose sum overflows pass the finiteness test (the full check runs)."""
    tail, trajectory = Tail.uniform(length=0.5, mass=2.25), _static([[3.0, 1.0]])
    for t in ([1e308, 1e308, 0.5], np.full(40, 1e308)):
        load = base_loading(tail, trajectory, t)
        held = base_loading(tail, trajectory, [0.5])  # a static shape: the same loads
        assert np.array_equal(load.total.force, np.repeat(held.total.force, len(t), axis=0))


def test_base_loading_objects_are_the_dataclasses_they_name():
    """The result is made field by field (for the fixed cost per call): the same objects as
    the constructors make, frozen, comparable, copyable and picklable."""
    import copy
    import dataclasses
    import pickle

    from tailload.model.loading import BaseLoading, Wrench

    tail = Tail.uniform(length=0.5, mass=2.25)
    trajectory = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 2.0]])
    load = base_loading(tail, trajectory, [0.2, 0.7])
    made = BaseLoading(
        time=load.time,
        total=Wrench(load.total.force, load.total.moment),
        gravity=Wrench(load.gravity.force, load.gravity.moment),
        inertia=Wrench(load.inertia.force, load.inertia.moment),
    )
    assert type(load) is BaseLoading and repr(load) == repr(made)
    for part in ("total", "gravity", "inertia"):
        w = getattr(load, part)
        assert type(w) is Wrench and w.force.shape == (2, 3) and w.moment.shape == (2, 3)
        with pytest.raises(dataclasses.FrozenInstanceError):
            w.force = w.moment
    with pytest.raises(dataclasses.FrozenInstanceError):
        load.time = load.time
    assert repr(dataclasses.replace(load, time=load.time)) == repr(load)
    for other in (pickle.loads(pickle.dumps(load)), copy.deepcopy(load)):
        assert repr(other) == repr(load)
    total = load.gravity + load.inertia
    assert np.allclose(total.force, load.total.force, rtol=0, atol=1e-12)
