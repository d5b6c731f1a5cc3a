"""The robot modes against references built here, independently of the code under test, and
hostile inputs of ``tailload robot``.

- Stance: random robots (mass, COM, full inertia, mounts pitched, rolled and yawed, 3 to 6
  feet on random convex and non-convex point sets), the tail straight and still: its wrench
  is its weight at its mass centre (closed form); the ZMP from the two moment equations
  solved as a linear system, the margin from scipy's convex hull (inside: the hull's
  facet equations; outside: the nearest edge segment), the friction ratio, the normal
  force and the flags by hand; the foot forces sum to the wrench and lie in their cones.
- Prescribed: a still straight tail on a robot walking and turning steadily, with an oblique
  mount: the rigid-body closed form ``F = m (g - a_c)``,
  ``M_c = -Omega x (I Omega) + (c_t - c) x F`` (the gyroscopic term does not vanish).
- Floating: a tumbling robot with a still tail is a torque-free rigid body (tail inertia
  locked, by hand): its attitude against scipy's integration of Euler's equations, its
  centre of mass on the free-fall parabola.
- Hostile input: the URDF parser's own messages do not reach the terminal (one line), a
  pose file's quaternions must be unit and its values bounded, a flight sampled too
  coarsely for its spin is refused; exit status 2, no file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial import ConvexHull

from tailload import Segment, Tail, WaypointTrajectory
from tailload.cases.fields import parse_toml
from tailload.cases.tail_case import dump_toml
from tailload.cli import main_cli
from tailload.robot import Mount, RigidBody, Robot, Stance
from tailload.robot.floating import FloatingMotion, simulate_floating
from tailload.robot.prescribed import simulate_prescribed
from tailload.robot.stance import simulate_stance

ROOT = Path(__file__).resolve().parents[1]
STANCE_EXAMPLE = ROOT / "examples" / "robot_stance.toml"
FLIGHT_EXAMPLE = ROOT / "examples" / "robot_flight.toml"
G = 9.81


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


#: Robot <- tail at rpy = 0, from the mount convention: tail x = robot z, y = y, z = -x.
R0 = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])


def _mount_rotation(rpy):
    return _rz(rpy[2]) @ _ry(rpy[1]) @ _rx(rpy[0]) @ R0


def _straight_tail(rng, radius=0.012):
    """A still straight tail of 1-3 uniform segments; its mass centre along tail z and its
    inertia about it (transverse, axial) by hand: rods plus the core's rotary inertia."""
    segs = tuple(
        Segment(length=float(rng.uniform(0.12, 0.3)), mass=float(rng.uniform(0.4, 1.5)))
        for _ in range(int(rng.integers(1, 4)))
    )
    tail = Tail(segments=segs, radius=radius, gravity=G, blend=0.0)
    mass = sum(s.mass for s in segs)
    start, first = 0.0, 0.0
    for s in segs:
        first += s.mass * (start + 0.5 * s.length)
        start += s.length
    zc = first / mass
    start, transverse = 0.0, 0.0
    for s in segs:
        mid = start + 0.5 * s.length
        transverse += s.mass * (s.length**2 / 12 + (mid - zc) ** 2 + radius**2 / 4)
        start += s.length
    still = WaypointTrajectory(durations=[1.0], waypoints=np.zeros((len(segs), 2, 2)))
    return tail, still, mass, zc, np.diag([transverse, transverse, 0.5 * mass * radius**2])


def _random_body(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    inertia = q @ np.diag(rng.uniform(0.16, 0.3, 3)) @ q.T
    return RigidBody(
        mass=float(rng.uniform(2.0, 20.0)), com=rng.uniform(-0.05, 0.05, 3), inertia=inertia
    )


def _hull_margin(points, p):
    """Signed distance of p to the boundary of the convex hull of points, > 0 inside."""
    hull = ConvexHull(points)
    side = hull.equations[:, :2] @ p + hull.equations[:, 2]  # unit outward normals
    if np.all(side <= 0.0):
        return float(-np.max(side))
    v = points[hull.vertices]
    dist = []
    for a, b in zip(v, np.roll(v, -1, axis=0)):
        u = np.clip((p - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
        dist.append(np.linalg.norm(p - a - u * (b - a)))
    return -float(min(dist))


def test_stance_random_robots_against_hand_computation():
    rng = np.random.default_rng(2026)
    signs = set()
    for _ in range(12):
        tail, still, m_t, zc, _ = _straight_tail(rng)
        body = _random_body(rng)
        rpy = rng.uniform(-1.2, 1.2, 3)
        mount = Mount(position=rng.uniform(-0.4, 0.4, 3), rpy=rpy)
        n = int(rng.integers(3, 7))
        angle = np.sort(rng.uniform(0.0, 2.0 * np.pi, n))
        radius = rng.uniform(0.05, 0.3, n)  # random radii: some feet inside the hull
        h = -float(rng.uniform(0.2, 0.4))
        feet = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), np.full(n, h)])
        mu = float(rng.uniform(0.05, 1.0))
        robot = Robot(body=body, mount=mount, stance=Stance(feet=feet, friction=mu))
        t = np.linspace(0.0, 1.0, 3)
        res = simulate_stance(robot, tail, still, t)
        # tail at rest: its weight at its mass centre pulls the robot down
        c_t = mount.position + _mount_rotation(rpy) @ np.array([0.0, 0.0, zc])
        weight_t = np.array([0.0, 0.0, -m_t * G])
        f = weight_t
        m = np.cross(c_t - body.com, weight_t)
        scale = m_t * G
        np.testing.assert_allclose(res.wrench.force, np.tile(f, (3, 1)), rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(
            res.wrench.moment, np.tile(m, (3, 1)), rtol=0, atol=1e-12 * scale
        )
        ground_f = -(f + np.array([0.0, 0.0, -body.mass * G]))
        ground_m = -m
        o = np.array([0.0, 0.0, h])

        def moment_about(p, gm=ground_m, gf=ground_f, c=body.com):
            return gm + np.cross(c - p, gf)

        jac = np.column_stack([(moment_about(o + e) - moment_about(o))[:2] for e in np.eye(3)[:2]])
        zmp = np.linalg.solve(jac, -moment_about(o)[:2])
        margin = _hull_margin(feet[:, :2], zmp)
        mu_req = np.hypot(ground_f[0], ground_f[1]) / ground_f[2]
        signs.add(margin > 0.0)
        for k in range(3):
            np.testing.assert_allclose(res.zmp[k], zmp, rtol=0, atol=1e-12)
            assert abs(res.margin[k] - margin) <= 1e-12
            assert abs(res.mu_required[k] - mu_req) <= 1e-12
            assert abs(res.normal_force[k] - ground_f[2]) <= 1e-12 * body.mass * G
            assert bool(res.tipping[k]) == (margin < 0.0)
            assert bool(res.slipping[k]) == (mu_req > mu)
            assert not res.liftoff[k]
            if res.feasible[k]:
                ff = res.foot_forces[k]
                np.testing.assert_allclose(ff.sum(axis=0), ground_f, atol=1e-9 * body.mass * G)
                np.testing.assert_allclose(
                    np.cross(feet - body.com, ff).sum(axis=0), ground_m, atol=1e-9 * body.mass * G
                )
                assert np.all(np.hypot(ff[:, 0], ff[:, 1]) <= mu * ff[:, 2] + 1e-9 * body.mass * G)
            else:  # no distribution: the ZMP outside (or friction short), forces NaN
                assert margin < 1e-9 or mu_req > mu - 1e-9
                assert np.all(np.isnan(res.foot_forces[k]))
    assert signs == {True, False}  # ZMPs inside and outside among the trials


def test_prescribed_oblique_mount_still_tail_rigid_body_closed_form():
    rng = np.random.default_rng(11)
    for _ in range(6):
        tail, still, m_t, zc, inertia_t = _straight_tail(rng)
        rpy = rng.uniform(-1.0, 1.0, 3)
        com = rng.uniform(-0.05, 0.05, 3)
        robot = Robot(
            body=RigidBody(mass=10.0, com=com, inertia=[0.1, 0.2, 0.25]),
            mount=Mount(position=rng.uniform(-0.3, 0.3, 3), rpy=rpy),
        )
        v, r = float(rng.uniform(-2.0, 2.0)), float(rng.uniform(-3.0, 3.0))
        res = simulate_prescribed(
            robot, tail, still, np.linspace(0, 1, 5), forward_speed=v, yaw_rate=r
        )
        rot = _mount_rotation(rpy)
        c_t = robot.mount.position + rot @ np.array([0.0, 0.0, zc])
        i_c = rot @ inertia_t @ rot.T
        omega = np.array([0.0, 0.0, r])
        a_c = np.array([0.0, r * v, 0.0]) + np.cross(omega, np.cross(omega, c_t))
        force = m_t * (np.array([0.0, 0.0, -G]) - a_c)
        moment = -np.cross(omega, i_c @ omega) + np.cross(c_t - com, force)
        assert np.linalg.norm(np.cross(omega, i_c @ omega)) > 1e-4  # the gyroscopic term acts
        np.testing.assert_allclose(res.wrench.force, np.tile(force, (5, 1)), atol=1e-12 * m_t * G)
        np.testing.assert_allclose(res.wrench.moment, np.tile(moment, (5, 1)), atol=1e-12 * m_t * G)


def _quat_matrix(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


@pytest.mark.parametrize("gravity", [0.0, G])
def test_tumbling_robot_with_still_tail_follows_euler_equations(gravity):
    rng = np.random.default_rng(3 if gravity else 4)
    tail, still, m_t, zc, inertia_t = _straight_tail(rng)
    body = _random_body(rng)
    rpy = rng.uniform(-1.0, 1.0, 3)
    robot = Robot(body=body, mount=Mount(position=rng.uniform(-0.3, 0.3, 3), rpy=rpy))
    w0, v0 = rng.uniform(-3.0, 3.0, 3), rng.uniform(-1.0, 1.0, 3)
    t = np.linspace(0.0, 1.0, 41)
    res = simulate_floating(
        robot, tail, still, t, initial_velocity=v0, initial_angular_velocity=w0, gravity=gravity
    )
    rot = _mount_rotation(rpy)
    c_t = robot.mount.position + rot @ np.array([0.0, 0.0, zc])
    total = body.mass + m_t
    c_s = (body.mass * body.com + m_t * c_t) / total

    def steiner(m, d):
        return m * (d @ d * np.eye(3) - np.outer(d, d))

    i_s = body.inertia + steiner(body.mass, body.com - c_s) + rot @ inertia_t @ rot.T
    i_s = i_s + steiner(m_t, c_t - c_s)
    i_inv = np.linalg.inv(i_s)

    def euler(_, y):
        q, w = y[:4], y[4:]
        omega = np.array(
            [
                [0, -w[0], -w[1], -w[2]],
                [w[0], 0, w[2], -w[1]],
                [w[1], -w[2], 0, w[0]],
                [w[2], w[1], -w[0], 0],
            ]
        )
        return np.concatenate([0.5 * omega @ q, -i_inv @ np.cross(w, i_s @ w)])

    sol = solve_ivp(
        euler,
        (0.0, 1.0),
        np.r_[1.0, 0, 0, 0, w0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
        dense_output=True,
    )
    ref = sol.sol(t).T
    rotation = res.rotation()
    for k in range(t.size):
        r_ref = _quat_matrix(ref[k, :4])
        assert np.linalg.norm(rotation[k] - r_ref, 2) <= 1e-8
        np.testing.assert_allclose(res.angular_velocity[k], r_ref @ ref[k, 4:], atol=1e-8)
    com = res.position + np.einsum("tij,j->ti", rotation, c_s)
    parabola = c_s + np.outer(t, v0 + np.cross(w0, c_s)) - 0.5 * gravity * np.outer(t**2, [0, 0, 1])
    np.testing.assert_allclose(com, parabola, atol=1e-9)


# -- hostile input ---------------------------------------------------------------------------
def _run(capfd, tmp_path, case, *extra):
    out = tmp_path / "out.csv"
    before = sorted(tmp_path.iterdir())
    code = main_cli(["robot", str(case), "--out", str(out), *extra])
    err = capfd.readouterr().err
    return code, err, sorted(tmp_path.iterdir()) == before


@pytest.mark.parametrize(
    "content",
    [bytes(range(256)) * 8, b"hello world", b'<?xml version="1.0"?><html><body/></html>'],
    ids=["binary", "text", "other-xml"],
)
def test_unreadable_urdf_prints_one_line(capfd, tmp_path, content):
    pytest.importorskip("pinocchio")
    raw = parse_toml(STANCE_EXAMPLE.read_bytes())
    for name in ("mass", "com", "inertia"):
        del raw["robot"][name]
    del raw["robot"]["stance"]
    raw["robot"]["simulation"]["mode"] = "floating"
    raw["robot"]["urdf"] = "bad.urdf"
    (tmp_path / "bad.urdf").write_bytes(content)
    case = tmp_path / "case.toml"
    case.write_text(dump_toml(raw))
    code, err, untouched = _run(capfd, tmp_path, case)
    assert code == 2 and untouched
    assert err.count("\n") == 1 and "robot.urdf: cannot read" in err, err


def _poses_case(tmp_path, rows):
    raw = parse_toml(STANCE_EXAMPLE.read_bytes())
    del raw["robot"]["stance"]
    raw["robot"]["simulation"] = {"mode": "prescribed", "poses": "poses.csv"}
    (tmp_path / "poses.csv").write_text("t,x,y,z,qw,qx,qy,qz\n" + "\n".join(rows) + "\n")
    case = tmp_path / "case.toml"
    case.write_text(dump_toml(raw))
    return case


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        ("0.5,0.5,0,0,7,0,0,0", "line 7: qw, qx, qy, qz must be a unit quaternion"),
        ("0.5,0.5,0,0,0.7,0.7,0,0.1", "got norm 0.994"),
        ("0.5,1e300,0,0,1,0,0,0", "line 7: values must be between"),
    ],
)
def test_pose_file_values(capfd, tmp_path, bad, message):
    rows = [f"{0.1 * i:.1f},{0.1 * i:.1f},0,0,1,0,0,0" for i in range(31)]
    case = _poses_case(tmp_path, rows)
    assert main_cli(["robot", str(case), "--out", str(tmp_path / "ok.csv")]) == 0
    (tmp_path / "ok.csv").unlink()
    capfd.readouterr()
    rows[5] = bad
    case = _poses_case(tmp_path, rows)
    code, err, untouched = _run(capfd, tmp_path, case)
    assert code == 2 and untouched and err.count("\n") == 1 and message in err, err


def test_flight_too_coarse_for_its_spin_is_refused(capfd, tmp_path):
    raw = parse_toml(FLIGHT_EXAMPLE.read_bytes())
    samples = raw["trajectory"]["samples"]
    duration = sum(raw["trajectory"]["durations"])
    spin = 0.6 * np.pi * (samples - 1) / duration  # 0.6 pi rad between samples
    raw["robot"]["simulation"]["initial_angular_velocity"] = [spin, 0.0, 0.0]
    case = tmp_path / "case.toml"
    case.write_text(dump_toml(raw))
    code, err, untouched = _run(capfd, tmp_path, case)
    assert code == 2 and untouched and err.count("\n") == 1, err
    assert "case.toml: trajectory.samples:" in err and "more than pi/2" in err
    for _ in range(3):  # the number asked for (from the spin at the start, then the peak)
        raw["trajectory"]["samples"] = int(err.split("use at least ")[1].split()[0])
        case.write_text(dump_toml(raw))
        code = main_cli(["robot", str(case), "--out", str(tmp_path / "out.csv")])
        err = capfd.readouterr().err
        if code == 0:
            break
        assert code == 2 and "trajectory.samples:" in err, err
    assert code == 0 and (tmp_path / "out.csv").exists()


def test_attitude_of_a_coarse_motion_raises():
    tail, still, *_ = _straight_tail(np.random.default_rng(0))
    robot = Robot(body=RigidBody(mass=5.0), mount=Mount())
    motion = simulate_floating(
        robot, tail, still, [0.0, 0.5, 1.0], initial_angular_velocity=[4.0, 0.0, 0.0], gravity=0.0
    )
    assert isinstance(motion, FloatingMotion)
    with pytest.raises(ValueError, match="t: the robot turns up to"):
        motion.attitude()


def test_stance_netcdf_flags_have_units(tmp_path):
    xr = pytest.importorskip("xarray")
    out = tmp_path / "s.nc"
    assert main_cli(["robot", str(STANCE_EXAMPLE), "--out", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        for name in ds.data_vars:
            assert "units" in ds[name].attrs, name
        assert ds["tipping"].attrs["units"] == "1"
