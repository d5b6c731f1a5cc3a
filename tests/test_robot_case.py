"""Robot case files: the [robot] table parsed strictly (every bad key one line, exit 2, no
file), URDF bodies against an independent composite of the file's links, the command's
outputs."""

import copy
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from tailload.cases.fields import CaseError, parse_toml
from tailload.cases.robot_case import load_robot_case, parse_robot_case
from tailload.cases.tail_case import dump_toml, parse_case
from tailload.cli import main_cli
from tailload.robot.body import rotation_rpy

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "robot_stance.toml"
STANCE_COLUMNS = "t,fx,fy,fz,mx,my,mz,zmp_x,zmp_y,margin,mu_required,normal_force,feasible".split(
    ","
)


def _raw():
    return parse_toml(EXAMPLE.read_bytes())


def _write(tmp_path, raw, name="case.toml"):
    path = tmp_path / name
    path.write_text(dump_toml(raw))
    return path


def test_example_parses():
    case = load_robot_case(EXAMPLE)
    assert case.mode == "stance" and case.robot.body.mass == 12.0
    np.testing.assert_array_equal(case.robot.mount.position, [-0.25, 0.0, 0.05])
    assert case.robot.stance.friction == 0.6 and case.robot.stance.feet.shape == (4, 3)
    # the tail case alone accepts (and checks) the robot table
    assert parse_case(_raw()).name == "robot-stance"


def _set(raw, path, value):
    *head, last = path.split(".")
    node = raw
    for key in head:
        node = node.setdefault(key, {})
    if value is None:
        node.pop(last, None)
    else:
        node[last] = value


BAD = [
    ("robot.mass", -1.0, "robot.mass: must be > 0"),
    ("robot.inertia", [0.1, -0.2, 0.3], "robot.inertia: must be positive definite"),
    (
        "robot.inertia",
        [0.1, 0.1, 0.3],
        "robot.inertia: principal moments must satisfy the triangle",
    ),
    (
        "robot.inertia",
        [[0.1, 0.0, 0.0], [0.01, 0.2, 0.0], [0.0, 0.0, 0.2]],
        "robot.inertia: must be symmetric",
    ),
    (
        "robot.stance.feet",
        [[0.2, 0.1, -0.3], [0.2, -0.1, -0.3], [-0.2, 0.0, -0.25]],
        "robot.stance.feet: must lie in one horizontal plane",
    ),
    (
        "robot.stance.feet",
        [[0.2, 0.1, -0.3], [0.2, -0.1, -0.3]],
        "robot.stance.feet: a support polygon needs at least 3 feet",
    ),
    (
        "robot.stance.feet",
        [[0.0, 0.0, -0.3], [0.1, 0.0, -0.3], [0.2, 0.0, -0.3]],
        "robot.stance.feet: must not all lie on one line",
    ),
    ("robot.stance.friction", 0.0, "robot.stance.friction: must be > 0"),
    ("robot.stance.friction", -0.5, "robot.stance.friction: must be > 0"),
    (
        "robot.simulation.mode",
        "walking",
        "robot.simulation.mode: must be one of stance, floating, prescribed",
    ),
    (
        "robot.simulation.forward_speed",
        1.0,
        'robot.simulation.forward_speed: only for mode = "prescribed"',
    ),
    ("robot.mount.rpy", [0.0, 0.0], "robot.mount.rpy: must have 3 values"),
    ("robot.mount.offset", [0.0, 0.0, 0.0], "robot.mount.offset: unknown key"),
    ("robot.masss", 1.0, "robot.masss: unknown key (did you mean 'mass'?)"),
    ("robot.stance.mu", 0.5, "robot.stance.mu: unknown key"),
    ("robot.simulation.speed", 0.5, "robot.simulation.speed: unknown key"),
    ("robot.urdf", "missing.urdf", "robot.mass: give either urdf or mass, com and inertia"),
    ("robot.com", [0.0, "a", 0.0], "robot.com[1]: must be a number"),
    ("robot.mass", None, "robot.mass: required key is missing"),
    ("robot.configuration", [0.1], "robot.configuration: only with robot.urdf"),
]


@pytest.mark.parametrize("path, value, message", BAD, ids=[f"{p}={v!r}"[:40] for p, v, _ in BAD])
def test_bad_robot_key_exit_2_no_file(tmp_path, capsys, path, value, message):
    raw = _raw()
    _set(raw, path, value)
    case = _write(tmp_path, raw)
    out = tmp_path / "out.csv"
    assert main_cli(["robot", str(case), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tailload: error: case.toml: ") and message in err, err
    assert err.count("\n") == 1
    assert sorted(tmp_path.iterdir()) == [case]
    # tailload run refuses it too (the table is checked wherever the case is read)
    with pytest.raises(
        CaseError, match=message.split(":")[0].replace(".", r"\.").replace("[", r"\[")
    ):
        parse_case(raw)


URDF_BAD = [
    ('urdf = "nowhere.urdf"', "robot.urdf: URDF file", "not found"),
    ('urdf = "broken.urdf"', "robot.urdf: cannot read", "as a URDF"),
    ('urdf = "example-robot-data:no_such/robot.urdf"', "robot.urdf: no file", "example-robot-data"),
]


@pytest.mark.parametrize("line, message, more", URDF_BAD)
def test_bad_urdf_exit_2_no_file(tmp_path, capsys, line, message, more):
    pytest.importorskip("pinocchio")
    (tmp_path / "broken.urdf").write_text("<robot name='x'><link name='a'>")
    raw = _raw()
    for key in ("mass", "com", "inertia"):
        raw["robot"].pop(key)
    text = dump_toml(raw).replace("[robot]\n", f"[robot]\n{line}\n")
    case = tmp_path / "case.toml"
    case.write_text(text)
    out = tmp_path / "out.csv"
    before = sorted(tmp_path.iterdir())
    assert main_cli(["robot", str(case), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and more in err and err.count("\n") == 1, err
    assert sorted(tmp_path.iterdir()) == before


def test_missing_pinocchio_names_the_extra(tmp_path, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_pin(name, *args, **kwargs):
        if name == "pinocchio":
            raise ImportError("no pinocchio")
        return real(name, *args, **kwargs)

    (tmp_path / "r.urdf").write_text("<robot name='x'/>")
    raw = _raw()
    for key in ("mass", "com", "inertia"):
        raw["robot"].pop(key)
    raw["robot"]["urdf"] = "r.urdf"
    monkeypatch.setattr(builtins, "__import__", no_pin)
    with pytest.raises(CaseError, match=r"robot\.urdf: .*pip install 'tailload\[urdf\]'"):
        parse_robot_case(raw, base_dir=tmp_path)


def test_mode_needs_a_stance(tmp_path):
    raw = _raw()
    raw["robot"].pop("stance")
    with pytest.raises(
        CaseError, match=r'robot\.stance: required table is missing for mode = "stance"'
    ):
        parse_robot_case(raw)
    raw["robot"]["simulation"] = {"mode": "prescribed", "yaw_rate": 1.0}
    assert parse_robot_case(raw).simulation.yaw_rate == 1.0


# -- URDF ----------------------------------------------------------------------------------
def _composite_from_xml(path, angles):
    """Mass, COM and inertia about the COM of a URDF tree, straight from its XML: every
    link's <inertial> carried to the root through the joints' origins (rpy as
    Rz Ry Rx) and, for revolute joints, a rotation by the angle about the joint's axis."""
    root = ET.parse(path).getroot()
    links = {link.get("name"): link for link in root.findall("link")}
    children = {}
    for joint in root.findall("joint"):
        children.setdefault(joint.find("parent").get("link"), []).append(joint)
    child_links = {j.find("child").get("link") for j in root.findall("joint")}
    (base,) = [name for name in links if name not in child_links]

    def origin(el):
        o = el.find("origin") if el is not None else None
        xyz = np.array(
            [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
        )
        rpy = np.array(
            [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
        )
        return rotation_rpy(rpy), xyz

    def axis_rotation(axis, angle):
        a = axis / np.linalg.norm(axis)
        k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k

    parts = []

    def walk(name, rot, pos):
        inertial = links[name].find("inertial")
        if inertial is not None:
            r, p = origin(inertial)
            m = float(inertial.find("mass").get("value"))
            i = inertial.find("inertia")
            tensor = np.array(
                [
                    [float(i.get("ixx")), float(i.get("ixy")), float(i.get("ixz"))],
                    [float(i.get("ixy")), float(i.get("iyy")), float(i.get("iyz"))],
                    [float(i.get("ixz")), float(i.get("iyz")), float(i.get("izz"))],
                ]
            )
            big = rot @ r
            parts.append((m, pos + rot @ p, big @ tensor @ big.T))
        for joint in children.get(name, []):
            r, p = origin(joint)
            jr = rot @ r
            if joint.get("type") in ("revolute", "continuous"):
                axis = np.array([float(v) for v in joint.find("axis").get("xyz").split()])
                jr = jr @ axis_rotation(axis, angles.get(joint.get("name"), 0.0))
            walk(joint.find("child").get("link"), jr, pos + rot @ p)

    walk(base, np.eye(3), np.zeros(3))
    mass = sum(m for m, _, _ in parts)
    com = sum(m * c for m, c, _ in parts) / mass
    inertia = sum(
        i + m * ((c - com) @ (c - com) * np.eye(3) - np.outer(c - com, c - com))
        for m, c, i in parts
    )
    return mass, com, inertia


STAND = {
    f"{leg}_{j}_joint": v
    for leg in ("FL", "FR", "RL", "RR")
    for j, v in (("thigh", 0.8), ("calf", -1.5))
}


@pytest.mark.parametrize("angles", [{}, STAND], ids=["neutral", "standing"])
def test_go1_body_against_its_links(angles):
    pytest.importorskip("pinocchio")
    raw = _raw()
    for key in ("mass", "com", "inertia"):
        raw["robot"].pop(key)
    raw["robot"]["urdf"] = "example-robot-data:go1_description/urdf/go1.urdf"
    if angles:
        raw["robot"]["configuration"] = dict(angles)
    raw["robot"]["stance"]["feet"] = ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]
    case = parse_robot_case(raw)
    from tailload.cases.robot_tables import resolve_urdf

    path = resolve_urdf("example-robot-data:go1_description/urdf/go1.urdf", Path("."))
    mass, com, inertia = _composite_from_xml(path, angles)
    body = case.robot.body
    assert body.mass == pytest.approx(mass, rel=1e-12)
    np.testing.assert_allclose(body.com, com, atol=1e-12)
    np.testing.assert_allclose(body.inertia, inertia, atol=1e-10)
    feet = case.robot.stance.feet
    assert np.ptp(feet[:, 2]) < 1e-12 and feet[0, 0] > 0 and feet[0, 1] > 0
    if not angles:  # straight legs: the feet 0.426 m below the trunk (go1.urdf)
        np.testing.assert_allclose(feet[:, 2], -0.426, atol=1e-12)


def test_urdf_configuration_list_and_bad_joint():
    pytest.importorskip("pinocchio")
    raw = _raw()
    for key in ("mass", "com", "inertia"):
        raw["robot"].pop(key)
    raw["robot"]["urdf"] = "example-robot-data:go1_description/urdf/go1.urdf"
    raw["robot"]["configuration"] = [0.0] * 11
    with pytest.raises(CaseError, match="robot.configuration: the URDF has 12 joint degrees"):
        parse_robot_case(raw)
    raw["robot"]["configuration"] = {"FL_knee": 0.3}
    with pytest.raises(CaseError, match=r"robot\.configuration\.FL_knee: no such joint"):
        parse_robot_case(raw)
    raw["robot"]["configuration"] = [0.0, 0.8, -1.5] * 4
    by_list = parse_robot_case(raw).robot.body
    raw["robot"]["configuration"] = dict(STAND)
    by_table = parse_robot_case(raw).robot.body
    np.testing.assert_allclose(by_list.com, by_table.com, atol=1e-15)
    raw["robot"]["stance"]["feet"] = ["FL_foot", "FR_foot", "toe"]
    with pytest.raises(CaseError, match=r"robot\.stance\.feet\[2\]: no frame 'toe'"):
        parse_robot_case(raw)


def test_relative_urdf_path(tmp_path):
    pytest.importorskip("pinocchio")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "box.urdf").write_text(
        "<robot name='box'><link name='base'><inertial><origin xyz='0.1 0 0'/>"
        "<mass value='3.0'/><inertia ixx='0.1' ixy='0' ixz='0' iyy='0.2' iyz='0' izz='0.25'/>"
        "</inertial></link></robot>"
    )
    raw = _raw()
    for key in ("mass", "com", "inertia"):
        raw["robot"].pop(key)
    raw["robot"]["urdf"] = "box.urdf"
    path = _write(tmp_path / "sub", raw)
    case = load_robot_case(path)
    assert case.robot.body.mass == 3.0
    np.testing.assert_allclose(case.robot.body.com, [0.1, 0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(np.diag(case.robot.body.inertia), [0.1, 0.2, 0.25], atol=1e-15)


# -- the command ---------------------------------------------------------------------------
def test_robot_command_says_when_the_feet_leave_the_ground(tmp_path, capfd):
    """A light robot and a fast vertical stroke: the summary names the lift-off, not a margin."""
    text = EXAMPLE.read_text()
    for old, new in (
        ("durations = [0.5, 1.0, 0.5]", "durations = [0.05, 0.1, 0.05]"),
        ("mass = 12.0 ", "mass = 0.5 "),
        ("beta = [0.0, 0.0, 0.0, 0.0]", "beta = [0.0, 6.0, -6.0, 0.0]"),
    ):
        assert old in text
        text = text.replace(old, new)
    case = tmp_path / "lift.toml"
    case.write_text(text)
    assert main_cli(["robot", str(case), "--out", str(tmp_path / "lift.csv")]) == 0
    line = capfd.readouterr().err
    assert "the feet leave the ground at t = " in line and "inf" not in line
    data = np.loadtxt(tmp_path / "lift.csv", delimiter=",", skiprows=1)
    normal = data[:, STANCE_COLUMNS.index("normal_force")]
    first = float(data[np.argmax(normal < 0), 0])
    assert f"t = {first:.3g} s" in line and f"{-normal.min():.3g} N" in line


def test_robot_command_csv_netcdf_figure(tmp_path):
    import xarray as xr

    out, fig = tmp_path / "r.csv", tmp_path / "r.png"
    assert main_cli(["robot", str(EXAMPLE), "--out", str(out), "--figure", str(fig)]) == 0
    header = out.read_text().splitlines()[0].split(",")
    feet = [f"foot{i}_f{a}" for i in range(4) for a in "xyz"]
    assert header == STANCE_COLUMNS + feet
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (401, 25) and fig.stat().st_size > 10_000
    # foot forces add up to the normal force column
    np.testing.assert_allclose(data[:, 15::3].sum(axis=1), data[:, 11], rtol=1e-9)
    nc = tmp_path / "r.nc"
    assert main_cli(["robot", str(EXAMPLE), "--out", str(nc)]) == 0
    with xr.open_dataset(nc) as ds:
        assert ds["margin"].attrs["units"] == "m" and ds["foot_force"].dims == (
            "time",
            "foot",
            "component",
        )
        assert ds.attrs["robot_mass"] == 12.0 and ds.attrs["mode"] == "stance"
        np.testing.assert_array_equal(ds["margin"].values, data[:, 9])
        np.testing.assert_allclose(
            ds["force_gravity"] + ds["force_inertia"], data[:, 1:4], atol=1e-12
        )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.csv", "r.nc", "r.png"]


def test_robot_command_bad_options(tmp_path, capsys):
    out = tmp_path / "r.txt"
    assert main_cli(["robot", str(EXAMPLE), "--out", str(out)]) == 2
    assert "--out: suffix must be one of .csv, .nc" in capsys.readouterr().err
    same = tmp_path / "r.gif"
    assert (
        main_cli(
            [
                "robot",
                str(EXAMPLE),
                "--out",
                str(tmp_path / "r.csv"),
                "--figure",
                str(same),
                "--animate",
                str(same),
            ]
        )
        == 2
    )
    assert "--animate: must not be the --figure file" in capsys.readouterr().err
    assert (
        main_cli(
            [
                "robot",
                str(EXAMPLE),
                "--out",
                str(tmp_path / "r.csv"),
                "--figure",
                str(tmp_path / "r.csv"),
            ]
        )
        == 2
    )
    assert "--figure: suffix must be one of" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_poses_file_errors(tmp_path):
    raw = _raw()
    raw["robot"]["simulation"] = {"mode": "prescribed", "poses": "poses.csv"}
    with pytest.raises(CaseError, match="robot.simulation.poses: pose file .* not found"):
        parse_robot_case(raw, base_dir=tmp_path)
    (tmp_path / "poses.csv").write_text("t,x,y,z,qw,qx,qy\n0,0,0,0,1,0,0\n")
    with pytest.raises(CaseError, match="robot.simulation.poses: poses.csv line 1: the header"):
        parse_robot_case(raw, base_dir=tmp_path)
    rows = "\n".join(f"{0.1 * i},0,0,0,1,0,0,0" for i in range(6))
    (tmp_path / "poses.csv").write_text("t,x,y,z,qw,qx,qy,qz\n" + rows + "\n")
    with pytest.raises(CaseError, match="must cover the trajectory, t from 0 to 2 s"):
        parse_robot_case(raw, base_dir=tmp_path)
    rows = "\n".join(f"{0.5 * i},0,0,0,{1 if i != 3 else 0},0,0,0" for i in range(6))
    (tmp_path / "poses.csv").write_text("t,x,y,z,qw,qx,qy,qz\n" + rows + "\n")
    with pytest.raises(CaseError, match="line 5: qw, qx, qy, qz must be a unit quaternion"):
        parse_robot_case(raw, base_dir=tmp_path)
    bad = copy.deepcopy(raw)
    bad["robot"]["simulation"]["yaw_rate"] = 1.0
    with pytest.raises(CaseError, match="robot.simulation.yaw_rate: give either poses"):
        parse_robot_case(bad, base_dir=tmp_path)


def _mode(tmp_path, simulation, samples=41):
    raw = _raw()
    raw["robot"]["simulation"] = simulation
    raw["trajectory"]["samples"] = samples
    return _write(tmp_path, raw)


def test_prescribed_command_and_pose_file(tmp_path):
    """Steady turning, and the same motion given as a pose file: the same loads (to the
    splines' accuracy), the columns of stance without the ground terms."""
    import xarray as xr

    from tailload.robot.prescribed import steady_motion

    steady = _mode(tmp_path, {"mode": "prescribed", "forward_speed": 0.6, "yaw_rate": 0.9})
    out = tmp_path / "steady.csv"
    assert main_cli(["robot", str(steady), "--out", str(out)]) == 0
    assert out.read_text().splitlines()[0].split(",") == STANCE_COLUMNS[:7]
    motion = steady_motion(0.6, 0.9, np.linspace(0.0, 2.0, 201), 9.81)
    rows = np.column_stack([motion.time, motion.position, motion.orientation])
    np.savetxt(
        tmp_path / "poses.csv", rows, delimiter=",", header="t,x,y,z,qw,qx,qy,qz", comments=""
    )
    posed = _mode(tmp_path, {"mode": "prescribed", "poses": "poses.csv"})
    nc = tmp_path / "posed.nc"
    assert main_cli(["robot", str(posed), "--out", str(nc)]) == 0
    a = np.loadtxt(out, delimiter=",", skiprows=1)
    with xr.open_dataset(nc) as ds:
        b = np.column_stack([ds["time"]] + [ds[c] for c in STANCE_COLUMNS[1:7]])
        assert ds.attrs["poses_file"] == "poses.csv"
        assert ds["robot_angular_velocity"].attrs["units"] == "rad/s"
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-6 * np.abs(a[:, 1:]).max())


def test_floating_command_columns(tmp_path):
    case = _mode(tmp_path, {"mode": "floating", "initial_angular_velocity": [0.0, 0.0, 0.1]}, 21)
    out = tmp_path / "fly.csv"
    assert main_cli(["robot", str(case), "--out", str(out)]) == 0
    header = out.read_text().splitlines()[0]
    assert header == "t,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz,fx,fy,fz,mx,my,mz"
    import xarray as xr

    nc = tmp_path / "fly.nc"
    assert main_cli(["robot", str(case), "--out", str(nc)]) == 0
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    with xr.open_dataset(nc) as ds:
        np.testing.assert_array_equal(ds["qw"].values, data[:, 4])
        assert ds["heading"].attrs["units"] == "rad" and ds.attrs["mode"] == "floating"
        # the initial spin about z (0.1 rad/s over 2 s) leaves it turned to the left
        assert ds["heading"].values[-1] > 0
        np.testing.assert_array_equal(ds.attrs["initial_angular_velocity"], [0.0, 0.0, 0.1])


def test_animation_with_the_outputs(tmp_path):
    out, gif = tmp_path / "s.csv", tmp_path / "s.gif"
    case = _mode(tmp_path, {"mode": "stance"}, 11)
    assert main_cli(["robot", str(case), "--out", str(out), "--animate", str(gif)]) == 0
    assert gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["case.toml", "s.csv", "s.gif"]
