"""Tail description: density profiles, blends, validation (docs/conventions.md, "Mass")."""

import numpy as np
import pytest
from scipy.integrate import quad

from tailload import Body, Segment, Tail


def test_linear_density_integrates_to_segment_mass():
    seg = Segment(length=0.4, mass=1.3, density=(1.0, 0.25))
    tail = Tail(segments=(seg,))
    got = quad(lambda s: float(tail.linear_density(s)), 0, 0.4)[0]
    assert got == pytest.approx(1.3, rel=1e-13)
    rho0, rho1 = seg.linear_density()
    assert rho0 / rho1 == pytest.approx(4.0)


def test_fully_tapered_density():
    """Paper's 100%-to-0% profile: rhoA falls linearly to zero at the tip."""
    tail = Tail(segments=(Segment(length=0.5, mass=2.25, density=(1.0, 0.0)),))
    np.testing.assert_allclose(tail.linear_density([0.0, 0.25, 0.5]), [9.0, 4.5, 0.0])


def test_blend_at_density_jump():
    """30/70 % split of the paper's two-segment tail: straight line over s_j -/+ w."""
    tail = Tail(
        segments=(Segment(length=0.25, mass=0.675), Segment(length=0.25, mass=1.575)), blend=0.01
    )
    rho1, rho2 = 0.675 / 0.25, 1.575 / 0.25
    s = np.array([0.2, 0.24, 0.245, 0.25, 0.255, 0.26, 0.3])
    mid = 0.5 * (rho1 + rho2)
    expected = [
        rho1,
        rho1,
        rho1 + 0.25 * (rho2 - rho1),
        mid,
        mid + 0.25 * (rho2 - rho1),
        rho2,
        rho2,
    ]
    np.testing.assert_allclose(tail.linear_density(s), expected, rtol=1e-14)
    # constant densities on both sides: the blend moves no mass
    assert tail.mass == pytest.approx(2.25, rel=1e-15)


def test_no_blend_where_density_is_continuous():
    tail = Tail.uniform(length=0.5, mass=2.25, segments=2)
    assert tail.jump_joints() == []
    assert len(tail.density_pieces()) == 2


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(length=0.0, mass=1.0), "length: must be > 0"),
        (dict(length=-1.0, mass=1.0), "length: must be > 0"),
        (dict(length=1.0, mass=0.0), "mass: must be > 0"),
        (dict(length=float("nan"), mass=1.0), "length: must be a finite number"),
        (dict(length=1.0, mass=float("inf")), "mass: must be a finite number"),
        (dict(length=1.0, mass=1.0, density=(-0.1, 1.0)), r"density\[0\]: must be >= 0"),
        (
            dict(length=1.0, mass=1.0, density=(0.0, 0.0)),
            "density: start and end cannot both be zero",
        ),
        (dict(length=1.0, mass=1.0, density=(1.0,)), "density: must have exactly 2 values"),
    ],
)
def test_segment_validation(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Segment(**kwargs)


def test_tail_validation():
    seg = Segment(length=0.25, mass=1.0)
    with pytest.raises(ValueError, match="segments: a tail needs at least one segment"):
        Tail(segments=())
    with pytest.raises(ValueError, match=r"bodies\[0\].s: must lie on the tail"):
        Tail(segments=(seg,), bodies=(Body(s=0.3, mass=0.1),))
    with pytest.raises(ValueError, match="s: must be >= 0"):
        Body(s=-0.1, mass=0.1)
    with pytest.raises(ValueError, match="blend: must be below half the shorter segment"):
        Tail(segments=(seg, Segment(length=0.04, mass=1.0)), blend=0.02)
    with pytest.raises(ValueError, match="gravity: must be >= 0"):
        Tail(segments=(seg,), gravity=-9.81)
    with pytest.raises(ValueError, match="radius: must be a number"):
        Tail(segments=(seg,), radius="big")  # type: ignore[arg-type]


def test_joints_and_density_pieces_are_the_cumsum_and_the_compiled_rows():
    """The joints are numpy's running sum of the lengths, bit for bit, and the density
    pieces the rows the compiled layout computes for the same tail, bit for bit."""
    from tailload.model import loading_kernel

    rng = np.random.default_rng(3)
    for _ in range(50):
        n = int(rng.integers(1, 6))
        segments = tuple(
            Segment(
                length=float(rng.uniform(0.05, 0.4)),
                mass=float(rng.uniform(0.1, 2.0)),
                density=tuple(rng.uniform(0.1, 2.0, 2)),
            )
            for _ in range(n)
        )
        tail = Tail(segments=segments, blend=float(rng.choice([0.0, 0.01])))
        lengths = [seg.length for seg in segments]
        want = np.concatenate([[0.0], np.cumsum(lengths)])
        assert tail.joints.dtype == np.float64
        assert np.array_equal(tail.joints.view(np.int64), want.view(np.int64))
        table = np.array([(s.length, s.mass, *s.density) for s in segments], dtype=np.float64)
        rows = loading_kernel._density_rows(table, tail.joints, tail.blend).tolist()
        pieces = tail.density_pieces()
        assert rows == [[p.start, p.end, p.rho_start, p.rho_end, p.segment] for p in pieces]
        assert all(type(p.segment) is int for p in pieces)


def test_pickled_model_objects_keep_the_dataclass_state():
    """Segments, bodies, tails and waypoint motions pickle to the state ``dataclasses``
    gives them (a list of the field values) and load equal."""
    import dataclasses
    import pickle

    from tailload import WaypointTrajectory
    from tailload.cases.tail_case import Case

    tail = Tail(
        segments=(Segment(length=0.2, mass=1.0), Segment(length=0.3, mass=0.5)),
        bodies=(Body(s=0.5, mass=0.1, inertia=(1e-4, 1e-4, 2e-4)),),
    )
    traj = WaypointTrajectory.from_beta(durations=[1.0], beta=[[0.0, 2.0], [0.0, -1.0]])
    case = Case(tail=tail, trajectory=traj, samples=11, name="c")
    for obj in (tail.segments[0], tail.bodies[0], tail, traj, case):
        fields = [getattr(obj, f.name) for f in dataclasses.fields(obj)]
        state = obj.__getstate__()
        assert len(state) == len(fields)
        assert all(a is b for a, b in zip(state, fields))
    back = pickle.loads(pickle.dumps(case))
    assert back.tail == tail and back.samples == 11 and back.name == "c"
    np.testing.assert_array_equal(back.trajectory.waypoints, traj.waypoints)
    assert back.trajectory.durations == traj.durations
