"""Sweep files: parsing, validation errors naming path and rule, designs, derived values."""

import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from tailload.cases.tail_case import parse_case
from tailload.sweeps.design import (
    SweepError,
    apply_values,
    evaluate_expression,
    generate_design,
    load_sweep,
    parse_sweep,
    validate_design,
)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

BASE = """
[base.tail]
[[base.tail.segments]]
length = 0.25
mass = 1.125
[[base.tail.segments]]
length = 0.25
mass = 1.125
[base.trajectory]
durations = [2.5, 2.5]
samples = 51
[[base.trajectory.segments]]
beta = [0.0, 6.0, 0.0]
[[base.trajectory.segments]]
beta = [0.0, -3.0, 0.0]
"""


def sweep_of(text: str, base: str = BASE):
    return parse_sweep(tomllib.loads(base + "\n" + text))


def error_of(text: str, base: str = BASE) -> str:
    with pytest.raises(SweepError) as info:
        design = generate_design(sweep_of(text, base))
        validate_design(design)
    return str(info.value)


# -- designs -----------------------------------------------------------------------------
def test_grid_is_the_cartesian_product_in_c_order():
    sw = sweep_of("""
[parameters]
"tail.segments.0.length" = [0.2, 0.25, 0.3]
"trajectory.durations.1" = {start = 1.0, stop = 2.0, step = 0.5}
""")
    d = generate_design(sw)
    assert d.dims == ("tail.segments.0.length", "trajectory.durations.1")
    assert d.shape == (3, 3) and d.n_cases == 9
    np.testing.assert_array_equal(d.values[:3], [[0.2, 1.0], [0.2, 1.5], [0.2, 2.0]])
    np.testing.assert_array_equal(d.values[:, 0].reshape(3, 3)[:, 0], [0.2, 0.25, 0.3])
    case = parse_case(d.table(5))
    assert case.tail.segments[0].length == 0.25 and case.trajectory.durations == (2.5, 2.0)


def test_dotted_keys_equal_quoted_paths():
    quoted = sweep_of('[parameters]\n"tail.segments.0.length" = [0.2, 0.3]')
    dotted = sweep_of("[parameters]\ntail.segments.0.length = [0.2, 0.3]")
    assert quoted.parameters == dotted.parameters


def test_ranges():
    sw = sweep_of("""
[parameters]
"tail.segments.0.length" = {start = 0.15, stop = 0.35, step = 0.05}
"tail.segments.0.mass" = {start = 2.0, stop = 1.0, num = 3}
""")
    assert sw.parameters[0].values == pytest.approx((0.15, 0.2, 0.25, 0.3, 0.35), abs=1e-15)
    assert sw.parameters[0].values[-1] == 0.35  # stop is reached exactly, not 0.35000000000000003
    assert sw.parameters[1].values == (2.0, 1.5, 1.0)


def test_zip_pairs_values():
    d = generate_design(
        sweep_of("""
[design]
method = "zip"
[parameters]
"tail.segments.0.length" = [0.2, 0.3]
"tail.segments.1.length" = [0.3, 0.2]
""")
    )
    assert d.dims == ("case",)
    np.testing.assert_array_equal(d.values, [[0.2, 0.3], [0.3, 0.2]])


def test_latin_hypercube_is_stratified_and_seeded():
    text = """
[design]
method = "lhs"
size = 40
seed = 7
[parameters]
"tail.segments.0.length" = {distribution = "uniform", low = 0.2, high = 0.3}
"trajectory.durations" = {distribution = "loguniform", low = 1.0, high = 4.0}
"""
    d = generate_design(sweep_of(text))
    assert d.values.shape == (40, 2)
    # one sample in each of the 40 equal-probability strata of every parameter
    strata_l = np.floor((d.values[:, 0] - 0.2) / 0.1 * 40).astype(int)
    strata_t = np.floor(np.log(d.values[:, 1]) / np.log(4.0) * 40).astype(int)
    assert sorted(strata_l) == list(range(40)) and sorted(strata_t) == list(range(40))
    np.testing.assert_array_equal(generate_design(sweep_of(text)).values, d.values)
    other = generate_design(sweep_of(text.replace("seed = 7", "seed = 8")))
    assert not np.array_equal(other.values, d.values)
    # a whole-array path sets every span
    assert parse_case(d.table(3)).trajectory.durations == (d.values[3, 1],) * 2


def test_random_distributions_have_their_moments():
    d = generate_design(
        sweep_of("""
[design]
method = "random"
size = 20000
seed = 1
[parameters]
"tail.segments.0.mass" = {distribution = "normal", mean = 1.0, std = 0.1}
"tail.segments.1.mass" = {distribution = "triangular", low = 0.5, mode = 1.0, high = 2.0}
"tail.segments.0.length" = [0.2, 0.3]
""")
    )
    n = d.n_cases
    assert d.values[:, 0].mean() == pytest.approx(1.0, abs=4 * 0.1 / math.sqrt(n))
    assert d.values[:, 0].std() == pytest.approx(0.1, rel=0.03)
    assert d.values[:, 1].mean() == pytest.approx((0.5 + 1.0 + 2.0) / 3, abs=0.01)
    assert d.values[:, 1].min() >= 0.5 and d.values[:, 1].max() <= 2.0
    assert set(np.unique(d.values[:, 2])) == {0.2, 0.3}
    assert np.mean(d.values[:, 2] == 0.2) == pytest.approx(0.5, abs=0.02)


def test_derived_parameters_keep_constraints():
    d = generate_design(
        sweep_of("""
[parameters]
"tail.segments.0.length" = [0.15, 0.2]
"tail.segments.0.mass" = [0.5, 1.0]
[derived]
"trajectory.segments.1.beta.1" = "pi / (2 * tail.segments.1.length)"
"tail.segments.1.length" = "0.5 - tail.segments.0.length"
"tail.segments.1.mass" = "2.25 - tail.segments.0.mass"
""")
    )
    # dependency order: segment 1 length before the curvature that uses it
    assert d.names[2:] == (
        "tail.segments.1.length",
        "trajectory.segments.1.beta.1",
        "tail.segments.1.mass",
    )
    for i in range(d.n_cases):
        c = parse_case(d.table(i))
        assert c.tail.length == pytest.approx(0.5) and c.tail.mass == pytest.approx(2.25)
        assert c.trajectory.waypoints[1, 1, 0] == pytest.approx(
            np.pi / (2 * c.tail.segments[1].length)
        )


def test_auxiliary_variables():
    d = generate_design(
        sweep_of("""
[parameters]
total = [0.4, 0.6]
split = {start = 0.25, stop = 0.75, step = 0.25}
[derived]
"tail.segments.0.length" = "total * split"
"tail.segments.1.length" = "total - tail.segments.0.length"
mass_per_length = "(tail.segments.0.mass + tail.segments.1.mass) / total"
""")
    )
    assert d.dims == ("total", "split") and d.shape == (2, 3)
    c = parse_case(d.table(5))  # total 0.6, split 0.75
    assert c.tail.segments[0].length == pytest.approx(0.45) and c.tail.length == pytest.approx(0.6)
    assert "total" not in d.table(5) and "mass_per_length" not in d.table(5)
    assert d.values[5, d.names.index("mass_per_length")] == pytest.approx(2.25 / 0.6)
    for bad, message in (
        ("pi = [1.0]", "'pi' is a constant or function"),
        ("tail = [1.0]", "names a table of the case"),
        ("__p0 = [1.0]", "auxiliary variable needs a name"),
    ):
        with pytest.raises(SweepError, match=message):
            sweep_of("[parameters]\n" + bad)


def test_derived_from_base_values_and_integer_keys():
    d = generate_design(
        sweep_of("""
[parameters]
"trajectory.samples" = [11, 21]
[derived]
"tail.segments.1.mass" = "2 * tail.segments.0.mass"
""")
    )
    c = parse_case(d.table(1))
    assert c.samples == 21 and isinstance(c.samples, int)
    assert c.tail.segments[1].mass == 2.25
    with pytest.raises(SweepError, match="trajectory.samples: must be an integer"):
        apply_values(
            sweep_of("[parameters]\n'tail.gravity' = [1.0]").base, ["trajectory.samples"], [2.5]
        )


def test_base_from_file_relative_to_sweep(tmp_path):
    sub = tmp_path / "sweeps"
    sub.mkdir()
    (tmp_path / "m4.toml").write_text((EXAMPLES / "m4.toml").read_text())
    (sub / "s.toml").write_text('base = "../m4.toml"\n[parameters]\n"tail.radius" = [0.01, 0.02]\n')
    sw = load_sweep(sub / "s.toml")
    assert sw.name == "s" and sw.base["tail"]["segments"][0]["length"] == 0.25
    (sub / "bad.toml").write_text('base = "missing.toml"\n[parameters]\n"tail.radius" = [0.01]\n')
    with pytest.raises(SweepError, match="base: .*missing.toml: file not found"):
        load_sweep(sub / "bad.toml")


def test_curvature_plane_base_keeps_its_form():
    base = BASE.replace("beta = [0.0, 6.0, 0.0]", "curvature = [0.0, 6.0, 0.0]")
    d = generate_design(
        sweep_of('[parameters]\n"trajectory.segments.0.plane" = [0.0, 1.5707963267948966]', base)
    )
    c = parse_case(d.table(1))
    np.testing.assert_allclose(c.trajectory.waypoints[0, 1], [0.0, 6.0], atol=1e-15)


def test_examples_parse():
    for path in sorted((EXAMPLES / "sweeps").glob("*.toml")):
        design = generate_design(load_sweep(path))
        validate_design(design)
        assert design.n_cases >= 5


# -- errors name the path and the rule -----------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            '[parameters]\n"tail.segments.0.lenght" = [0.2]',
            r"parameters.tail.segments.0.lenght: unknown parameter path: no key 'lenght' in tail.segments.0",
        ),
        (
            '[parameters]\n"tail.segments.2.length" = [0.2]',
            r"parameters.tail.segments.2.length: index 2 out of range: tail.segments has 2 entries",
        ),
        (
            '[parameters]\n"trajectory.durations.5" = [1.0]',
            r"trajectory.durations.5: index 5 out of range",
        ),
        ('[parameters]\n"tail.segments" = [0.2]', r"tail.segments: names an array of tables"),
        (
            '[parameters]\n"tail.segments.0.length" = []',
            r"tail.segments.0.length: empty value list",
        ),
        (  # an empty table is an empty specification, not a nested level to skip
            '[parameters]\n"tail.radius" = [0.01]\n"tail.segments.0.mass" = {}',
            r"^parameters.tail.segments.0.mass: empty parameter specification \(empty value list\)",
        ),
        (
            '[parameters]\n"tail.radius" = [0.01]\n[parameters.tail.segments.1.mass]\n',
            r"^parameters.tail.segments.1.mass: empty parameter specification",
        ),
        ("[parameters.theta]\n", r"^parameters.theta: empty parameter specification"),
        (
            '[parameters]\n"tail.segments.0.length" = {values = []}',
            r"^parameters.tail.segments.0.length: empty value list",
        ),
        (
            '[parameters]\n"tail.radius" = [0.01]\n[derived]\n"tail.blend" = {}',
            r"^derived.tail.blend: empty table",
        ),
        (
            '[parameters]\n"tail.radius" = [0.01]\n[derived.tail.segments.1.mass]\n',
            r"^derived.tail.segments.1.mass: empty table",
        ),
        (
            '[parameters]\n"tail.segments.0.length" = {start = 0.1, stop = 0.2, step = 0}',
            r"step: bad range",
        ),
        (
            '[parameters]\n"tail.segments.0.length" = {start = 0.3, stop = 0.2, step = 0.05}',
            r"tail.segments.0.length: bad range: step 0.05 moves away from stop",
        ),
        (
            '[parameters]\n"tail.segments.0.length" = {start = 0.1, stop = 0.2}',
            r"bad range: give exactly one",
        ),
        (
            '[design]\nmethod = "lhs"\nsize = 4\n[parameters]\n"tail.segments.0.length" = {distribution = "gauss", mean = 1}',
            r"tail.segments.0.length.distribution: unknown distribution 'gauss'",
        ),
        (
            '[parameters]\n"tail.segments.0.length" = {distribution = "uniform", low = 0.1, high = 0.2}',
            r"a distribution needs a sampled design",
        ),
        (
            '[design]\nmethod = "lhs"\n[parameters]\n"tail.radius" = [0.01]',
            r"design.size: required",
        ),
        (
            '[design]\nmethod = "cube"\n[parameters]\n"tail.radius" = [0.01]',
            r"design.method: must be one of",
        ),
        (
            '[parameters]\n"tail.radius" = [0.01]\n[derived]\n"tail.segments.1.length" = "0.5 - tail.segment.0.length"',
            r"derived.tail.segments.1.length: references unknown parameter 'tail.segment.0.length'",
        ),
        (
            '[parameters]\n"tail.radius" = [0.01]\n[derived]\n"tail.segments.1.length" = "0.5 - L1"',
            r"derived.tail.segments.1.length: references unknown parameter 'L1'",
        ),
        (
            '[parameters]\n"tail.radius" = [0.01]\n[derived]\n"tail.blend" = "tail.radius.__class__"',
            r"derived.tail.blend: references unknown parameter 'tail.radius.__class__'",
        ),
        (
            '[parameters]\n"tail.radius" = [0.01]\n[derived]\n"tail.blend" = "__import__(1)"',
            r"derived.tail.blend: unknown function '__import__'",
        ),
        (
            '[parameters]\n"tail.radius" = [0.01]\n[derived]\n"tail.segments.0.mass" = "tail.segments.1.mass"\n'
            '"tail.segments.1.mass" = "tail.segments.0.mass"',
            r"circular definition",
        ),
        (
            '[parameters]\n"tail.radius" = [0.01]\n[derived]\n"tail.radius" = "0.02"',
            r"also a swept parameter",
        ),
        (
            '[parameters]\n"tail.segments.0.length" = [0.2, 0.45]\n[derived]\n'
            '"tail.segments.1.length" = "0.5 - tail.segments.0.length"\n"tail.blend" = "0.03"',
            r"design 1 \(tail.segments.0.length=0.45, tail.segments.1.length=0.05, tail.blend=0.03\): "
            r"tail.blend: must be below half the shorter segment",
        ),
        (
            '[parameters]\n"tail.segments.0.mass" = [1.0, -1.0]',
            r"design 1 \(tail.segments.0.mass=-1\): tail.segments\[0\].mass",
        ),
        (
            '[parameters]\n"trajectory.durations.0" = [1.0, 0.0]',
            r"design 1 .*trajectory.durations\[0\]: must be > 0",
        ),
        (
            '[design]\nmethod = "zip"\n[parameters]\n"tail.radius" = [0.01, 0.02]\n"tail.blend" = [0.01]',
            r"zip design needs lists of equal length",
        ),
        ('[parameters]\n"tail.radius" = [0.01]\n[stuff]\n', r"stuff: unknown key"),
        (
            '[execution]\nworkers = 0\n[parameters]\n"tail.radius" = [0.01]',
            r"execution.workers: must be an integer >= 1",
        ),
        ("[derived]\n", r"parameters: required"),
    ],
)
def test_errors(text, message):
    text_of_error = error_of(text)
    assert re.search(message, text_of_error), text_of_error


def test_bad_base_is_named():
    with pytest.raises(SweepError, match=r"base.tail.segments\[0\].mass: required key is missing"):
        sweep_of('[parameters]\n"tail.radius" = [0.01]', BASE.replace("mass = 1.125\n", "", 1))
    with pytest.raises(SweepError, match="base: required"):
        parse_sweep({"parameters": {"tail.radius": [0.01]}})


# -- the expression evaluator --------------------------------------------------------------------
def test_evaluator_arithmetic():
    v = {"a.b": np.array([1.0, 4.0]), "c.d.0": 2.0}
    np.testing.assert_allclose(
        evaluate_expression("sqrt(a.b) * c.d.0 + 1e-3 - -1", v), [3.001, 5.001]
    )
    assert evaluate_expression("2 ** 3 % 5 // 1", {}) == 3.0
    assert evaluate_expression("max(1, 2) + min(3, 4) + hypot(3, 4) + atan2(0, 1)", {}) == 10.0
    assert evaluate_expression("pi / 2", {}) == pytest.approx(math.pi / 2)


@pytest.mark.parametrize(
    "expr",
    [
        "a.b if 1 else 2",
        "lambda: 1",
        "[1, 2]",
        "'text'",
        "a.b < 1",
        "(1).real",
        "open('x')",
        "x = 1",
        "1 and 2",
    ],
)
def test_evaluator_rejects_everything_else(expr):
    with pytest.raises(SweepError):
        evaluate_expression(expr, {"a.b": 1.0})


def test_evaluator_arithmetic_errors():
    with pytest.raises(SweepError, match="derived.x: arithmetic error"):
        evaluate_expression("1 / (a.b - 1)", {"a.b": 1.0}, where="derived.x")
    with pytest.raises(SweepError, match="not finite|arithmetic error"):
        evaluate_expression("log(0 * a.b)", {"a.b": 1.0})


# -- design size is bounded before anything is generated -------------------------------
def test_huge_grid_is_refused_before_generation():
    text = """
[parameters]
"tail.segments.0.mass" = {start = 0.5, stop = 1.5, num = 100000}
"tail.segments.1.mass" = {start = 0.5, stop = 1.5, num = 100000}
"""
    message = error_of(text)  # used to be a numpy _ArrayMemoryError traceback from meshgrid
    assert message.startswith("parameters: a grid design ([design] method = 'grid') of "), message
    assert "100,000 x 100,000 values (tail.segments.0.mass x tail.segments.1.mass)" in message
    assert "has 10,000,000,000 cases, more than the limit of 10,000,000 cases" in message


@pytest.mark.parametrize("method", ["lhs", "random"])
def test_huge_sample_is_refused(method):
    text = f"""
[design]
method = "{method}"
size = 10000001
[parameters]
"tail.segments.0.mass" = {{distribution = "uniform", low = 0.5, high = 1.5}}
"""
    message = error_of(text)
    assert message.startswith(
        f"design.size: a '{method}' design of 10,000,001 cases is more than the limit of "
        "10,000,000 cases (tailload.sweeps.design.MAX_CASES)"
    ), message


def test_range_longer_than_the_cap_is_refused():
    message = error_of('[parameters]\n"tail.radius" = {start = 0.01, stop = 0.02, num = 10000001}')
    assert message.startswith("parameters.tail.radius.num: bad range: 10,000,001 values"), message


def test_design_size_is_the_number_of_cases_and_the_cap_is_inclusive(monkeypatch):
    import tailload.sweeps.design as sweep_module
    from tailload.sweeps.design import design_size

    grid = '[parameters]\n"tail.radius" = [0.01, 0.011, 0.012]\n"tail.blend" = [0.01, 0.02, 0.03, 0.04]'
    zipped = '[design]\nmethod = "zip"\n' + grid.replace(", 0.04]", "]")
    lhs = (
        '[design]\nmethod = "lhs"\nsize = 12\nseed = 3\n[parameters]\n'
        '"tail.radius" = {distribution = "uniform", low = 0.005, high = 0.01}'
    )
    for text, n in ((grid, 12), (zipped, 3), (lhs, 12)):
        sw = sweep_of(text)
        assert design_size(sw) == n == generate_design(sw).n_cases
    monkeypatch.setattr(sweep_module, "MAX_CASES", 12)
    assert generate_design(sweep_of(grid)).n_cases == 12  # exactly at the limit: allowed
    with pytest.raises(SweepError, match=r"has 15 cases, more than the limit of 12 cases"):
        sweep_of(grid.replace("0.04]", "0.04, 0.05]"))
    with pytest.raises(SweepError, match=r"design.size: a 'lhs' design of 13 cases"):
        sweep_of(lhs.replace("size = 12", "size = 13"))
