"""Hostile input files: each class of mutated case, actuated-case and sweep file that
once produced wrong results, non-finite output, a traceback or an unbounded run is a
clean named error now (docs/guarantees.md, "Bad input")."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tomllib
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tailload.cases.actuated_case import load_actuated_case, parse_actuated_case
from tailload.cases.fields import CaseError
from tailload.cases.tail_case import load_case, parse_case
from tailload.cli import main_cli
from tailload.results.solution import solve
from tailload.sweeps.design import SweepError, generate_design, parse_sweep, validate_design
from tailload.sweeps.expressions import evaluate_expression

ROOT = Path(__file__).resolve().parents[1]
M4 = (ROOT / "examples/m4.toml").read_text()
ACTUATED = (ROOT / "examples/actuated_m1.toml").read_text()


def m4(**changes):
    """The m4 example's table with ``path -> value`` changes (dotted paths, list indices)."""
    raw = tomllib.loads(M4)
    for path, value in changes.items():
        node = raw
        keys = [int(k) if k.isdigit() else k for k in path.split("__")]
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return raw


def write(tmp_path: Path, text: str | bytes, name: str = "case.toml") -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return path


def one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("tailload: error: "), err
    assert "Traceback" not in err
    return lines[0]


SWEEP_LENGTHS = """
[base]
[[base.tail.segments]]
length = 0.5
mass = 2.25
[base.trajectory]
durations = [2.5, 2.5]
samples = 11
[[base.trajectory.segments]]
beta = [0.0, 3.0, 0.0]
[parameters]
"tail.segments.0.length" = [0.3, 0.4, 0.5]
"""


# -- 1. a derived expression cannot change another parameter ---------------------------
def test_extra_argument_does_not_overwrite_swept_values():
    """numpy's ufuncs take an extra argument as their output array: ``max(1, 2, L)`` wrote
    2 into every swept length while the results stayed labelled 0.3, 0.4, 0.5."""
    text = (
        SWEEP_LENGTHS
        + '[derived]\n"trajectory.segments.0.beta.1" = "max(1, 2, tail.segments.0.length)"\n'
    )
    design = generate_design(parse_sweep(tomllib.loads(text)))
    j = design.names.index("tail.segments.0.length")
    np.testing.assert_array_equal(design.values[:, j], [0.3, 0.4, 0.5])
    np.testing.assert_array_equal(
        design.values[:, design.names.index("trajectory.segments.0.beta.1")], [2.0, 2.0, 2.0]
    )
    for i, length in enumerate([0.3, 0.4, 0.5]):
        assert parse_case(design.table(i)).tail.segments[0].length == length


@pytest.mark.parametrize(
    "expression, message",
    [
        ("sqrt(4, tail.segments.0.length)", r"sqrt\(\) takes 1 argument, got 2"),
        ("hypot(3, 4, tail.segments.0.length)", r"hypot\(\) takes 2 arguments, got 3"),
        ("atan2(1, 1, tail.segments.0.length)", r"atan2\(\) takes 2 arguments, got 3"),
        ("exp()", r"exp\(\) takes 1 argument, got 0"),
        ("max(tail.segments.0.length)", r"max\(\) takes 2 or more arguments, got 1"),
    ],
)
def test_function_arity_is_checked_when_compiling(expression, message):
    text = SWEEP_LENGTHS + f'[derived]\n"trajectory.segments.0.beta.1" = "{expression}"\n'
    with pytest.raises(SweepError, match=r"derived.trajectory.segments.0.beta.1: " + message):
        parse_sweep(tomllib.loads(text))


def test_expression_never_writes_into_its_variables():
    length = np.array([0.3, 0.4, 0.5])
    for expression in ("max(1, 2, p.l)", "min(p.l, 0.4, 0.35)", "+p.l", "p.l", "abs(p.l)"):
        try:
            value = evaluate_expression(expression, {"p.l": length})
        except SweepError:
            continue
        np.testing.assert_array_equal(length, [0.3, 0.4, 0.5])
        assert not np.shares_memory(value, length)
    assert list(evaluate_expression("max(1, 2, p.l)", {"p.l": np.array([0.5, 3.0])})) == [2.0, 3.0]


# -- 3. loads that would overflow are refused, naming the key --------------------------
@pytest.mark.parametrize(
    "changes, key",
    [
        ({"tail__gravity": 1e308}, "tail.gravity"),
        ({"tail__segments__0__mass": 1e308}, r"tail.segments\[0\].mass"),
        ({"tail__radius": 1e200}, "tail.radius"),
        ({"trajectory__durations": [1e308, 1e308]}, r"trajectory.durations\[0\]"),
        (
            {"trajectory__segments__1__beta": [0.0, 1e300, 0.0]},
            r"trajectory.segments\[1\].beta\[1\]",
        ),
        # every value below the magnitude bound, but their products overflow
        ({"tail__gravity": 1e60, "tail__segments__0__mass": 1e50}, "tail.gravity"),
        ({"tail__segments__1__mass": 1e99, "tail__gravity": 1e9}, r"tail.segments\[1\].mass"),
        ({"trajectory__durations": [1e-80, 2.5]}, r"trajectory.durations\[0\]"),
        ({"tail__radius": 1e60}, "tail.radius"),
        (
            {"tail__segments__0__length": 1e-99, "tail__segments__0__mass": 1e5},
            r"tail.segments\[0\].length",
        ),
        ({"tail__segments__0__density": [1e-320, 1e-320]}, r"tail.segments\[0\].density"),
        (
            {"tail__bodies": [{"s": 0.5, "mass": 1e99}], "tail__gravity": 1e5},
            r"tail.bodies\[0\].mass",
        ),
        (
            {
                "tail__bodies": [{"s": 0.5, "mass": 1.0, "inertia": [1e99, 1e99, 1e99]}],
                "trajectory__durations": [1e-3, 2.5],
            },
            r"tail.bodies\[0\].inertia",
        ),
    ],
)
def test_overflowing_loads_are_refused_naming_the_key(changes, key):
    with pytest.raises(CaseError, match=rf"^{key}: "):
        parse_case(m4(**changes))


def test_gravity_1e308_on_the_command_line(tmp_path, capsys):
    """It wrote fx = -inf to the CSV and exited 0."""
    case = write(tmp_path, M4.replace("gravity = 9.81", "gravity = 1e308"))
    for out in (tmp_path / "o.csv", tmp_path / "o.nc"):
        assert main_cli(["run", str(case), "--out", str(out)]) == 2
        assert "tail.gravity" in one_line_error(capsys)
        assert not out.exists()


def test_mass_1e308_names_the_key(tmp_path, capsys):
    """It was reported as 'the motion is too fast' without the key."""
    case = write(tmp_path, M4.replace("mass = 1.125", "mass = 1e308", 1))
    assert main_cli(["run", str(case), "--out", str(tmp_path / "o.csv")]) == 2
    line = one_line_error(capsys)
    assert "tail.segments[0].mass" in line and "too fast" not in line


def _estimate(raw):
    from tailload.cases.tail_case import parse_case_estimated

    return parse_case_estimated(raw)


@pytest.mark.parametrize(
    "path",
    sorted((ROOT / "examples").glob("*.toml"))
    + sorted((ROOT / "src/tailload/paper/studies").glob("*.toml"))[:6],
)
def test_estimate_bounds_the_computed_loads(path):
    """The documented estimate is an upper bound of the loads the engine computes."""
    case, kin = _estimate(tomllib.loads(path.read_text()))
    sol = solve(replace(case, samples=201))
    table = sol.table()
    force = np.max(np.linalg.norm(table[:, 1:4], axis=1))
    moment = np.max(np.linalg.norm(table[:, 4:7], axis=1))
    assert force <= 10.0**kin.force.log and moment <= 10.0**kin.moment.log


@pytest.mark.parametrize(
    "changes",
    [
        {"tail__gravity": 1e95, "tail__segments__0__mass": 1e3, "tail__segments__1__mass": 1e3},
        {"trajectory__durations": [1e-30, 1e-30]},
        {
            "tail__segments__0__length": 1e-40,
            "tail__segments__1__length": 1e-40,
            "tail__blend": 0.0,
        },
        {"tail__radius": 1e40},
    ],
)
def test_accepted_extremes_compute_finite_loads_without_warnings(changes):
    """Just inside the bound the engine's results are finite, total = gravity + inertia."""
    case = parse_case(m4(**changes))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        table = solve(replace(case, samples=9)).table()
    assert np.all(np.isfinite(table))
    np.testing.assert_allclose(table[:, 1:7], table[:, 7:13] + table[:, 13:19], rtol=1e-12, atol=0)


def _actuated(**tables):
    raw = tomllib.loads(ACTUATED)
    for name, changes in tables.items():
        if name == "routing":
            for seg in raw["actuation"]["segments"]:
                seg["radius"] = changes
        else:
            raw[name].update(changes)
    return raw


@pytest.mark.parametrize(
    "tables, key",
    [
        (
            {"material": {"youngs_modulus": 1e100, "core_radius": 0.1}, "routing": 0.12},
            "material.youngs_modulus",
        ),
        ({"material": {"core_radius": 1e-90}, "routing": 1e-80}, "material.core_radius"),
        ({"servo": {"pulley_radius": 1e-120}}, "servo.pulley_radius"),
        (
            {"routing": 1e-120, "material": {"core_radius": 1e-121}},
            r"actuation.segments\[0\].radius",
        ),
    ],
)
def test_actuated_overflows_are_refused_naming_the_key(tables, key):
    with pytest.raises(CaseError, match=rf"^{key}: "):
        parse_actuated_case(_actuated(**tables))


@pytest.mark.parametrize(
    "tables",
    [{"servo": {"pulley_radius": 1e-95}}, {"material": {"youngs_modulus": 1e90}}],
)
def test_accepted_actuated_extremes_are_finite(tables):
    from tailload.actuated.actuation import required_actuation

    actuated = parse_actuated_case(_actuated(**tables))
    case = actuated.case
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        req = required_actuation(
            case.tail,
            case.trajectory,
            np.linspace(0.0, case.trajectory.duration, 5),
            material=actuated.material,
            actuation=actuated.actuation,
            servo=actuated.servo,
        )
    assert np.all(np.isfinite(req.table()))


# -- 4. counts are bounded ------------------------------------------------------------------
@pytest.mark.parametrize(
    "old, new, message",
    [
        (
            "count = 3\n",
            "count = 9223372036854775807\n",
            r"actuation.segments\[0\].count: must be an integer <= 360",
        ),
        (
            "count = 3\n",
            "count = 1e6\n",
            r"actuation.segments\[0\].count: must be an integer, got float",
        ),
        (
            "count = 3\n",
            "count = 1000000\n",
            r"actuation.segments\[0\].count: must be an integer <= 360",
        ),
        ("nodes = 51", "nodes = 1000000000", r"simulation.nodes: must be an integer <= 10,001"),
    ],
)
def test_counts_are_bounded(tmp_path, old, new, message):
    assert old in ACTUATED
    with pytest.raises(CaseError, match=message):
        load_actuated_case(write(tmp_path, ACTUATED.replace(old, new, 1)))


def test_count_limits_of_command_line_options():
    from tailload.cases.fields import COUNT_LIMITS, check_count

    for option in ("--points", "--nodes", "--s-points", "--workers", "--chunk"):
        low, high = COUNT_LIMITS[option]
        assert check_count(low, option) == low and check_count(high, option) == high
        for bad in (low - 1, high + 1, 2**63):
            with pytest.raises(CaseError, match=rf"^{option}: must be an integer"):
                check_count(bad, option)


def test_many_segments_bodies_spans_are_refused():
    with pytest.raises(CaseError, match=r"tail.segments: at most 100 entries"):
        parse_case(m4(tail__segments=[{"length": 0.1, "mass": 0.1}] * 101))
    with pytest.raises(CaseError, match=r"trajectory.durations: at most 10,000 spans"):
        parse_case(m4(trajectory__durations=[1.0] * 10_001))


# -- 6. no tracebacks -----------------------------------------------------------------------
@pytest.mark.parametrize(
    "text, message",
    [
        ('name = "x"\nbad = ' + "[" * 1200 + "]" * 1200 + "\n", "nested too deeply"),
        ('name = "x"\nbad = ' + "[" * 40 + "]" * 40 + "\n", "nested too deeply"),
        (
            M4.replace("mass = 1.125", "mass = 1" + "0" * 400, 1),
            r"tail.segments\[0\].mass: must be between",
        ),
        (M4.replace("radius = 0.01", "radius = 1e200"), "tail.radius: must be between"),
        (
            M4.replace("durations = [2.5, 2.5]", "durations = [1e308, 1e308]"),
            r"trajectory.durations\[0\]: must be between",
        ),
        (
            M4.replace("samples = 501", "samples = " + "9" * 400),
            "trajectory.samples: must be <= 20,000,000",
        ),
    ],
)
def test_former_tracebacks_are_named_errors(tmp_path, capsys, text, message):
    case = write(tmp_path, text)
    with pytest.raises(CaseError, match=message):
        load_case(case)
    assert main_cli(["run", str(case), "--out", str(tmp_path / "o.csv")]) == 2
    assert len(one_line_error(capsys)) < 400
    assert not (tmp_path / "o.csv").exists()


@pytest.mark.parametrize(
    "expression, message",
    [
        ("+".join(["tail.segments.0.length"] * 2000), "at most 1,000 characters"),
        ("-" * 999 + "1", "nested too deeply"),
        ("1" + "+1" * 400, "nested too deeply"),
        ("9" * 400, "out of range"),
        ("1e400", "out of range"),
        ("(" * 300 + "1" + ")" * 300, "not a valid expression|nested too deeply"),
        ("sqrt(" * 60 + "1" + ")" * 60, "nested too deeply"),
    ],
)
def test_expression_limits(expression, message):
    text = SWEEP_LENGTHS + f'[derived]\n"trajectory.segments.0.beta.1" = "{expression}"\n'
    with pytest.raises(SweepError, match=message):
        generate_design(parse_sweep(tomllib.loads(text)))


@pytest.mark.parametrize(
    "text", ["trajectory.durations=nan", "x=inf", "x=-inf", "x=1e400", "x=abc", "x", "=1"]
)
def test_at_values_are_parsed_cleanly(text):
    from tailload.sweeps.design import parse_assignment

    with pytest.raises(SweepError, match=r"^--at: "):
        parse_assignment(text)
    assert parse_assignment("tail.segments.0.length=0.6") == ("tail.segments.0.length", 0.6)


# -- 7. a design that would fail is refused before any work ---------------------------------
def test_overflowing_design_is_refused_before_any_work(tmp_path, capsys):
    text = SWEEP_LENGTHS.replace(
        '"tail.segments.0.length" = [0.3, 0.4, 0.5]',
        '"tail.segments.0.length" = [0.3, 0.4, 0.5]\n"tail.gravity" = [9.81, 1e60]\n'
        '"tail.segments.0.mass" = [2.25, 1e50]',
    )
    design = generate_design(parse_sweep(tomllib.loads(text)))
    with pytest.raises(SweepError, match=r"^design 3 \(.*\): tail.gravity: "):
        validate_design(design)
    sweep, out = write(tmp_path, text, "s.toml"), tmp_path / "out.nc"
    assert main_cli(["sweep", str(sweep), "--out", str(out), "--workers", "1"]) == 2
    assert "tail.gravity" in one_line_error(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]  # no out.nc, no out.nc.parts


# -- 6b. range values as typed ---------------------------------------------------------------
def test_range_values_are_the_decimals_a_user_types(tmp_path):
    text = SWEEP_LENGTHS.replace(
        "[0.3, 0.4, 0.5]", "{ start = 0.3, stop = 0.7, step = 0.1 }"
    ).replace("length = 0.5\nmass", "length = 0.5\nmass", 1)
    sweep = parse_sweep(tomllib.loads(text))
    assert sweep.parameters[0].values == (0.3, 0.4, 0.5, 0.6, 0.7)
    num = parse_sweep(tomllib.loads(text.replace("step = 0.1", "num = 5")))
    assert num.parameters[0].values == (0.3, 0.4, 0.5, 0.6, 0.7)
    small = parse_sweep(
        tomllib.loads(
            text.replace(
                "start = 0.3, stop = 0.7, step = 0.1", "start = 0.1, stop = 0.3, step = 0.05"
            )
        )
    )
    assert small.parameters[0].values == (0.1, 0.15, 0.2, 0.25, 0.3)
    from tailload.sweeps.execution import run_design

    design = generate_design(sweep)
    validate_design(design)
    ds = run_design(design, parts_dir=tmp_path / "p", workers=1)
    picked = ds.sel({"tail.segments.0.length": 0.6})
    assert float(picked["tail.segments.0.length"]) == 0.6
    # the case computed is the one labelled: L = 0.6 exactly
    assert parse_case(design.table(3)).tail.segments[0].length == 0.6


# -- 13. messages -------------------------------------------------------------------------
def test_control_and_bidi_characters_are_escaped(tmp_path, capsys):
    for text in (
        M4.replace("[tail]", '[tail]\n"\\u202e\\u001b[2Jevil" = 1'),
        M4.replace('name = "M4"', 'name = "M4\\u001b[31m"'),
    ):
        case = write(tmp_path, text.encode())
        assert main_cli(["run", str(case), "--out", str(tmp_path / "o.csv")]) == 2
        line = one_line_error(capsys)
        assert "\x1b" not in line and "\u202e" not in line and line.isprintable(), repr(line)
    sweep = write(tmp_path, SWEEP_LENGTHS + '"tail.\\u202e\\u0007x" = [1.0]\n', "s.toml")
    with pytest.raises(SweepError) as info:
        parse_sweep(tomllib.loads(sweep.read_text()))
    assert str(info.value).isprintable() and "\\u202e" in str(info.value)


def test_long_values_are_truncated_in_messages():
    text = (
        SWEEP_LENGTHS
        + '[derived]\n"trajectory.segments.0.beta.1" = ['
        + ", ".join(["1.0"] * 20000)
        + "]\n"
    )
    with pytest.raises(SweepError) as info:
        parse_sweep(tomllib.loads(text))
    assert len(str(info.value)) < 300, len(str(info.value))
    long_key = SWEEP_LENGTHS + '"tail.' + "x" * 100_000 + '" = [1.0]\n'
    with pytest.raises(SweepError) as info:
        parse_sweep(tomllib.loads(long_key))
    assert len(str(info.value)) < 400


def test_byte_order_mark_is_accepted(tmp_path):
    case = load_case(write(tmp_path, b"\xef\xbb\xbf" + M4.encode()))
    assert case.name == "M4"


# -- 14. input size and file kinds ----------------------------------------------------------
def test_oversized_and_special_files_are_refused(tmp_path, capsys):
    big = write(tmp_path, M4 + "#" * 10_000_001 + "\n", "big.toml")
    with pytest.raises(CaseError, match=r"big.toml: 10,.* bytes, more than the 10,000,000 bytes"):
        load_case(big)
    with pytest.raises(CaseError, match="is a directory"):
        load_case(tmp_path)
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    with pytest.raises(CaseError, match="not a regular file"):
        load_case(fifo)
    assert main_cli(["run", "/dev/zero", "--out", str(tmp_path / "o.csv")]) == 2
    assert "/dev/zero: not a regular file" in one_line_error(capsys)
    sweep = write(tmp_path, 'base = "/dev/zero"\n[parameters]\n"tail.radius" = [0.01]\n', "s.toml")
    assert main_cli(["sweep", str(sweep), "--out", str(tmp_path / "o.nc")]) == 2
    assert "base: /dev/zero: not a regular file" in one_line_error(capsys)


def test_dev_zero_in_a_subprocess_ends_quickly(tmp_path):
    """Reading /dev/zero used to run until memory ran out; now it is refused at once."""
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "tailload.cli",
            "run",
            "/dev/zero",
            "--out",
            str(tmp_path / "o.csv"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT / "src")},
    )
    assert proc.returncode == 2 and "not a regular file" in proc.stderr, proc.stderr
    assert math.isfinite(proc.returncode)


def test_routing_radius_beyond_the_bend_is_refused():
    """A cable routed 1.9e78 m from the core made the forward rod model divide by zero."""
    with pytest.raises(CaseError, match=r"^actuation.segments\[0\].radius: .* segment 0 bent"):
        parse_actuated_case(_actuated(routing=1.0))
    raw = _actuated()
    raw["actuation"]["segments"][1]["radius"] = 1.8501111772126073e78
    with pytest.raises(CaseError, match=r"^actuation.segments\[1\].radius: "):
        parse_actuated_case(raw)
    assert parse_actuated_case(_actuated(routing=0.1)).actuation.segments[0].radius == 0.1
