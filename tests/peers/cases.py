"""Test cases shared by the peer cross-checks and the benchmark (conventions: docs/conventions.md).

Each builder returns ``(tail, trajectory)``; the paper's values (Table 1 tail,
modes M4 and S1, the 70/30 mass split) are cited where they are used.
"""

import numpy as np

from tailload import Body, Segment, Tail, WaypointTrajectory

L, M = 0.5, 2.25  # paper Table 1: L = 0.5 m, m = 2.25 kg, r = 0.01 m
PI = np.pi


def table1() -> Tail:
    """The paper's Table 1 tail as two uniform segments of 0.25 m, 1.125 kg."""
    return Tail.uniform(length=L, mass=M, segments=2)


def m4() -> tuple[Tail, WaypointTrajectory]:
    """Paper mode M4: beta1 -> pi/(2 L1), beta2 -> -pi/(4 L2), spans 2.5 s + 2.5 s."""
    return table1(), WaypointTrajectory.from_beta(
        durations=[2.5, 2.5], beta=[[0, PI / (2 * 0.25), 0], [0, -PI / (4 * 0.25), 0]]
    )


def s1() -> tuple[Tail, WaypointTrajectory]:
    """Paper mode S1: both segments to beta = pi/(2 L)."""
    k = PI / (2 * L)
    return table1(), WaypointTrajectory.from_beta(durations=[2.5, 2.5], beta=[[0, k, 0], [0, k, 0]])


def three_linear() -> tuple[Tail, WaypointTrajectory]:
    """Three segments with linear densities (jumps blended at both joints)."""
    tail = Tail(
        segments=(
            Segment(length=0.2, mass=0.9, density=(1.0, 0.5)),
            Segment(length=0.15, mass=0.5, density=(0.8, 1.2)),
            Segment(length=0.15, mass=0.25, density=(1.0, 0.0)),
        ),
        radius=0.015,
        blend=0.02,
    )
    traj = WaypointTrajectory.from_beta(
        durations=[1.0, 1.5], beta=[[0, 4, -2], [0, -6, 3], [0, 8, 1]]
    )
    return tail, traj


def density_jump() -> tuple[Tail, WaypointTrajectory]:
    """Paper mass study: 70 % of the mass in segment 1 (density jump at 0.25 m), blend 0.01 m."""
    tail = Tail(
        segments=(Segment(length=0.25, mass=0.7 * M), Segment(length=0.25, mass=0.3 * M)),
        blend=0.01,
    )
    traj = WaypointTrajectory.from_beta(
        durations=[2.5, 2.5], beta=[[0, PI / (4 * 0.25), 0], [0, PI / (2 * 0.25), 0]]
    )
    return tail, traj


def bodies() -> tuple[Tail, WaypointTrajectory]:
    """Disks with inertia along the tail, one at the joint, one at the base, a tip payload."""
    bodies = (
        Body(s=0.0, mass=0.05, inertia=(1e-5, 1e-5, 2e-5)),
        Body(s=0.1, mass=0.08, inertia=(2e-4, 3e-4, 4e-4)),
        Body(s=0.25, mass=0.1, inertia=(1e-4, 1e-4, 2e-4)),
        Body(s=0.5, mass=0.2, inertia=(5e-4, 6e-4, 9e-4)),
    )
    tail = Tail(
        segments=(Segment(length=0.25, mass=1.125), Segment(length=0.25, mass=1.125)), bodies=bodies
    )
    traj = WaypointTrajectory.from_beta(
        durations=[0.8, 0.6], beta=[[0, 5, -2], [0, -4, 6]], gamma=[[0, 2, 3], [0, 1, -5]]
    )
    return tail, traj


def planes() -> tuple[Tail, WaypointTrajectory]:
    """Out of plane, bending planes that turn during every span (Eq. 6)."""
    traj = WaypointTrajectory.from_curvature_plane(
        durations=[1.2, 0.9, 1.5],
        curvature=[[0, 6, 6, 2], [0, 4, 7, 0]],
        plane=[[0, PI / 3, -PI / 2, PI], [PI / 2, -2.0, 0.4, 0]],
    )
    return table1(), traj


def thick_core() -> tuple[Tail, WaypointTrajectory]:
    """A 5 cm core radius (rotary inertia large) on the turning-plane motion of :func:`planes`."""
    tail = Tail(
        segments=(Segment(length=0.25, mass=1.125), Segment(length=0.25, mass=1.125)), radius=0.05
    )
    return tail, planes()[1]


def wrap() -> tuple[Tail, WaypointTrajectory]:
    """Bending angles of 2 pi and beyond: each segment up to 2.4 pi, total beyond 4 pi."""
    k = 2.4 * PI / 0.25
    traj = WaypointTrajectory.from_beta(
        durations=[2.0, 2.0], beta=[[0, k, 0.5 * k], [0, k, -k]], gamma=[[0, 0, 3], [0, 0, -2]]
    )
    return table1(), traj


def fast() -> tuple[Tail, WaypointTrajectory]:
    """Fast short spans (0.1 s, 0.05 s, 0.2 s): inertia dominates gravity."""
    traj = WaypointTrajectory.from_beta(
        durations=[0.1, 0.05, 0.2],
        beta=[[0, 6, -3, 0], [0, -5, 6, 0]],
        gamma=[[0, 2, 0, 0], [0, 0, -3, 0]],
    )
    return table1(), traj


CASES = {
    "M4": m4,
    "S1": s1,
    "three_linear": three_linear,
    "density_jump": density_jump,
    "bodies": bodies,
    "planes": planes,
    "thick_core": thick_core,
    "wrap_2pi": wrap,
    "fast": fast,
}
