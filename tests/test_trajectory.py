"""Waypoint trajectories: rest-to-rest quintics (docs/conventions.md, "Trajectories")."""

import numpy as np
import pytest

from tailload import FunctionTrajectory, WaypointTrajectory
from tailload.model.trajectory import quintic_blend


def test_quintic_boundary_conditions():
    h, dh, ddh = quintic_blend(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(h, [0.0, 1.0])
    np.testing.assert_array_equal(dh, [0.0, 0.0])
    np.testing.assert_array_equal(ddh, [0.0, 0.0])
    tau = np.linspace(0, 1, 11)
    h, dh, ddh = quintic_blend(tau)
    np.testing.assert_allclose(h, 10 * tau**3 - 15 * tau**4 + 6 * tau**5, atol=1e-15)
    np.testing.assert_allclose(h + h[::-1], 1.0, atol=1e-15)  # symmetric about the midpoint


def test_rates_are_derivatives():
    traj = WaypointTrajectory.from_beta(durations=[0.7, 1.3], beta=[[0, 5, -2]], gamma=[[1, -1, 3]])
    t = np.array([0.2, 0.9, 1.6])
    h = 1e-5
    c = [traj.evaluate(t + k * h).curvature for k in (-1, 0, 1)]
    st = traj.evaluate(t)
    np.testing.assert_allclose((c[2] - c[0]) / (2 * h), st.rate, atol=1e-8)
    np.testing.assert_allclose((c[2] - 2 * c[1] + c[0]) / h**2, st.acceleration, atol=1e-3)


def test_waypoints_hit_and_rest_outside():
    traj = WaypointTrajectory.from_beta(durations=[1.0, 2.0], beta=[[0.0, 4.0, 1.0]])
    st = traj.evaluate([-1.0, 0.0, 1.0, 3.0, 5.0])
    np.testing.assert_array_equal(st.curvature[:, 0, 0], [0.0, 0.0, 4.0, 1.0, 1.0])
    np.testing.assert_array_equal(st.rate, 0.0)
    assert traj.duration == 3.0


def test_curvature_plane_form():
    traj = WaypointTrajectory.from_curvature_plane(
        durations=[1.0], curvature=[[0.0, 2.0]], plane=np.pi / 2
    )
    np.testing.assert_allclose(traj.waypoints[0, 1], [0.0, 2.0], atol=1e-15)
    np.testing.assert_allclose(traj.max_curvature(), [2.0])


def test_validation():
    with pytest.raises(ValueError, match=r"durations\[1\]: must be > 0"):
        WaypointTrajectory.from_beta(durations=[1.0, 0.0], beta=[[0, 1, 0]])
    with pytest.raises(ValueError, match="waypoints: need one per span boundary"):
        WaypointTrajectory.from_beta(durations=[1.0], beta=[[0, 1, 0]])
    with pytest.raises(ValueError, match="waypoints: must be finite"):
        WaypointTrajectory.from_beta(durations=[1.0], beta=[[0, np.nan]])
    bad = FunctionTrajectory(function=lambda t: (t, t, t), n_segments=1, duration=1.0)
    with pytest.raises(ValueError, match="function: curvature must have shape"):
        bad.evaluate([0.0])


def test_ragged_waypoints_name_the_row():
    with pytest.raises(ValueError, match=r"beta\[1\]: every segment needs the same number"):
        WaypointTrajectory.from_beta(durations=[2.5, 2.5], beta=[[0, 1, 0], [0, 1]])


def test_overflowing_span_is_named():
    traj = WaypointTrajectory.from_beta(durations=[1e-200, 1.0], beta=[[0.0, 3.0, 0.0]])
    with pytest.raises(ValueError, match=r"durations\[0\]: span of 1e-200 s is too short"):
        traj.evaluate([0.25e-200])  # tau = 1/4: the acceleration is 3 x 7.5 / 1e-400
    assert np.isfinite(traj.evaluate([0.0, 0.5]).acceleration).all()
