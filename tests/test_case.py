"""Case files: the documented TOML shape, strict validation with named keys."""

import textwrap

import numpy as np
import pytest

from tailload.cases.tail_case import CaseError, case_table, dump_toml, load_case, parse_case

BASE = textwrap.dedent(
    """
    name = "M1"
    [tail]
    gravity = 9.81
    radius = 0.01
    blend = 0.01
    [[tail.segments]]
    length = 0.25
    mass = 1.125
    density = [1.0, 1.0]
    [[tail.segments]]
    length = 0.25
    mass = 1.125
    [[tail.bodies]]
    s = 0.5
    mass = 0.1
    inertia = [1e-5, 1e-5, 2e-5]
    [trajectory]
    durations = [2.5, 2.5]
    samples = 501
    [[trajectory.segments]]
    beta = [0.0, 3.14159, 0.0]
    gamma = [0.0, 0.0, 0.0]
    [[trajectory.segments]]
    curvature = [0.0, 6.28318, 0.0]
    plane = 0.0
    """
)


def write(tmp_path, text, name="case.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_issue_example_parses(tmp_path):
    case = load_case(write(tmp_path, BASE))
    assert case.name == "M1" and case.samples == 501
    assert case.tail.length == 0.5 and case.tail.bodies[0].inertia == (1e-5, 1e-5, 2e-5)
    np.testing.assert_allclose(case.trajectory.waypoints[1, :, 0], [0.0, 6.28318, 0.0])
    t = case.times()
    assert t[0] == 0.0 and t[-1] == 5.0 and t.shape == (501,)


def test_defaults(tmp_path):
    text = textwrap.dedent(
        """
        [[tail.segments]]
        length = 0.5
        mass = 2.25
        [trajectory]
        durations = [1.0]
        [[trajectory.segments]]
        beta = [0, 3]
        """
    )
    case = load_case(write(tmp_path, text, "plain.toml"))
    assert case.name == "plain" and case.samples == 501
    assert (case.tail.gravity, case.tail.radius, case.tail.blend) == (9.81, 0.01, 0.01)
    assert case.tail.segments[0].density == (1.0, 1.0)
    np.testing.assert_array_equal(case.trajectory.waypoints[0, :, 1], 0.0)


def test_round_trip(tmp_path):
    case = load_case(write(tmp_path, BASE))
    again = parse_case(__import__("tomllib").loads(dump_toml(case_table(case))))
    assert again.tail == case.tail and again.samples == case.samples
    np.testing.assert_array_equal(again.trajectory.waypoints, case.trajectory.waypoints)


BAD = [  # (text in BASE, its replacement, the message expected)
    ("samples = 501", "samples = 1", "trajectory.samples: must be >= 2"),
    ("samples = 501", "samples = 2.5", "trajectory.samples: must be an integer"),
    ("radius = 0.01", "radus = 0.01", r"tail.radus: unknown key \(did you mean 'radius'\?\)"),
    ('name = "M1"', 'name = "M1"\ncolour = 3', "colour: unknown key"),
    (
        "length = 0.25\nmass = 1.125\ndensity",
        "length = -0.25\nmass = 1.125\ndensity",
        r"tail.segments\[0\].length: must be > 0",
    ),
    (
        "length = 0.25\nmass = 1.125\ndensity",
        "length = 0.25\nmass = 0\ndensity",
        r"tail.segments\[0\].mass: must be > 0",
    ),
    (
        "length = 0.25\nmass = 1.125\ndensity",
        "length = nan\nmass = 1.125\ndensity",
        r"tail.segments\[0\].length: must be finite",
    ),
    (
        "length = 0.25\nmass = 1.125\ndensity",
        'length = "long"\nmass = 1.125\ndensity',
        r"tail.segments\[0\].length: must be a number, got string",
    ),
    ("gravity = 9.81", "gravity = inf", "tail.gravity: must be finite"),
    (
        "density = [1.0, 1.0]",
        "density = [-1.0, 1.0]",
        r"tail.segments\[0\].density\[0\]: must be >= 0",
    ),
    ("density = [1.0, 1.0]", "density = [1.0]", r"tail.segments\[0\].density: must have 2 values"),
    ("durations = [2.5, 2.5]", "durations = [2.5, 0.0]", r"trajectory.durations\[1\]: must be > 0"),
    ("durations = [2.5, 2.5]", "durations = [2.5, -1]", r"trajectory.durations\[1\]: must be > 0"),
    (
        "beta = [0.0, 3.14159, 0.0]",
        "beta = [0.0, 3.14159]",
        r"trajectory.segments\[0\].beta: need one value per span boundary \(3 for 2 spans\), got 2",
    ),
    ("plane = 0.0", "plane = 0.0\nbeta = [0, 0, 0]", r"trajectory.segments\[1\]: give either beta"),
    ("s = 0.5", "s = 0.6", r"tail.bodies\[0\].s: must lie on the tail"),
    ("s = 0.5", "s = -0.1", r"tail.bodies\[0\].s: must be >= 0"),
    ("samples = 501", "samples = 20000001", "trajectory.samples: must be <= 20,000,000"),
    (
        "beta = [0.0, 3.14159, 0.0]",
        "beta = [0.0, 1e4, 0.0]",
        r"trajectory.segments\[0\]: bends segment 0 by 2.5e\+03 rad",
    ),
    (
        "beta = [0.0, 3.14159, 0.0]",
        "beta = [0.0, 1e308, 0.0]",
        r"trajectory.segments\[0\].beta\[1\]: must be between -1e\+100 and 1e\+100",
    ),
    (
        "inertia = [1e-5, 1e-5, 2e-5]",
        "inertia = [1e-5, 2e-5]",
        r"tail.bodies\[0\].inertia: must have 3 values",
    ),
    (
        "gamma = [0.0, 0.0, 0.0]",
        "gamma = [0.0, true, 0.0]",
        r"trajectory.segments\[0\].gamma\[1\]: must be a number, got boolean",
    ),
]


@pytest.mark.parametrize("old, new, message", BAD)
def test_bad_values_name_the_key(tmp_path, old, new, message):
    assert old in BASE
    with pytest.raises(CaseError, match=message):
        load_case(write(tmp_path, BASE.replace(old, new, 1)))


def test_segment_count_mismatch(tmp_path):
    text = BASE.replace(
        "[[trajectory.segments]]\ncurvature = [0.0, 6.28318, 0.0]\nplane = 0.0\n", ""
    )
    with pytest.raises(
        CaseError, match=r"trajectory.segments: need one per tail segment \(2\), got 1"
    ):
        load_case(write(tmp_path, text))


def test_file_problems(tmp_path):
    with pytest.raises(CaseError, match="file not found"):
        load_case(tmp_path / "missing.toml")
    with pytest.raises(CaseError, match="is a directory"):
        load_case(tmp_path)
    with pytest.raises(CaseError, match="invalid TOML"):
        load_case(write(tmp_path, "[tail\nx = 1"))
    with pytest.raises(CaseError, match="trajectory: required key is missing"):
        load_case(write(tmp_path, "[[tail.segments]]\nlength = 1\nmass = 1\n"))
    with pytest.raises(CaseError, match="tail.segments: required key is missing"):
        load_case(write(tmp_path, "[trajectory]\ndurations = [1]\nsegments = []\n"))


def test_actuated_tables_are_validated_and_accepted(tmp_path):
    """`tailload run` reads actuated case files (docs/actuation.md) and checks their tables."""
    extra = "\n[material]\nyoungs_modulus = 200e9\ncore_radius = 0.002\n"
    case = load_case(write(tmp_path, BASE + extra))
    assert case.name == "M1"
    with pytest.raises(CaseError, match=r"material.youngs_modulus: must be a number, got string"):
        load_case(write(tmp_path, BASE + extra.replace("200e9", '"stiff"')))


def test_blend_rule_applies_where_the_density_jumps(tmp_path):
    """docs/conventions.md: w below half the shorter neighbour; no blend (and no rule) where continuous."""
    wide = BASE.replace("blend = 0.01", "blend = 0.2")
    assert load_case(write(tmp_path, wide)).tail.blend == 0.2  # uniform: nothing to blend
    jump = wide.replace("mass = 1.125\n[[tail.bodies]]", "mass = 2.0\n[[tail.bodies]]")
    with pytest.raises(CaseError, match=r"tail.blend: must be below half the shorter segment"):
        load_case(write(tmp_path, jump))
