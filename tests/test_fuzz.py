"""A seeded mutation fuzzer over every shipped input file (docs/guarantees.md, "Bad input").

Seeds: the example cases and sweeps (``examples/``), the paper's study cases
(``src/tailload/paper/studies/``) and the actuated example. Each mutant changes values
(huge, tiny, negative, NaN, infinite, strings, booleans, long arrays, deep nesting),
deletes, duplicates or renames keys (control and bidirectional characters too), swaps
types, moves tables, breaks derived expressions, or damages the bytes (byte-order mark,
truncation, NUL, deep brackets).

Every outcome must be one of

- rejected: a :class:`~tailload.cases.fields.CaseError` (exit status 2 on the command line)
  whose message is one printable line naming a key, no traceback, no output file;
- accepted: a case that computes, whose outputs are all finite and whose total loads are
  the sum of their gravitational and inertial parts.

Anything else (another exception, a numpy warning, a non-finite output) is a failure.
The quick tests run a few hundred mutants in-process and a few through the real command
line; ``-m slow`` runs thousands (``python -m pytest -m slow tests/test_fuzz.py -s`` prints
the outcome counts).
"""

from __future__ import annotations

import copy
import csv
import json
import math
import os
import random
import subprocess
import sys
import tomllib
import warnings
from collections import Counter
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from tailload.cases.actuated_case import parse_actuated_case
from tailload.cases.actuated_tables import ACTUATED_TABLES
from tailload.cases.fields import CaseError, parse_toml
from tailload.cases.tail_case import parse_case
from tailload.sweeps.design import (
    design_size,
    generate_design,
    parse_sweep,
    validate_design,
)

ROOT = Path(__file__).resolve().parents[1]
CASE_SEEDS = sorted((ROOT / "examples").glob("*.toml")) + sorted(
    (ROOT / "src/tailload/paper/studies").glob("*.toml")
)
SWEEP_SEEDS = sorted((ROOT / "examples/sweeps").glob("*.toml"))
ACTUATED_SEEDS = [p for p in CASE_SEEDS if "material" in p.read_text()]

# -- writing TOML (inline form: any nesting of tables and arrays) --------------------------


class Deep:
    """An array nested ``depth`` levels deep (written directly, never built as lists)."""

    def __init__(self, depth: int) -> None:
        self.depth = depth


def _toml_value(v: Any) -> str:
    if isinstance(v, Deep):
        return "[" * v.depth + "1.0" + "]" * v.depth
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v) if abs(v) < 10**4000 else "1" + "0" * 4000
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=True)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _toml_key(k: str) -> str:
    return json.dumps(k, ensure_ascii=True)


def dump(table: dict[str, Any]) -> str:
    """TOML text of a table, every value inline."""
    return "".join(f"{_toml_key(k)} = {_toml_value(v)}\n" for k, v in table.items())


# -- mutations -----------------------------------------------------------------------------
NUMBERS: list[Any] = [
    1e308,
    -1e308,
    1.7976931348623157e308,
    1e200,
    1e150,
    1e101,
    1e100,
    1e99,
    1e50,
    1e20,
    1e6,
    1e-6,
    1e-50,
    1e-99,
    1e-200,
    1e-300,
    5e-324,
    0,
    0.0,
    -0.0,
    -1,
    -1e-9,
    2,
    3,
    math.nan,
    math.inf,
    -math.inf,
    10**400,
    2**63 - 1,
    -(2**63),
    2**64,
    10**20,
]
OTHERS: list[Any] = [
    "x",
    "",
    "\u202e\x1b[31mred",
    "1.0",
    True,
    False,
    [],
    {},
    [1.0, 2.0],
    {"a": 1},
    [[1.0]],
    "a" * 3000,
]
KEYS = ["x", "lenght", "\x1b[2J\x1b[H", "\u202egnel", "a" * 3000, "", " ", "segments", "0"]
EXPRESSIONS = [
    "max(1, 2, {p})",
    "sqrt(4, {p})",
    "hypot(3, 4, {p})",
    "atan2(1, 1, {p})",
    "min({p})",
    "sqrt()",
    "-" * 3000 + "1",
    "1+" * 3000 + "1",
    "9" * 400,
    "(" * 300 + "1" + ")" * 300,
    "{p} ** 1000",
    "exp(1000)",
    "1 / 0",
    "log(-1)",
    "__import__('os')",
    "{p}.real",
    "unknown(1)",
    "{p} if 1 else 2",
    "[1, 2]",
    "'s'",
    "2 ** -2000",
    "10 ** 99 * {p}",
    "1e300 * 1e300",
    "0.5 - {p}",
    "abs(-{p})",
    "e" * 2000,
    "{p} + ".join([""] * 2) + "1",
]


def _paths(node: Any) -> list[tuple]:
    """Every path (tuple of keys/indices) of the tree, containers included (a long array
    contributes its first few entries)."""
    out: list[tuple] = []
    stack: list[tuple[Any, tuple]] = [(node, ())]
    while stack:
        item, prefix = stack.pop()
        if prefix:
            out.append(prefix)
        if isinstance(item, dict):
            stack.extend((v, prefix + (k,)) for k, v in item.items())
        elif isinstance(item, list):
            stack.extend((v, prefix + (i,)) for i, v in enumerate(item[:8]))
    return out


def _get(node: Any, path: tuple) -> Any:
    for k in path:
        node = node[k]
    return node


def mutate_table(table: dict[str, Any], rng: random.Random, n_ops: int) -> dict[str, Any]:
    """A copy of ``table`` with ``n_ops`` random mutations."""
    t = copy.deepcopy(table)
    for _ in range(n_ops):
        paths = _paths(t)
        if not paths:
            break
        path = rng.choice(paths)
        parent = _get(t, path[:-1])
        key = path[-1]
        old = parent[key]
        op = rng.random()
        if op < 0.30:  # a special number
            parent[key] = rng.choice(NUMBERS)
        elif op < 0.45 and isinstance(old, (int, float)) and not isinstance(old, bool):
            parent[key] = old * rng.choice([-1, 10, 1e3, 1e10, 1e50, 1e150, 1e-3, 1e-10, 1e-150])
        elif op < 0.55:  # another type
            parent[key] = rng.choice(OTHERS)
        elif op < 0.62:  # delete
            del parent[key]
        elif op < 0.68 and isinstance(parent, list):  # duplicate an element
            parent.insert(key, copy.deepcopy(old))
        elif op < 0.71 and isinstance(old, list):  # a long array
            parent[key] = (old or [1.0]) * rng.choice([100, 20_000])
        elif op < 0.74:  # deep nesting
            parent[key] = Deep(rng.choice([40, 1200]))
        elif op < 0.80 and isinstance(parent, dict):  # rename a key
            new = rng.choice(KEYS + list(parent))
            parent[new] = parent.pop(key)
        elif op < 0.86 and isinstance(parent, dict):  # a table moved elsewhere
            target = _get(t, rng.choice(paths)[:-1])
            if isinstance(target, dict) and target is not parent:
                target[rng.choice([str(key), "extra"])] = copy.deepcopy(old)
        elif op < 0.90:  # wrap or unwrap
            parent[key] = [old] if not isinstance(old, list) or not old else old[0]
        else:  # a derived expression (any string value in a sweep)
            p = rng.choice(["tail.segments.0.length", "trajectory.durations.0", "x"])
            parent[key] = rng.choice(EXPRESSIONS).replace("{p}", p)
    return t


def scale_numbers(table: dict[str, Any], rng: random.Random, n_ops: int) -> dict[str, Any]:
    """A copy of ``table`` with ``n_ops`` numbers scaled by up to 1e+-120: mostly valid
    files near the bounds, where overflow, underflow and numpy warnings would show."""
    t = copy.deepcopy(table)
    leaves = [
        p
        for p in _paths(t)
        if isinstance(_get(t, p), (int, float)) and not isinstance(_get(t, p), bool)
    ]
    for path in rng.sample(leaves, min(n_ops, len(leaves))):
        parent = _get(t, path[:-1])
        old = parent[path[-1]]
        if isinstance(old, int) and not isinstance(old, bool) and path[-1] != "gravity":
            parent[path[-1]] = rng.choice([old, old * 2, old * 1000, 0, 1, 2**31])
        else:
            factor = 10.0 ** rng.uniform(-120.0, 120.0)
            parent[path[-1]] = (old or 1.0) * factor * rng.choice([1, 1, 1, -1])
    return t


def mutate_bytes(text: str, rng: random.Random) -> bytes:
    """Damage the file itself."""
    data = text.encode()
    op = rng.randrange(6)
    if op == 0:
        return b"\xef\xbb\xbf" + data
    if op == 1:
        return data[: rng.randrange(len(data) + 1)]
    if op == 2:
        i = rng.randrange(len(data) + 1)
        return data[:i] + b"\x00" + data[i:]
    if op == 3:
        return data + b"\nx = " + b"[" * 1200 + b"]" * 1200 + b"\n"
    if op == 4:
        i = rng.randrange(len(data) + 1)
        return data[:i] + b"\xff\xfe" + data[i:]
    return data + b'\n"\xe2\x80\xae\x1b[31m" = 1\n'


def _inline_base(path: Path) -> dict[str, Any]:
    """A sweep table with its ``base = "file"`` read in, so mutations reach the base too."""
    raw = tomllib.loads(path.read_text())
    if isinstance(raw.get("base"), str):
        raw["base"] = tomllib.loads((path.parent / raw["base"]).read_text())
    return raw


def _shrink_sweep(raw: dict[str, Any]) -> dict[str, Any]:
    """Fewer samples and at most 16 sampled designs (a quick command line run)."""
    raw = copy.deepcopy(raw)
    raw["base"].setdefault("trajectory", {})["samples"] = 11
    if "size" in raw.get("design", {}):
        raw["design"]["size"] = min(raw["design"]["size"], 16)
    return raw


def _shrink_simulation(raw: dict[str, Any]) -> dict[str, Any]:
    """A tiny time span (two steps of 0.01 s per span, bends 100 times smaller) and few nodes."""
    raw = copy.deepcopy(raw)
    spans = len(raw["trajectory"]["durations"])
    raw["trajectory"]["durations"] = [0.02] * spans
    for seg in raw["trajectory"]["segments"]:
        for k in ("beta", "gamma", "curvature"):
            if k in seg:
                seg[k] = [0.01 * v for v in seg[k]]
    raw["trajectory"]["samples"] = 5
    raw["simulation"] = {**raw.get("simulation", {}), "time_step": 0.01, "nodes": 9}
    return raw


# -- outcomes ------------------------------------------------------------------------------
def check_message(message: str) -> None:
    """One printable line, of a sensible length, naming a key (``key: rule``)."""
    assert message and "\n" not in message and "\r" not in message, repr(message)
    assert message.isprintable(), repr(message)
    assert len(message) <= 2000, len(message)
    assert ": " in message, message


def _loads_consistent(table: np.ndarray, columns: list[str]) -> None:
    assert np.all(np.isfinite(table)), "non-finite output"
    col = {c: table[:, i] for i, c in enumerate(columns)}
    for q in ("fx", "fy", "fz", "mx", "my", "mz"):
        if q in col and f"{q}_grv" in col:
            total, parts = col[q], col[f"{q}_grv"] + col[f"{q}_inr"]
            scale = np.max(np.abs(col[f"{q}_grv"])) + np.max(np.abs(col[f"{q}_inr"])) + 1e-300
            assert np.max(np.abs(total - parts)) <= 1e-12 * scale, f"{q} != grv + inr"


def in_process(kind: str, data: bytes) -> str:
    """Parse and validate a mutant (and compute a few samples of an accepted case):
    ``"rejected"`` or ``"accepted"``; anything else raises."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a numpy warning would reach the terminal
        if True:
            try:
                raw = parse_toml(data, "mutant.toml")
                if kind == "sweep":
                    sweep = parse_sweep(raw, base_dir=ROOT / "examples/sweeps")
                    if design_size(sweep) > 2000:
                        return "accepted"
                    design = generate_design(sweep)
                    validate_design(design)
                    _solve_few(parse_case(design.table(design.n_cases - 1)))
                elif kind == "actuated" or any(k in raw for k in ACTUATED_TABLES):
                    actuated = parse_actuated_case(raw)
                    _solve_few(actuated.case)
                    _actuate_few(actuated)
                else:
                    _solve_few(parse_case(raw))
            except CaseError as exc:
                check_message(str(exc))
                return "rejected"
    return "accepted"


def _solve_few(case: Any) -> None:
    from tailload.results.solution import solve

    sol = solve(replace(case, samples=5))
    _loads_consistent(sol.table(), _series_columns())


def _series_columns() -> list[str]:
    names = ["t"]
    for part in ("", "_grv", "_inr"):
        names += [f"{q}{part}" for q in ("fx", "fy", "fz", "mx", "my", "mz")]
    return names


def _actuate_few(actuated: Any) -> None:
    from tailload.actuated.actuation import required_actuation

    case = actuated.case
    t = np.linspace(0.0, case.trajectory.duration, 4)
    req = required_actuation(
        case.tail,
        case.trajectory,
        t,
        material=actuated.material,
        actuation=actuated.actuation,
        servo=actuated.servo,
    )
    assert np.all(np.isfinite(req.table())), "non-finite actuation"


def mutants(seed: int, count: int) -> list[tuple[str, str, bytes]]:
    """``count`` mutants ``(kind, seed file name, bytes)`` of every seed file, seeded."""
    rng = random.Random(seed)
    seeds: list[tuple[str, Path, dict[str, Any]]] = []
    for p in CASE_SEEDS:
        kind = "actuated" if p in ACTUATED_SEEDS else "case"
        seeds.append((kind, p, tomllib.loads(p.read_text())))
    for p in SWEEP_SEEDS:
        seeds.append(("sweep", p, _shrink_sweep(_inline_base(p))))
    out = []
    for i in range(count):
        kind, path, table = seeds[i % len(seeds)]
        luck = rng.random()
        if luck < 0.1:
            data = mutate_bytes(dump(table), rng)
        elif luck < 0.4:
            data = dump(scale_numbers(table, rng, rng.choice([1, 1, 2, 3]))).encode()
        else:
            data = dump(mutate_table(table, rng, rng.choice([1, 1, 1, 2, 3]))).encode()
        out.append((kind, path.name, data))
    return out


def run_in_process(seed: int, count: int) -> Counter:
    """Outcome counts per (kind, outcome); raises listing the first failures."""
    outcomes: Counter = Counter()
    failures: list[str] = []
    for kind, name, data in mutants(seed, count):
        try:
            outcome = in_process(kind, data)
        except Exception as exc:  # noqa: BLE001 - a failure, reported with its input
            outcome = "failed"
            failures.append(
                f"{kind} mutant of {name} failed with {type(exc).__name__}: {exc}\n{data[:1500]!r}"
            )
        outcomes[(kind, outcome)] += 1
    print("\nin-process outcomes:", dict(sorted(outcomes.items())))
    assert not failures, f"{len(failures)} failures; first ones:\n" + "\n".join(failures[:5])
    return outcomes


def test_fuzz_in_process():
    outcomes = run_in_process(seed=1, count=300)
    # the fuzzer exercises both outcomes of every kind of file
    for kind in ("case", "actuated", "sweep"):
        assert outcomes[(kind, "rejected")] > 0 and outcomes[(kind, "accepted")] > 0, outcomes


@pytest.mark.slow
def test_fuzz_in_process_many():
    run_in_process(seed=2, count=5000)


# -- through the command line ---------------------------------------------------------------
def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    env["MPLBACKEND"] = "Agg"
    return env


def _large_sweep(data: bytes) -> bool:
    """A valid sweep of more than 64 cases (run in-process only: too long for the fuzzer)."""
    try:
        sweep = parse_sweep(parse_toml(data), base_dir=ROOT / "examples/sweeps")
    except CaseError:
        return False
    return design_size(sweep) > 64


def cli(command: str, data: bytes, tmp: Path) -> str:
    """Run one mutant through ``tailload COMMAND``: ``rejected`` or ``accepted`` (or
    ``not converged``, ``large``: see the notes)."""
    if command == "sweep" and _large_sweep(data):
        return "large"
    src = tmp / "mutant.toml"
    src.write_bytes(data)
    out = tmp / ("out.nc" if command == "sweep" else "out.csv")
    args = {
        "run": ["run", str(src), "--out", str(out)],
        "actuation": ["actuation", str(src), "--out", str(out)],
        "simulate": ["simulate", str(src), "--out", str(out)],
        "sweep": ["sweep", str(src), "--out", str(out), "--workers", "1"],
    }[command]
    proc = subprocess.run(
        [sys.executable, "-m", "tailload.cli", *args],
        capture_output=True,
        text=True,
        env=_env(),
        cwd=tmp,
        timeout=300,
    )
    err = proc.stderr
    assert "Traceback" not in err and "Warning" not in err, err[-3000:]
    if proc.returncode == 2:
        lines = err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("tailload: error: "), err[-3000:]
        check_message(lines[0][len("tailload: error: ") :])
        leftovers = [p.name for p in tmp.iterdir() if p.name != "mutant.toml"]
        assert not leftovers, leftovers
        return "rejected"
    if command == "simulate" and proc.returncode == 1 and "did not converge" in err:
        # a valid input the forward model cannot follow: one named line, no file
        assert len(err.strip().splitlines()) == 1 and not out.exists(), err[-3000:]
        return "not converged"
    assert proc.returncode == 0, f"exit {proc.returncode}: {err[-3000:]}"
    if out.suffix == ".csv":
        with out.open() as f:
            rows = list(csv.reader(f))
        columns, values = rows[0], np.array(rows[1:], dtype=float)
        _loads_consistent(values, columns)
    else:
        import xarray as xr

        with xr.open_dataset(out) as ds:
            for name, var in ds.data_vars.items():
                if var.dtype.kind != "f":
                    continue
                values = var.values
                if name.endswith("_range_pct"):  # NaN by definition when v(0) is ~0
                    values = values[~np.isnan(values)]
                assert np.all(np.isfinite(values)), f"{name} not finite"
    for p in tmp.iterdir():
        if p.name != "mutant.toml":
            p.unlink() if p.is_file() else None
    assert not list(tmp.glob("*.parts")), "parts left behind"
    return "accepted"


def cli_mutants(command: str, seed: int, count: int) -> list[bytes]:
    rng = random.Random(seed)
    if command == "sweep":
        tables = [_shrink_sweep(_inline_base(p)) for p in SWEEP_SEEDS]
    elif command == "simulate":
        tables = [_shrink_simulation(tomllib.loads(p.read_text())) for p in ACTUATED_SEEDS]
    elif command == "actuation":
        tables = [tomllib.loads(p.read_text()) for p in ACTUATED_SEEDS]
    else:
        tables = [tomllib.loads(p.read_text()) for p in CASE_SEEDS]
    out = []
    for i in range(count):
        table = tables[i % len(tables)]
        luck = rng.random()
        if i == 0:
            out.append(dump(table).encode())  # the seed itself is accepted
        elif luck < 0.15:
            out.append(mutate_bytes(dump(table), rng))
        elif luck < 0.45:
            out.append(dump(scale_numbers(table, rng, rng.choice([1, 2]))).encode())
        else:
            out.append(dump(mutate_table(table, rng, rng.choice([1, 1, 2]))).encode())
    return out


def run_cli(command: str, seed: int, count: int, tmp_path: Path) -> Counter:
    """Outcome counts; raises listing the first failures."""
    outcomes: Counter = Counter()
    failures: list[str] = []
    for i, data in enumerate(cli_mutants(command, seed, count)):
        tmp = tmp_path / f"{command}-{i}"
        tmp.mkdir()
        try:
            outcomes[cli(command, data, tmp)] += 1
        except (AssertionError, subprocess.TimeoutExpired) as exc:
            outcomes["failed"] += 1
            failures.append(f"{command} mutant {i}: {exc}\n{data[:1500]!r}")
    print(f"\n{command} outcomes:", dict(outcomes))
    assert not failures, f"{len(failures)} failures; first ones:\n" + "\n".join(failures[:3])
    return outcomes


@pytest.mark.parametrize("command", ["run", "actuation", "simulate", "sweep"])
def test_fuzz_cli(command, tmp_path):
    # a sweep starts worker processes: fewer of them in the quick run
    outcomes = run_cli(command, seed=3, count=2 if command == "sweep" else 4, tmp_path=tmp_path)
    assert outcomes["accepted"] >= 1, outcomes


@pytest.mark.slow
@pytest.mark.parametrize("command", ["run", "actuation", "simulate", "sweep"])
def test_fuzz_cli_many(command, tmp_path):
    run_cli(command, seed=4, count=60, tmp_path=tmp_path)
