"""Loads in a moving base frame (docs/conventions.md, "Moving base").

Checked against: the paper's per-sample initial-value method started from the base
frame's absolute rates (tests/peers/ivp.py: no transport, centripetal or Coriolis term
is written there, they come out of the integration), within 1e-9 of the peak loads;
closed forms (a straight tail spinning about a tilted axis, the equivalence of a
base-point acceleration and gravity, the Coriolis load on a tail bending in a
rotating base); the affine identity W(a0, dOmega) = W(0, 0) - M6 [a0; dOmega] with the
mass properties of ``tail_mass_properties``, whose relative momenta differentiate to the
fixed base's inertial loads. Without a base motion the results are today's (the
regression snapshot, tests/test_regression_snapshot.py, is unchanged).
"""

import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/peers

from peers.cases import CASES, L, M  # noqa: E402
from peers.cases import bodies as _bodies  # noqa: E402
from peers.ivp import base_loading_ivp, base_rows, internal_loading_ivp  # noqa: E402
from peers.pinocchio_chain import build_chain, chain_base_loading  # noqa: E402
from tailload import (  # noqa: E402
    BaseMotion,
    Body,
    FunctionTrajectory,
    Segment,
    Tail,
    WaypointTrajectory,
    base_loading,
    compute_kinematics,
    internal_loading,
    tail_mass_properties,
)
from tailload.model.loading_reference import (  # noqa: E402
    base_loading_reference,
    internal_loading_reference,
)

G = 9.81
TOL = 1e-9  # relative to the peak force and moment magnitudes


def _times(traj, fractions=(0.23, 0.5, 0.77)):
    edges = np.concatenate([[0.0], np.cumsum(traj.durations)])
    inner = [a + (b - a) * np.asarray(fractions) for a, b in zip(edges[:-1], edges[1:])]
    return np.unique(np.concatenate([edges, *inner]))


def _spin_vec(t):
    return np.stack([0.4 + 0.3 * np.sin(2.0 * t), -0.8 * np.cos(t), 1.5 - 0.5 * t], axis=1)


def _spin_rate(t):
    return np.stack([0.6 * np.cos(2.0 * t), 0.8 * np.sin(t), -0.5 + 0.0 * t], axis=1)


def _tilted(angle=0.3, roll=0.2):
    """Gravity of magnitude g tilted away from -x by ``angle`` (and rolled about x)."""
    return G * np.array(
        [-np.cos(angle), np.sin(angle) * np.cos(roll), np.sin(angle) * np.sin(roll)]
    )


#: base motions: constant, time-varying (functions of t), per-sample arrays, tilted gravity
MOTIONS = {
    "constant": lambda t: BaseMotion(
        angular_velocity=[0.7, -1.2, 2.0],
        angular_acceleration=[1.5, 0.4, -2.5],
        linear_acceleration=[3.0, -1.0, 2.0],
    ),
    "time_varying": lambda t: BaseMotion(
        angular_velocity=_spin_vec,
        angular_acceleration=_spin_rate,
        linear_acceleration=lambda t: np.stack([np.sin(t), 2.0 * np.cos(3 * t), 0.5 * t], 1),
        gravity=_tilted(),
    ),
    "per_sample": lambda t: BaseMotion(
        angular_velocity=_spin_vec(t),
        angular_acceleration=_spin_rate(t),
        linear_acceleration=np.outer(np.cos(t), [0.0, 4.0, -2.0]),
        gravity=np.outer(np.ones_like(t), _tilted(1.1, -0.7)),
    ),
    "fast_spin": lambda t: BaseMotion(angular_velocity=[0.0, 0.0, 12.0], gravity=[0.0, 0.0, 0.0]),
}


def _peaks(force, moment):
    return np.linalg.norm(force, axis=-1).max(), np.linalg.norm(moment, axis=-1).max()


def _dev(ours, f_ref, m_ref, peak_f, peak_m):
    return max(
        np.abs(ours.force - f_ref).max() / peak_f, np.abs(ours.moment - m_ref).max() / peak_m
    )


@pytest.mark.parametrize("motion", list(MOTIONS))
@pytest.mark.parametrize("name", ["planes", "bodies", "density_jump", "three_linear", "thick_core"])
def test_base_loading_matches_ivp(name, motion):
    tail, traj = CASES[name]()
    t = _times(traj)
    bm = MOTIONS[motion](t)
    ours = base_loading(tail, traj, t, base_motion=bm)
    ref = base_loading_ivp(tail, traj, t, base_motion=bm)
    peak_f, peak_m = _peaks(ref.force[:, 0], ref.moment[:, 0])
    dev = {
        "total": _dev(ours.total, ref.force[:, 0], ref.moment[:, 0], peak_f, peak_m),
        "gravity": _dev(
            ours.gravity, ref.force_gravity[:, 0], ref.moment_gravity[:, 0], peak_f, peak_m
        ),
        "inertia": _dev(
            ours.inertia, ref.force_inertia[:, 0], ref.moment_inertia[:, 0], peak_f, peak_m
        ),
    }
    print(f"{name}/{motion}: max deviation / peak = {dev}")
    for part, value in dev.items():
        assert value < TOL, f"{name}/{motion} {part}: {value:.3e}"
    # the base motion does change the loads (far beyond the tolerance)
    fixed = base_loading(tail, traj, t)
    assert _dev(fixed.total, ref.force[:, 0], ref.moment[:, 0], peak_f, peak_m) > 1e-3


@pytest.mark.parametrize("name", ["bodies", "three_linear"])
def test_internal_loading_matches_ivp(name):
    """n(s), m(s) in a time-varying base, at joints, blend edges and around every body."""
    tail, traj = CASES[name]()
    joints = np.cumsum([seg.length for seg in tail.segments])
    s = [0.0, 0.05, 0.49 * tail.length, *joints[:-1], *(joints[:-1] - tail.blend), tail.length]
    for body in tail.bodies:
        s += [body.s, max(body.s - 1e-3, 0.0), min(body.s + 1e-3, tail.length)]
    s = np.unique(np.clip(s, 0.0, tail.length))
    t = _times(traj, (0.3, 0.7))
    bm = MOTIONS["time_varying"](t)
    ours = internal_loading(tail, traj, t, s, base_motion=bm)
    ref = internal_loading_ivp(tail, traj, t, s, base_motion=bm)
    peak_f, peak_m = _peaks(ref.force[:, 0], ref.moment[:, 0])
    dev = max(
        _dev(ours.gravity, ref.force_gravity, ref.moment_gravity, peak_f, peak_m),
        _dev(ours.inertia, ref.force_inertia, ref.moment_inertia, peak_f, peak_m),
    )
    print(f"{name}: internal max deviation / peak base = {dev:.3e}")
    assert dev < TOL


@pytest.mark.parametrize("name", ["bodies", "planes", "three_linear"])
def test_numpy_reference_agrees(name):
    """The plain-numpy implementation, moving base too, agrees with the compiled loop."""
    tail, traj = CASES[name]()
    t = _times(traj)
    bm = MOTIONS["time_varying"](t)
    s = np.linspace(0.0, tail.length, 7)
    ours = internal_loading(tail, traj, t, s, base_motion=bm)
    ref = internal_loading_reference(tail, traj, t, s, base_motion=bm)
    peak_f, peak_m = _peaks(ref.total.force[:, 0], ref.total.moment[:, 0])
    for part in ("gravity", "inertia"):
        r = getattr(ref, part)
        assert _dev(getattr(ours, part), r.force, r.moment, peak_f, peak_m) < 1e-13
    base = base_loading_reference(tail, traj, t, base_motion=bm)
    np.testing.assert_allclose(
        base.total.moment, ref.total.moment[:, 0], rtol=0, atol=1e-15 * peak_m
    )


# -- no base motion -----------------------------------------------------------------------


@pytest.mark.parametrize("name", list(CASES))
def test_rest_base_motion_equals_fixed_base(name):
    """A BaseMotion with every field None (gravity (-g, 0, 0)) gives the fixed base's loads."""
    tail, traj = CASES[name]()
    t = _times(traj)
    fixed = base_loading(tail, traj, t)
    for bm in (BaseMotion(), BaseMotion(gravity=[-tail.gravity, 0.0, 0.0])):
        rest = base_loading(tail, traj, t, base_motion=bm)
        peak_f, peak_m = _peaks(fixed.total.force, fixed.total.moment)
        for part in ("total", "gravity", "inertia"):
            w = getattr(fixed, part)
            assert _dev(getattr(rest, part), w.force, w.moment, peak_f, peak_m) < 1e-14


def test_kinematics_without_base_motion_unchanged():
    tail, traj = CASES["planes"]()
    t, s = _times(traj), np.linspace(0, L, 9)
    a = compute_kinematics(tail, traj, t, s)
    b = compute_kinematics(tail, traj, t, s, base_motion=BaseMotion())
    for name in ("position", "velocity", "acceleration", "angular_velocity", "rotation"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


# -- closed forms -------------------------------------------------------------------------


def _straight(tail):
    return WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 0.0]] * len(tail.segments))


@pytest.mark.parametrize("radius", [0.0, 0.03])
def test_straight_tail_spinning_centripetal(radius):
    """Straight rigid tail along z, Omega = (Wx, 0, Wz) constant, no gravity.

    Each element at p = s e3 accelerates by Omega x (Omega x p) = s (Wx Wz, 0, -Wx^2):
    f = -M L/2 (Wx Wz, 0, -Wx^2), and m = -Omega x (J Omega) with
    J = diag(M L^2/3 + M r^2/4, same, M r^2/2) about the base: m_y = -Wx Wz (M L^2/3 - M r^2/4).
    """
    tail = Tail.uniform(length=L, mass=M, segments=2, radius=radius)
    wx, wz = 3.0, -2.0
    bm = BaseMotion(angular_velocity=[wx, 0.0, wz], gravity=[0.0, 0.0, 0.0])
    load = base_loading(tail, _straight(tail), [0.0, 0.4], base_motion=bm)
    f = -M * L / 2 * np.array([wx * wz, 0.0, -wx * wx])
    m = np.array([0.0, -wx * wz * (M * L**2 / 3 - M * radius**2 / 4), 0.0])
    for k in range(2):
        np.testing.assert_allclose(load.total.force[k], f, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(load.total.moment[k], m, rtol=1e-13, atol=1e-13)
    np.testing.assert_array_equal(load.gravity.force, 0.0)


@pytest.mark.parametrize("name", ["bodies", "planes", "three_linear"])
def test_base_acceleration_equals_gravity(name):
    """Equivalence principle: the loads of an acceleration a0 are those of gravity -a0."""
    tail, traj = CASES[name]()
    t = _times(traj)
    a0 = np.array([4.0, -7.0, 2.5])
    zero_g = [0.0, 0.0, 0.0]
    spin = _spin_vec(t)
    accel = base_loading(
        tail,
        traj,
        t,
        base_motion=BaseMotion(angular_velocity=spin, linear_acceleration=a0, gravity=zero_g),
    )
    plain = base_loading(
        tail, traj, t, base_motion=BaseMotion(angular_velocity=spin, gravity=zero_g)
    )
    heavy = base_loading(tail, traj, t, base_motion=BaseMotion(angular_velocity=spin, gravity=-a0))
    np.testing.assert_array_equal(accel.gravity.force, 0.0)
    peak_f, peak_m = _peaks(heavy.total.force, heavy.total.moment)
    extra_f = accel.inertia.force - plain.inertia.force
    extra_m = accel.inertia.moment - plain.inertia.moment
    assert np.abs(extra_f - heavy.gravity.force).max() < 1e-14 * peak_f
    assert np.abs(extra_m - heavy.gravity.moment).max() < 1e-14 * peak_m
    assert np.abs(accel.total.force - heavy.total.force).max() < 1e-14 * peak_f
    assert np.abs(accel.total.moment - heavy.total.moment).max() < 1e-14 * peak_m


@pytest.mark.parametrize("radius", [0.0, 0.02])
def test_coriolis_on_a_bending_tail(radius):
    """A tail bending in x-z, straight at mid-stroke, base spinning about the tail's axis.

    At the instant beta = 0 with rate b: w(s) = s b e2, v(s) = b s^2/2 e1, p = s e3. With
    Omega = W e3, the centripetal term vanishes (Omega parallel to p), the Coriolis
    acceleration is 2 Omega x v = W b s^2 e2 and the rotary extra terms cancel, so the
    loads change by f = -M W b L^2/3 e2 and m = +M W b L^3/4 e1 from the fixed base's.
    """
    tail = Tail.uniform(length=L, mass=M, segments=1, radius=radius)
    k = 6.0
    traj = WaypointTrajectory.from_beta(durations=[0.8], beta=[[-k, k]])
    t = np.array([0.4])
    state = traj.evaluate(t)
    assert state.curvature[0, 0, 0] == pytest.approx(0.0, abs=1e-14)
    b = state.rate[0, 0, 0]
    w = 5.0
    bm = BaseMotion(angular_velocity=[0.0, 0.0, w], gravity=[-G, 0.0, 0.0])
    moving = base_loading(tail, traj, t, base_motion=bm)
    fixed = base_loading(tail, traj, t)
    df = moving.inertia.force[0] - fixed.inertia.force[0]
    dm = moving.inertia.moment[0] - fixed.inertia.moment[0]
    f_exp = np.array([0.0, -M * w * b * L**2 / 3, 0.0])
    m_exp = np.array([M * w * b * L**3 / 4, 0.0, 0.0])
    np.testing.assert_allclose(df, f_exp, rtol=0, atol=1e-13 * abs(f_exp[1]))
    np.testing.assert_allclose(dm, m_exp, rtol=0, atol=1e-13 * abs(m_exp[0]))
    np.testing.assert_allclose(moving.gravity.force, fixed.gravity.force, rtol=1e-15)


# -- mass properties ----------------------------------------------------------------------


@pytest.mark.parametrize("name", ["bodies", "planes", "thick_core", "density_jump"])
def test_spatial_inertia_identity(name):
    """W(a0, dOmega) = W(0, 0) - M6 [a0; dOmega], per sample, Omega and gravity arbitrary."""
    tail, traj = CASES[name]()
    t = _times(traj)
    rng = np.random.default_rng(7)
    a0 = rng.normal(size=(t.size, 3)) * 5.0
    d_omega = rng.normal(size=(t.size, 3)) * 3.0
    common = dict(angular_velocity=_spin_vec(t), gravity=_tilted())
    w0 = base_loading(tail, traj, t, base_motion=BaseMotion(**common))
    w1 = base_loading(
        tail,
        traj,
        t,
        base_motion=BaseMotion(angular_acceleration=d_omega, linear_acceleration=a0, **common),
    )
    m6 = tail_mass_properties(tail, traj, t).spatial_inertia()
    stack0 = np.concatenate([w0.total.force, w0.total.moment], axis=1)
    stack1 = np.concatenate([w1.total.force, w1.total.moment], axis=1)
    pred = stack0 - np.einsum("tij,tj->ti", m6, np.concatenate([a0, d_omega], axis=1))
    peak = np.abs(stack1).max()
    assert np.abs(pred - stack1).max() < 1e-13 * peak
    np.testing.assert_allclose(w1.gravity.force, w0.gravity.force, rtol=0, atol=1e-14 * peak)


def test_mass_properties_closed_forms():
    """Straight uniform tail with a tip body: m, c = M L/2 + m_b L, J about the base."""
    r, mb = 0.02, 0.3
    jb = (1e-3, 2e-3, 3e-3)
    tail = Tail(
        segments=(Segment(length=L, mass=M),), radius=r, bodies=(Body(s=L, mass=mb, inertia=jb),)
    )
    props = tail_mass_properties(tail, _straight(tail), [0.0, 0.5])
    assert props.mass == pytest.approx(M + mb, rel=1e-14)
    np.testing.assert_allclose(props.first_moment[0], [0, 0, M * L / 2 + mb * L], rtol=1e-14)
    lateral = M * L**2 / 3 + M * r**2 / 4 + mb * L**2
    expect = np.diag([lateral + jb[0], lateral + jb[1], M * r**2 / 2 + jb[2]])
    np.testing.assert_allclose(props.inertia[1], expect, rtol=1e-14, atol=1e-16)
    np.testing.assert_array_equal(props.linear_momentum, 0.0)
    np.testing.assert_array_equal(props.angular_momentum, 0.0)


@pytest.mark.parametrize("name", ["bodies", "planes", "thick_core"])
def test_momenta_differentiate_to_inertial_loads(name):
    """Fixed base: f_inertia = -dP/dt, m_inertia = -dH/dt (about the fixed base point).

    Fourth-order central differences (step 1e-3 s, error ~ h^4) at points inside spans
    (not at waypoints, where the quintics' third derivatives jump).
    """
    tail, traj = CASES[name]()
    edges = np.concatenate([[0.0], np.cumsum(traj.durations)])
    t = np.concatenate([a + (b - a) * np.array([0.31, 0.62]) for a, b in zip(edges, edges[1:])])
    h = 1e-3
    offsets = np.array([-2.0, -1.0, 1.0, 2.0]) * h
    weights = np.array([1.0, -8.0, 8.0, -1.0]) / (12.0 * h)
    props = [tail_mass_properties(tail, traj, t + dt) for dt in offsets]
    dp = sum(w * p.linear_momentum for w, p in zip(weights, props))
    dh = sum(w * p.angular_momentum for w, p in zip(weights, props))
    load = base_loading(tail, traj, t)
    peak_f, peak_m = _peaks(load.inertia.force, load.inertia.moment)
    err_f = np.abs(dp + load.inertia.force).max() / peak_f
    err_m = np.abs(dh + load.inertia.moment).max() / peak_m
    print(f"{name}: finite-difference deviation force {err_f:.2e}, moment {err_m:.2e}")
    assert err_f < 1e-8 and err_m < 1e-8


def test_absolute_kinematics_by_finite_differences():
    """Kinematics in a rotating base: the absolute velocity and acceleration of a material
    point, differentiated numerically in the inertial frame (base attitude integrated
    exactly for a constant Omega), match compute_kinematics."""
    tail, traj = CASES["planes"]()
    omega = np.array([0.3, -0.9, 1.4])
    a0 = np.array([1.0, 2.0, -0.5])
    bm = BaseMotion(angular_velocity=omega, linear_acceleration=a0)
    s = np.array([0.13, 0.37, 0.5])
    t0, h = 1.7, 1e-3

    def attitude(dt):  # Q(t0 + dt) = exp(hat(omega) dt), Q(t0) = I
        theta = np.linalg.norm(omega) * dt
        k = omega / np.linalg.norm(omega)
        hat = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        return np.eye(3) + np.sin(theta) * hat + (1 - np.cos(theta)) * hat @ hat

    offsets = np.array([-2.0, -1.0, 0.0, 1.0, 2.0]) * h
    rel = compute_kinematics(tail, traj, t0 + offsets, s)
    # inertial position: base point at a0 dt^2/2 (at rest at t0), plus Q p
    world = np.stack(
        [0.5 * a0 * dt**2 + rel.position[k] @ attitude(dt).T for k, dt in enumerate(offsets)]
    )
    vel = (world[0] - 8 * world[1] + 8 * world[3] - world[4]) / (12 * h)
    acc = (-world[0] + 16 * world[1] - 30 * world[2] + 16 * world[3] - world[4]) / (12 * h * h)
    kin = compute_kinematics(tail, traj, [t0], s, base_motion=bm)
    np.testing.assert_allclose(kin.velocity[0], vel, atol=1e-8)
    np.testing.assert_allclose(kin.acceleration[0], acc, atol=1e-5)


# -- input --------------------------------------------------------------------------------


def test_function_trajectory_in_a_moving_base():
    """A trajectory given as functions of time (evaluated chunk by chunk) in a moving base."""
    tail, wp = CASES["planes"]()
    traj = FunctionTrajectory(n_segments=2, duration=wp.duration, function=wp.evaluate)
    t = _times(wp)
    bm = MOTIONS["time_varying"](t)
    a = base_loading(tail, traj, t, base_motion=bm)
    b = base_loading(tail, wp, t, base_motion=bm)
    np.testing.assert_allclose(
        a.total.moment, b.total.moment, rtol=0, atol=1e-14 * np.abs(b.total.moment).max()
    )


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"angular_velocity": [1.0, 2.0]}, r"base_motion.angular_velocity: must have shape"),
        ({"gravity": [[1.0, 2.0, np.nan]]}, r"base_motion.gravity: must be finite"),
        ({"linear_acceleration": "up"}, r"base_motion.linear_acceleration: must be"),
        ({"angular_acceleration": np.zeros((2, 3))}, r"has 2 samples, the times 3"),
        ({"angular_velocity": lambda t: np.zeros(3)}, r"must return shape \(3, 3\)"),
        ({"gravity": lambda t: np.full((t.size, 3), np.inf)}, r"returned NaN or infinity"),
    ],
)
def test_bad_base_motion(kwargs, message):
    tail, traj = CASES["M4"]()
    with pytest.raises(ValueError, match=message):
        base_loading(tail, traj, [0.0, 1.0, 2.0], base_motion=BaseMotion(**kwargs))


def test_base_motion_must_be_a_base_motion():
    tail, traj = CASES["M4"]()
    with pytest.raises(ValueError, match="base_motion: must be a BaseMotion or None"):
        base_loading(tail, traj, [0.0], base_motion={"angular_velocity": [0, 0, 1]})  # type: ignore[arg-type]


# -- a rigid-link chain in Pinocchio on a free-flyer root following the base motion -------

ORDER = (1.8, 2.2)  # midpoint-type discretisation: O(h^2)


def _chain_run(tail, traj, t, bm, ns, planar):
    """Chain wrenches (n_t, 12) for every N, tailload's, and per-column peak scales."""
    exact = base_loading(tail, traj, t, base_motion=bm)
    rows = base_rows(bm, t, float(tail.gravity))
    state = traj.evaluate(t)
    chains = {}
    for n in ns:
        chain = build_chain(tail, n, planar=planar, free_root=True)
        parts = chain_base_loading(chain, *state, base=rows, base_velocity=(0.4, -1.5, 2.0))
        chains[n] = np.concatenate(parts, axis=1)
    ref = np.concatenate(
        [exact.gravity.force, exact.gravity.moment, exact.inertia.force, exact.inertia.moment],
        axis=1,
    )
    peak_f, peak_m = _peaks(exact.total.force, exact.total.moment)
    return chains, ref, np.repeat([peak_f, peak_m, peak_f, peak_m], 3)


CHAIN_PARTS = {
    "gravity force": slice(0, 3),
    "gravity moment": slice(3, 6),
    "inertia force": slice(6, 9),
    "inertia moment": slice(9, 12),
}


def _chain_error(value, ref, scale, part):
    return float(np.max(np.abs(value - ref)[:, part] / scale[part]))


def _slope(ns, errors):
    return -np.polyfit(np.log(ns), np.log(errors), 1)[0]


def _check_order(chains, ref, scale, ns, label):
    for part, cols in CHAIN_PARTS.items():
        errors = [_chain_error(chains[n], ref, scale, cols) for n in ns]
        if max(errors) < 1e-13:  # exact at every N (the gravity force: exact link masses)
            continue
        order = _slope(ns, errors)
        print(f"{label} {part}: errors {errors}, order {order:.3f}")
        assert ORDER[0] <= order <= ORDER[1], f"{label} {part}: order {order:.3f}"


@pytest.mark.parametrize("motion", ["constant", "time_varying", "per_sample"])
@pytest.mark.parametrize("name", ["M4", "density_jump"])
def test_planar_chain_on_a_moving_root_converges(name, motion):
    """RY chain (gamma = 0) on a free-flyer root, N = 8 ... 64: order 2, extrapolated within 1e-9.

    The base motion itself is 3-D (the chain's joints are relative to the root). The
    extrapolation eliminates h^2 and h^4 (the planar chain's error is even in h).
    """
    tail, traj = CASES[name]()
    t = _times(traj, (0.2, 0.5, 0.8))
    ns = [8, 16, 32, 64]
    chains, ref, scale = _chain_run(tail, traj, t, MOTIONS[motion](t), ns, planar=True)
    _check_order(chains, ref, scale, ns, f"{name}/{motion}")
    use = ns[1:]
    design = np.array([[1.0, n**-2.0, n**-4.0] for n in use])
    weights = np.linalg.solve(design.T, [1.0, 0.0, 0.0])
    rich = sum(w * chains[n] for w, n in zip(weights, use))
    err = _chain_error(rich, ref, scale, slice(None))
    print(f"{name}/{motion}: extrapolated (h^2, h^4; N = {use}) deviation {err:.2e}")
    assert err < 1e-9


@pytest.mark.parametrize("name", ["planes", "bodies_on_grid"])
def test_3d_chain_on_a_moving_root_converges(name):
    """RX-RY-RX chain on a free-flyer root, time-varying base motion, N = 8 ... 32.

    Order 2; single joints where the curvature jumps (segment joints, bodies) add
    O(h^3), as on a fixed base, and the symmetric joints leave higher odd and even
    powers, so the extrapolation over N = 8, 12, 16, 24, 32 eliminates h^2 ... h^5 (the
    3-D chain stops at N = 32: Pinocchio's Data holds nv^3 tensors).
    """
    if name == "bodies_on_grid":  # bodies at link boundaries for even N
        bodies = (
            Body(s=0.0, mass=0.05, inertia=(1e-5, 1e-5, 2e-5)),
            Body(s=0.125, mass=0.08, inertia=(2e-4, 3e-4, 4e-4)),
            Body(s=0.25, mass=0.1, inertia=(1e-4, 1e-4, 2e-4)),
            Body(s=0.5, mass=0.2, inertia=(5e-4, 6e-4, 9e-4)),
        )
        tail = Tail(
            segments=(Segment(length=0.25, mass=1.125), Segment(length=0.25, mass=1.125)),
            bodies=bodies,
        )
        traj = _bodies()[1]
    else:
        tail, traj = CASES[name]()
    t = _times(traj, (0.2, 0.5, 0.8))
    ns = [8, 12, 16, 24, 32]
    chains, ref, scale = _chain_run(tail, traj, t, MOTIONS["time_varying"](t), ns, planar=False)
    _check_order(chains, ref, scale, ns, name)
    design = np.array([[1.0, n**-2.0, n**-3.0, n**-4.0, n**-5.0] for n in ns])
    weights = np.linalg.solve(design.T, [1.0, 0.0, 0.0, 0.0, 0.0])
    rich = sum(w * chains[n] for w, n in zip(weights, ns))
    err = _chain_error(rich, ref, scale, slice(None))
    print(f"{name}: extrapolated (h^2 ... h^5; N = {ns}) deviation {err:.2e}")
    assert err < 1e-9


def test_chain_base_point_velocity_does_not_matter():
    """The free-flyer root's linear velocity (any) leaves the chain's loads unchanged."""
    tail, traj = CASES["planes"]()
    t = _times(traj)
    rows = base_rows(MOTIONS["time_varying"](t), t, G)
    chain = build_chain(tail, 4, free_root=True)
    a = np.concatenate(chain_base_loading(chain, *traj.evaluate(t), base=rows), axis=1)
    b = np.concatenate(
        chain_base_loading(chain, *traj.evaluate(t), base=rows, base_velocity=(5.0, -3.0, 7.0)),
        axis=1,
    )
    np.testing.assert_allclose(a, b, rtol=0, atol=1e-12 * np.abs(a).max())


# -- properties ---------------------------------------------------------------------------

_vec = st.lists(st.floats(-20.0, 20.0), min_size=3, max_size=3).map(np.array)


@settings(max_examples=30, deadline=None)
@given(omega=_vec, d_omega=_vec, a0=_vec, g_b=_vec, t=st.floats(0.0, 1.4))
def test_split_and_affinity_properties(omega, d_omega, a0, g_b, t):
    """For any constant base motion: the gravitational part depends on g_B alone (as the
    fixed base's does on g), total = gravity + inertia, and the a0, dOmega dependence is
    exactly -M6 [a0; dOmega]; the centripetal and Coriolis terms enter only the inertia."""
    tail, traj = CASES["bodies"]()
    tt = [t]
    full = base_loading(
        tail,
        traj,
        tt,
        base_motion=BaseMotion(
            angular_velocity=omega,
            angular_acceleration=d_omega,
            linear_acceleration=a0,
            gravity=g_b,
        ),
    )
    only_g = base_loading(tail, traj, tt, base_motion=BaseMotion(gravity=g_b))
    spin = base_loading(tail, traj, tt, base_motion=BaseMotion(angular_velocity=omega, gravity=g_b))
    scale = 1.0 + max(np.abs(full.total.force).max(), np.abs(full.total.moment).max())
    np.testing.assert_allclose(full.gravity.force, only_g.gravity.force, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(
        full.gravity.moment, only_g.gravity.moment, rtol=0, atol=1e-13 * scale
    )
    np.testing.assert_allclose(
        full.total.moment, full.gravity.moment + full.inertia.moment, rtol=0, atol=1e-13 * scale
    )
    m6 = tail_mass_properties(tail, traj, tt).spatial_inertia()[0]
    delta = -m6 @ np.concatenate([a0, d_omega])
    np.testing.assert_allclose(
        full.total.force[0] - spin.total.force[0], delta[:3], rtol=0, atol=1e-12 * scale
    )
    np.testing.assert_allclose(
        full.total.moment[0] - spin.total.moment[0], delta[3:], rtol=0, atol=1e-12 * scale
    )


def test_uncompiled_moving_loop_gives_the_same_loads(plain_and_compiled):
    """TAILLOAD_NO_NUMBA=1 runs the moving-base loop as plain Python: the same numbers."""

    code = (
        "import json, numpy as np\n"
        "from tailload import BaseMotion, Body, Segment, Tail, WaypointTrajectory, "
        "internal_loading\n"
        "tail = Tail(segments=(Segment(length=0.3, mass=1.2), "
        "Segment(length=0.2, mass=0.5, density=(1.0, 0.3))), "
        "bodies=(Body(s=0.1, mass=0.05, inertia=(1e-4, 2e-4, 3e-4)),))\n"
        "traj = WaypointTrajectory.from_beta(durations=[0.5], beta=[[0, 9], [0, -7]], "
        "gamma=[[0, 2], [0, 4]])\n"
        "bm = BaseMotion(angular_velocity=[1.0, -2.0, 0.5], angular_acceleration=[3.0, 0.0, -1.0],"
        " linear_acceleration=[0.5, 2.0, -4.0], gravity=[-7.0, 5.0, 3.0])\n"
        "il = internal_loading(tail, traj, [0.1, 0.27, 0.4], [0.0, 0.1, 0.2, 0.33], "
        "base_motion=bm)\n"
        "print(json.dumps([il.gravity.force.tolist(), il.gravity.moment.tolist(), "
        "il.inertia.force.tolist(), il.inertia.moment.tolist()]))\n"
    )
    plain, compiled = (np.array(x) for x in plain_and_compiled(code))
    scale = np.abs(compiled).max()
    np.testing.assert_allclose(plain, compiled, rtol=0, atol=1e-15 * scale)


@pytest.mark.parametrize("name", ["bodies", "thick_core"])
def test_moving_base_inertia_is_the_rate_of_absolute_momenta(name):
    """Moving base: f_inertia = -dP/dt and m_inertia = -(dH_O/dt + v0 x P), inertial-frame
    rates in base components (d/dt|_B + Omega x), with the absolute momenta
    P = m v0 + Omega x c + P_rel and H_O = c x v0 + J Omega + H_rel of MassProperties.
    Base velocity v0(t), Omega(t) given; a0 = dv0/dt + Omega x v0 (fourth-order differences)."""
    tail, traj = CASES[name]()
    edges = np.concatenate([[0.0], np.cumsum(traj.durations)])
    t = np.concatenate([a + (b - a) * np.array([0.3, 0.7]) for a, b in zip(edges, edges[1:])])

    def v0(t):
        return np.stack([np.sin(2 * t), 0.5 + t, np.cos(t)], axis=1)

    def dv0(t):
        return np.stack([2 * np.cos(2 * t), 1.0 + 0 * t, -np.sin(t)], axis=1)

    def momenta(tt):
        mp = tail_mass_properties(tail, traj, tt)
        om, vb = _spin_vec(tt), v0(tt)
        p = mp.mass * vb + np.cross(om, mp.first_moment) + mp.linear_momentum
        h = (
            np.cross(mp.first_moment, vb)
            + np.einsum("tij,tj->ti", mp.inertia, om)
            + mp.angular_momentum
        )
        return p, h

    h_step = 1e-3
    offsets = np.array([-2.0, -1.0, 1.0, 2.0]) * h_step
    weights = np.array([1.0, -8.0, 8.0, -1.0]) / (12.0 * h_step)
    shifted = [momenta(t + dt) for dt in offsets]
    dp = sum(w * m[0] for w, m in zip(weights, shifted))
    dh = sum(w * m[1] for w, m in zip(weights, shifted))
    p, h = momenta(t)
    om = _spin_vec(t)
    a0 = dv0(t) + np.cross(om, v0(t))
    bm = BaseMotion(angular_velocity=om, angular_acceleration=_spin_rate(t), linear_acceleration=a0)
    load = base_loading(tail, traj, t, base_motion=bm)
    f_rate = dp + np.cross(om, p)
    m_rate = dh + np.cross(om, h) + np.cross(v0(t), p)
    peak_f, peak_m = _peaks(load.inertia.force, load.inertia.moment)
    err_f = np.abs(f_rate + load.inertia.force).max() / peak_f
    err_m = np.abs(m_rate + load.inertia.moment).max() / peak_m
    print(f"{name}: absolute-momentum rates vs moving-base inertia {err_f:.2e}, {err_m:.2e}")
    assert err_f < 1e-8 and err_m < 1e-8
