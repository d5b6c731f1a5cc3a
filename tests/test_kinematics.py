"""Closed-form kinematics: exact shapes, derivatives, frames (docs/conventions.md, "Frames and signs")."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tailload import Segment, Tail, WaypointTrajectory, compute_kinematics


def _random_case(seed: int, n_seg: int = 3):
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.05, 0.4, n_seg)
    tail = Tail(segments=tuple(Segment(length=float(ell), mass=1.0) for ell in lengths), blend=0.0)
    spans = rng.uniform(0.2, 1.5, 3)
    wp = rng.normal(0.0, 12.0, (n_seg, 4, 2))
    return tail, WaypointTrajectory(durations=tuple(spans), waypoints=wp)


def test_arc_shape_closed_form():
    """One segment of constant curvature k in plane phi is a circular arc."""
    length, k, phi = 0.5, 7.0, 0.4
    tail = Tail.uniform(length=length, mass=1.0)
    traj = WaypointTrajectory.from_curvature_plane(durations=[1.0], curvature=[[k, k]], plane=phi)
    s = np.linspace(0, length, 9)
    kin = compute_kinematics(tail, traj, [0.3], s)
    radial = (1 - np.cos(k * s)) / k
    expected = np.stack([radial * np.cos(phi), radial * np.sin(phi), np.sin(k * s) / k], -1)
    np.testing.assert_allclose(kin.position[0], expected, atol=1e-15)
    # tangent: third column of R
    tangent = np.stack(
        [np.sin(k * s) * np.cos(phi), np.sin(k * s) * np.sin(phi), np.cos(k * s)], -1
    )
    np.testing.assert_allclose(kin.rotation[0, :, :, 2], tangent, atol=1e-15)


def test_sign_conventions():
    """beta > 0 bends toward +x, gamma > 0 toward +y; straight tail lies along +z."""
    tail = Tail.uniform(length=0.5, mass=1.0)
    for beta, gamma, axis in [(1.0, 0.0, 0), (0.0, 1.0, 1)]:
        traj = WaypointTrajectory.from_beta(
            durations=[1.0], beta=[[beta, beta]], gamma=[[gamma, gamma]]
        )
        tip = compute_kinematics(tail, traj, [0.0], [0.5]).position[0, 0]
        assert tip[axis] > 0 and tip[2] > 0
    straight = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 0.0]])
    kin = compute_kinematics(tail, straight, [0.5], [0.0, 0.5])
    np.testing.assert_array_equal(kin.position[0, 1], [0.0, 0.0, 0.5])
    np.testing.assert_array_equal(kin.rotation[0, 0], np.eye(3))


def test_full_turn_and_beyond():
    """Bending angles of 2 pi and 3 pi: the tip returns to the base circle points."""
    length = 0.5
    tail = Tail.uniform(length=length, mass=1.0)
    for turns in (1.0, 1.5, 3.0):
        k = 2 * np.pi * turns / length
        traj = WaypointTrajectory.from_beta(durations=[1.0], beta=[[k, k]])
        kin = compute_kinematics(tail, traj, [0.0], [length])
        theta = k * length
        expected = [(1 - np.cos(theta)) / k, 0.0, np.sin(theta) / k]
        np.testing.assert_allclose(kin.position[0, 0], expected, atol=1e-15)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_time_derivatives_match_finite_differences(seed):
    tail, traj = _random_case(seed)
    s = np.linspace(0, tail.length, 13)
    t0, h = 0.37, 1e-4
    kin = compute_kinematics(tail, traj, t0 + h * np.arange(-2, 3), s)
    p, R = kin.position, kin.rotation

    # 4th-order central differences
    def d1(a):
        return (a[0] - 8 * a[1] + 8 * a[3] - a[4]) / (12 * h)

    def d2(a):
        return (-a[0] + 16 * a[1] - 30 * a[2] + 16 * a[3] - a[4]) / (12 * h * h)

    scale_v = np.abs(kin.velocity[2]).max() + 1e-3
    np.testing.assert_allclose(d1(p), kin.velocity[2], atol=1e-7 * scale_v)
    np.testing.assert_allclose(
        d2(p), kin.acceleration[2], atol=1e-5 * np.abs(kin.acceleration[2]).max()
    )
    W = d1(R) @ R[2].transpose(0, 2, 1)  # R_t R^T = hat(w)
    w_fd = np.stack([W[:, 2, 1], W[:, 0, 2], W[:, 1, 0]], -1)
    np.testing.assert_allclose(w_fd, kin.angular_velocity[2], atol=1e-7 * np.abs(w_fd).max())
    np.testing.assert_allclose(
        d1(kin.angular_velocity),
        kin.angular_acceleration[2],
        atol=1e-6 * np.abs(kin.angular_acceleration[2]).max(),
    )


@pytest.mark.parametrize("seed", [3, 4])
def test_arc_length_derivatives(seed):
    """p_s = R e3 and R_s = R hat(u) with u = (-gamma, beta, 0), by differences in s."""
    tail, traj = _random_case(seed)
    s0 = np.array([0.03, tail.joints[1] + 0.02])
    h = 1e-5
    s = (s0[:, None] + h * np.array([-1, 0, 1])).ravel()
    kin = compute_kinematics(tail, traj, [0.8], s)
    p = kin.position[0].reshape(2, 3, 3)
    R = kin.rotation[0].reshape(2, 3, 3, 3)
    ps = (p[:, 2] - p[:, 0]) / (2 * h)
    np.testing.assert_allclose(ps, R[:, 1, :, 2], atol=1e-9)
    curv = traj.evaluate([0.8]).curvature[0]
    for j, seg in enumerate(tail.segment_index(s0)):
        beta, gamma = curv[seg]
        u_hat = np.array([[0, 0, beta], [0, 0, gamma], [-beta, -gamma, 0]])
        Rs = (R[j, 2] - R[j, 0]) / (2 * h)
        np.testing.assert_allclose(Rs, R[j, 1] @ u_hat, atol=1e-8 * max(1, abs(beta) + abs(gamma)))


@settings(max_examples=40, deadline=None)
@given(
    st.lists(st.floats(-60, 60), min_size=6, max_size=6),
    st.lists(st.floats(0.02, 0.6), min_size=2, max_size=2),
    st.floats(0, 2),
)
def test_rotation_orthonormal_and_unit_tangent(values, lengths, t):
    tail = Tail(segments=tuple(Segment(length=ell, mass=1.0) for ell in lengths), blend=0.0)
    wp = np.array(values).reshape(2, 3, 1).repeat(2, axis=2) * np.array([1.0, -0.7])
    traj = WaypointTrajectory(durations=(1.0, 1.0), waypoints=wp)
    kin = compute_kinematics(tail, traj, [t], np.linspace(0, tail.length, 7))
    R = kin.rotation[0]
    np.testing.assert_allclose(
        R @ R.transpose(0, 2, 1), np.broadcast_to(np.eye(3), R.shape), atol=1e-13
    )
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-13)
    # arc length preserved: the chord between neighbours never exceeds the arc
    chord = np.linalg.norm(np.diff(kin.position[0], axis=0), axis=-1)
    assert np.all(chord <= np.diff(np.linspace(0, tail.length, 7)) * (1 + 1e-12))


def test_zero_curvature_is_smooth():
    """No loss of accuracy as the curvature passes through zero (series forms)."""
    tail = Tail.uniform(length=0.5, mass=1.0)
    for k in (1e-12, 1e-7, 1e-3):
        traj = WaypointTrajectory.from_beta(durations=[1.0], beta=[[k, k]])
        tip = compute_kinematics(tail, traj, [0.0], [0.5]).position[0, 0]
        theta = k * 0.5
        # series of (1 - cos)/k and sin/k
        np.testing.assert_allclose(tip[0], 0.5 * theta / 2 * (1 - theta**2 / 12), rtol=1e-12)
        np.testing.assert_allclose(tip[2], 0.5 * (1 - theta**2 / 6), rtol=1e-15)


def test_motion_too_fast_to_represent_is_named():
    tail = Tail.uniform(length=0.5, mass=1.0)
    traj = WaypointTrajectory.from_beta(durations=[1e-200, 1.0], beta=[[0.0, 3.0, 0.0]])
    with pytest.raises(ValueError, match=r"trajectory: the motion is too fast .* t = 5e-201 s"):
        compute_kinematics(tail, traj, [0.0, 0.5e-200], [0.5])
