"""Sweep files: a base case, parameters addressed by path, and the design they span.

A sweep file (TOML, see ``docs/sweeps.md``) names a base case (inline under
``[base]`` or ``base = "case.toml"`` relative to the sweep file), the parameters to
vary under ``[parameters]`` (each a list of values, a range, or a distribution),
derived parameters under ``[derived]`` (safe arithmetic of other parameters), how
they combine under ``[design]`` (``grid``, ``zip``, ``lhs`` or ``random``), and
optionally how to run under ``[execution]``.

Everything is checked here, before any computation: every path, every value list,
every expression, and every generated case (through :func:`tailload.cases.tail_case.parse_case`),
with errors that name the key and the rule, raised as :class:`SweepError`.

Parameters are addressed by their path in the case table, with ``.`` between keys
and zero-based indices into arrays: ``tail.segments.0.length``,
``trajectory.durations.1``, ``trajectory.segments.1.beta.1``. A path that names a
whole array of numbers (``trajectory.durations``) sets every element to the value.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from decimal import ROUND_FLOOR, Context, Decimal
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tailload.cases.fields import (
    COUNT_LIMITS,
    MAX_MAGNITUDE,
    check_name,
    integer,
    magnitude_rule,
    shown,
    shown_key,
)
from tailload.cases.tail_case import Case, CaseError, case_table, parse_case, read_case_table
from tailload.sweeps.errors import SweepError
from tailload.sweeps.expressions import (
    _CONSTANTS,
    _FUNCTIONS,
    compile_expression,
    evaluate_expression,
)
from tailload.sweeps.robot_metrics import keep_robot_table

__all__ = [
    "Parameter",
    "Derived",
    "Execution",
    "Sweep",
    "Design",
    "load_sweep",
    "parse_sweep",
    "generate_design",
    "latin_hypercube",
    "validate_design",
    "first_invalid",
    "describe_case",
    "apply_values",
    "TablePatcher",
    "parameter_unit",
    "is_auxiliary",
    "design_size",
    "DESIGN_METHODS",
    "MAX_CASES",
    "DISTRIBUTIONS",
    "parse_assignment",
]

DESIGN_METHODS = ("grid", "zip", "lhs", "random")

#: Longest parameter path [characters] (the longest path of a case has about 40).
MAX_PATH = 200

#: Most cases a sweep may have. The design alone holds ``MAX_CASES x parameters`` floats
#: (80 MB per parameter at the limit), and every case is validated before any work; larger
#: design spaces are sampled (``lhs``/``random``) or split into several sweeps.
MAX_CASES = 10_000_000

#: Distribution name -> required arguments (sampled designs only).
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "loguniform": ("low", "high"),
    "normal": ("mean", "std"),
    "lognormal": ("mu", "sigma"),
    "triangular": ("low", "mode", "high"),
}

_UNITS = {
    "length": "m",
    "mass": "kg",
    "s": "m",
    "radius": "m",
    "blend": "m",
    "gravity": "m s-2",
    "density": "1",
    "inertia": "kg m2",
    "durations": "s",
    "beta": "m-1",
    "gamma": "m-1",
    "curvature": "m-1",
    "plane": "rad",
    "samples": "1",
}

_LONG_NAMES = {
    "length": "segment length",
    "mass": "mass",
    "s": "body position (arc length)",
    "radius": "core radius",
    "blend": "density blend half-width",
    "gravity": "gravitational acceleration",
    "density": "relative linear density",
    "inertia": "body principal inertia",
    "durations": "span duration",
    "beta": "curvature beta (x-z plane) at a span boundary",
    "gamma": "curvature gamma (y-z plane) at a span boundary",
    "curvature": "bending magnitude at a span boundary",
    "plane": "bending-plane angle phi",
    "samples": "time samples",
}


# -- data types ----------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class Parameter:
    """One swept parameter.

    Parameters
    ----------
    path : str
        Its path in the case table, e.g. ``tail.segments.0.length``.
    values : tuple of float
        Explicit values (list or range form); empty for a distribution.
    distribution : str or None
        One of :data:`DISTRIBUTIONS` (sampled designs only).
    arguments : tuple of (str, float)
        The distribution's arguments, in SI units of the parameter.
    """

    path: str
    values: tuple[float, ...] = ()
    distribution: str | None = None
    arguments: tuple[tuple[str, float], ...] = ()

    def __post_init__(self) -> None:
        if (self.distribution is None) == (not self.values):
            raise SweepError(f"parameters.{self.path}: give either values or a distribution")
        if self.distribution is not None and self.distribution not in DISTRIBUTIONS:
            raise SweepError(
                f"parameters.{self.path}.distribution: unknown distribution "
                f"'{self.distribution}'; known: {', '.join(DISTRIBUTIONS)}"
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class Derived:
    """A parameter computed from others, e.g. ``"0.5 - tail.segments.0.length"``.

    Parameters
    ----------
    path : str
        Its path in the case table.
    expression : str
        Arithmetic of numbers, parameter paths, ``pi``, ``e`` and the functions
        of :data:`_FUNCTIONS`; see :func:`evaluate_expression`.
    """

    path: str
    expression: str


@dataclass(frozen=True, slots=True, kw_only=True)
class Execution:
    """How to run a sweep (the ``[execution]`` table; command-line options override).

    Parameters
    ----------
    scheduler : str or None
        Address of a Dask distributed scheduler; local processes when None.
    workers : int or None
        Local worker processes (default: all cores).
    chunk : int or None
        Cases per task (default: chosen from the size of the sweep).
    """

    scheduler: str | None = None
    workers: int | None = None
    chunk: int | None = None

    def __post_init__(self) -> None:
        for name in ("workers", "chunk"):
            v = getattr(self, name)
            if v is not None:
                try:
                    integer(v, f"execution.{name}", *COUNT_LIMITS[f"--{name}"])
                except CaseError as exc:
                    raise SweepError(str(exc)) from None
        if self.scheduler is not None and (
            not isinstance(self.scheduler, str) or not self.scheduler.strip()
        ):
            raise SweepError(
                f"execution.scheduler: must be a non-empty string, got {shown(self.scheduler)}"
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class Sweep:
    """A parsed, validated sweep file.

    Parameters
    ----------
    base : dict
        The complete base case table (defaults filled in), as :func:`parse_case` reads it.
    parameters : tuple of Parameter
        The swept parameters, in file order.
    derived : tuple of Derived
        Derived parameters, in evaluation order (dependencies first).
    method : str
        One of :data:`DESIGN_METHODS`.
    size : int or None
        Number of designs of a sampled (``lhs``/``random``) design.
    seed : int or None
        Seed of a sampled design.
    execution : Execution
        Execution settings from the file.
    name : str
        Label of the sweep.
    """

    base: dict[str, Any]
    parameters: tuple[Parameter, ...]
    derived: tuple[Derived, ...] = ()
    method: str = "grid"
    size: int | None = None
    seed: int | None = None
    execution: Execution = field(default_factory=Execution)
    name: str = "sweep"

    def __post_init__(self) -> None:
        if self.method not in DESIGN_METHODS:
            raise SweepError(
                f"design.method: must be one of {', '.join(DESIGN_METHODS)}, got '{self.method}'"
            )
        if not self.parameters:
            raise SweepError("parameters: a sweep needs at least one parameter")
        _check_size(self)


def design_size(sweep: Sweep) -> int:
    """Number of cases of a sweep, computed without generating them.

    ``grid``: the product of the value counts (exact, in Python integers);
    ``zip``: the length of the longest list; ``lhs``/``random``: ``design.size``.
    """
    if sweep.method == "grid":
        return math.prod(len(p.values) for p in sweep.parameters)
    if sweep.method == "zip":
        return max(len(p.values) for p in sweep.parameters)
    assert sweep.size is not None
    return int(sweep.size)


def _check_size(sweep: Sweep) -> None:
    """Refuse a design of more than :data:`MAX_CASES` cases before anything is allocated."""
    if sweep.method in ("lhs", "random") and sweep.size is None:
        raise SweepError(f"design.size: required for a '{sweep.method}' design")
    n = design_size(sweep)
    if n <= MAX_CASES:
        return
    limit = f"more than the limit of {MAX_CASES:,} cases (tailload.sweeps.design.MAX_CASES)"
    if sweep.method == "grid":
        counts = " x ".join(f"{len(p.values):,}" for p in sweep.parameters)
        paths = " x ".join(p.path for p in sweep.parameters)
        raise SweepError(
            f"parameters: a grid design ([design] method = 'grid') of {counts} values ({paths}) "
            f"has {n:,} cases, {limit}; give fewer values, split the sweep, or sample the space "
            f"([design] method = 'lhs', size = N)"
        )
    if sweep.method == "zip":
        raise SweepError(
            f"parameters: a zip design ([design] method = 'zip') of lists of {n:,} values has "
            f"{n:,} cases, {limit}; split the sweep"
        )
    raise SweepError(
        f"design.size: a '{sweep.method}' design of {n:,} cases is {limit}; "
        f"give a smaller size or split the sweep"
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class Design:
    """The cases of a sweep: one row of parameter values per case.

    Attributes
    ----------
    sweep : Sweep
        Where it came from.
    names : tuple of str
        Paths of the swept parameters, then the derived ones.
    values : ndarray, shape (n_cases, n_names)
        Values in SI units (see :func:`parameter_unit`); row ``i`` is case ``i``.
    dims : tuple of str
        Dimensions of the result: the swept paths for a grid, ``("case",)`` otherwise.
    shape : tuple of int
        Shape of the result over ``dims``; ``prod(shape) == n_cases`` (C order).
    """

    sweep: Sweep
    names: tuple[str, ...]
    values: NDArray[np.float64]
    dims: tuple[str, ...]
    shape: tuple[int, ...]

    @property
    def n_cases(self) -> int:
        """Number of cases."""
        return int(self.values.shape[0])

    @property
    def swept(self) -> tuple[str, ...]:
        """Paths of the swept (not derived) parameters."""
        return tuple(p.path for p in self.sweep.parameters)

    def coordinate(self, name: str) -> NDArray[np.float64]:
        """Values of a grid dimension ``name`` (a swept path) along its axis."""
        p = next(p for p in self.sweep.parameters if p.path == name)
        return np.asarray(p.values, dtype=float)

    def table(self, index: int) -> dict[str, Any]:
        """The case table of case ``index``."""
        table = apply_values(self.sweep.base, self.names, self.values[index])
        table["name"] = f"design-{index}"
        return table

    def describe(self, index: int) -> str:
        """``design 7 (path=value, ...)`` for messages."""
        return describe_case(self.names, self.values[index], index)

    def fingerprint(self) -> str:
        """A hash of the base case and every case's values (to match resumed runs)."""
        h = hashlib.sha256()
        h.update(json.dumps(self.sweep.base, sort_keys=True).encode())
        h.update(json.dumps(self.names).encode())
        h.update(json.dumps(list(self.dims)).encode())
        h.update(np.ascontiguousarray(self.values, dtype="<f8").tobytes())
        return h.hexdigest()


# -- reading ---------------------------------------------------------------------------
_TOP_KEYS = {"name", "base", "design", "parameters", "derived", "execution"}
_SPEC_KEYS = {"values", "start", "stop", "step", "num", "distribution"}


def load_sweep(path: str | Path) -> Sweep:
    """Read and validate a sweep file.

    Parameters
    ----------
    path : str or Path
        The TOML sweep file; a ``base = "..."`` path is relative to it.

    Returns
    -------
    Sweep

    Raises
    ------
    SweepError
        Naming the key and the rule (a ``CaseError``, a ``ValueError``).
    """
    p = Path(path)
    try:
        raw = read_case_table(p, "sweep file")
    except CaseError as exc:
        raise SweepError(str(exc)) from None
    try:
        return parse_sweep(raw, base_dir=p.parent, default_name=p.stem)
    except SweepError as exc:
        raise SweepError(f"{p.name}: {exc}") from None


def parse_sweep(
    raw: Mapping[str, Any], *, base_dir: str | Path = ".", default_name: str = "sweep"
) -> Sweep:
    """Build a :class:`Sweep` from a parsed TOML table (see :func:`load_sweep`)."""
    for key in raw:
        if key not in _TOP_KEYS:
            raise SweepError(
                f"{shown_key(key)}: unknown key; allowed: {', '.join(sorted(_TOP_KEYS))}"
            )
    try:
        name = check_name(raw.get("name", default_name), "name")
    except CaseError as exc:
        raise SweepError(str(exc)) from None
    base = _read_base(raw.get("base"), Path(base_dir))

    design = raw.get("design", {})
    if not isinstance(design, dict):
        raise SweepError("design: must be a table")
    for key in design:
        if key not in {"method", "size", "seed"}:
            raise SweepError(f"design.{shown_key(key)}: unknown key; allowed: method, seed, size")
    method = design.get("method", "grid")
    if method not in DESIGN_METHODS:
        raise SweepError(
            f"design.method: must be one of {', '.join(DESIGN_METHODS)}, got {shown(method)}"
        )
    size = design.get("size")
    seed = design.get("seed")
    if method in ("lhs", "random"):
        if size is None:
            raise SweepError(f"design.size: required for a '{method}' design")
        if isinstance(size, bool) or not isinstance(size, int) or size < 1:
            raise SweepError(f"design.size: must be an integer >= 1, got {shown(size)}")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
            raise SweepError(f"design.seed: must be an integer >= 0, got {shown(seed)}")
    else:
        for key in ("size", "seed"):
            if key in design:
                raise SweepError(
                    f"design.{key}: only for sampled designs (lhs, random), not '{method}'"
                )

    params_raw = raw.get("parameters")
    if params_raw is None:
        raise SweepError(
            "parameters: required table is missing (a sweep varies at least one parameter)"
        )
    if not isinstance(params_raw, dict):
        raise SweepError("parameters: must be a table of path = values")
    specs = _flatten_specs(params_raw, "")
    if not specs:
        raise SweepError("parameters: a sweep needs at least one parameter")
    parameters = []
    for path, spec in specs:
        _check_target(base, path, f"parameters.{path}")
        parameters.append(_parse_values(path, spec, method))

    derived_raw = raw.get("derived", {})
    if not isinstance(derived_raw, dict):
        raise SweepError('derived: must be a table of path = "expression"')
    derived = []
    for path, expr in _flatten_specs(
        derived_raw, "", leaf=lambda v: not isinstance(v, dict), section="derived"
    ):
        if not isinstance(expr, str):
            raise SweepError(
                f"derived.{path}: must be an expression in a string, got {shown(expr)}"
            )
        _check_target(base, path, f"derived.{path}")
        if path in {p.path for p in parameters}:
            raise SweepError(
                f"derived.{path}: is also a swept parameter; give it in one place only"
            )
        derived.append(Derived(path=path, expression=expr))
    swept = [p.path for p in parameters]
    if len(set(swept)) != len(swept):
        raise SweepError("parameters: a path is given twice")
    derived_sorted = _order_derived(derived, swept, base)

    exe_raw = raw.get("execution", {})
    if not isinstance(exe_raw, dict):
        raise SweepError("execution: must be a table")
    for key in exe_raw:
        if key not in {"scheduler", "workers", "chunk"}:
            raise SweepError(
                f"execution.{shown_key(key)}: unknown key; allowed: chunk, scheduler, workers"
            )
    execution = Execution(**exe_raw)
    return Sweep(
        base=base,
        parameters=tuple(parameters),
        derived=tuple(derived_sorted),
        method=method,
        size=size,
        seed=seed,
        execution=execution,
        name=name,
    )


def _read_base(value: Any, base_dir: Path) -> dict[str, Any]:
    if value is None:
        raise SweepError('base: required: an inline [base] case table or base = "case.toml"')
    if isinstance(value, str):
        path = base_dir / value
        try:
            raw = read_case_table(path)
        except CaseError as exc:
            raise SweepError(f"base: {exc}") from None
    elif isinstance(value, dict):
        raw = value
    else:
        raise SweepError("base: must be a case table or the path of a case file")
    try:
        case = parse_case(raw, default_name="base")
        where = (base_dir / value).parent if isinstance(value, str) else base_dir
        return keep_robot_table(raw, _complete_table(raw, case_table(case)), where)
    except CaseError as exc:
        raise SweepError(f"base.{exc}") from None


def _complete_table(raw: Mapping[str, Any], full: dict[str, Any]) -> dict[str, Any]:
    """The normalised table, but with curvature/plane segments kept as written."""
    out = _copy(full)
    raw_segs = raw.get("trajectory", {}).get("segments", [])
    for i, seg in enumerate(raw_segs):
        if "curvature" in seg:
            seg = _copy(seg)
            seg.setdefault("plane", 0.0)
            out["trajectory"]["segments"][i] = seg
    out.pop("name", None)
    return out


def _copy(value: Any) -> Any:
    """A fast deep copy of a TOML table (dicts, lists, scalars)."""
    if isinstance(value, dict):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy(v) for v in value]
    return value


def _flatten_specs(
    table: Mapping[str, Any],
    prefix: str,
    leaf: Callable[[Any], bool] | None = None,
    *,
    section: str = "parameters",
) -> list[tuple[str, Any]]:
    """Flatten nested tables (TOML dotted keys) into ``(path, spec)`` pairs.

    An empty table is never a nested level (it would silently vanish): it is an
    error naming ``section.path``.
    """
    if leaf is None:

        def leaf(v: Any) -> bool:
            return not isinstance(v, dict) or bool(_SPEC_KEYS & set(v))

    out: list[tuple[str, Any]] = []
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else str(key)
        if len(path) > MAX_PATH:
            raise SweepError(
                f"{section}.{shown_key(path)}: a parameter path has at most {MAX_PATH} "
                f"characters, got {len(path):,}"
            )
        if isinstance(value, dict) and not value:
            if section == "derived":
                raise SweepError(
                    f'derived.{path}: empty table; give an expression, e.g. {path} = "0.5 - ..."'
                )
            raise SweepError(
                f"parameters.{path}: empty parameter specification (empty value list); give a "
                "list of values, a range {start, stop, step or num} or a distribution"
            )
        if leaf(value):
            out.append((path, value))
        else:
            out.extend(_flatten_specs(value, path, leaf, section=section))
    return out


def is_auxiliary(path: str) -> bool:
    """A name without dots (``theta``, ``split``) is an auxiliary variable, not a case key."""
    return "." not in path


def _check_target(base: Mapping[str, Any], path: str, where: str) -> None:
    """A parameter is a case path holding numbers, or an auxiliary variable name."""
    if is_auxiliary(path):
        if not re.fullmatch(r"[A-Za-z_]\w*", path) or path.startswith("__"):
            raise SweepError(f"{where}: an auxiliary variable needs a name like theta or split_1")
        if path in base:
            raise SweepError(
                f"{where}: names a table of the case; give a path such as {path}.segments.0.length"
            )
        if path in _CONSTANTS or path in _FUNCTIONS:
            raise SweepError(
                f"{where}: '{path}' is a constant or function of expressions; choose another name"
            )
        return
    _resolve(base, path, where)


def _resolve(table: Mapping[str, Any], path: str, where: str) -> tuple[list[str | int], Any]:
    """Walk ``path`` in ``table``: the key list and the value found (a number or numbers)."""
    keys: list[str | int] = []
    node: Any = table
    walked = ""
    for part in path.split("."):
        here = walked or "the case"
        if isinstance(node, dict):
            if part not in node:
                allowed = ", ".join(sorted(node))
                raise SweepError(
                    f"{where}: unknown parameter path: no key '{part}' in {here}; allowed: {allowed}"
                )
            keys.append(part)
            node = node[part]
        elif isinstance(node, list):
            if not re.fullmatch(r"\d+", part):
                raise SweepError(
                    f"{where}: {here} is an array; '{part}' must be an index 0..{len(node) - 1}"
                )
            idx = int(part)
            if idx >= len(node):
                raise SweepError(
                    f"{where}: index {idx} out of range: {here} has {len(node)} entries (0..{len(node) - 1})"
                )
            keys.append(idx)
            node = node[idx]
        else:
            raise SweepError(
                f"{where}: unknown parameter path: {here} is a number, it has no '{part}'"
            )
        walked = f"{walked}.{part}" if walked else part
    if isinstance(node, dict):
        raise SweepError(
            f"{where}: names a table, not a number; add a key, e.g. {path}.{next(iter(node), '?')}"
        )
    if isinstance(node, list):
        if not node or not all(_is_number(v) for v in node):
            raise SweepError(
                f"{where}: names an array of tables, not a number; add an index, e.g. {path}.0"
            )
    elif not _is_number(node):
        raise SweepError(f"{where}: names a {type(node).__name__} value, not a number")
    return keys, node


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _number(v: Any, key: str) -> float:
    if not _is_number(v):
        raise SweepError(f"{key}: must be a number, got {shown(v)}")
    if isinstance(v, float) and not math.isfinite(v):
        raise SweepError(f"{key}: must be finite, got {v}")
    if abs(v) > MAX_MAGNITUDE:
        raise SweepError(f"{key}: {magnitude_rule()}, got {shown(v)}")
    return float(v)


def _parse_values(path: str, spec: Any, method: str) -> Parameter:
    key = f"parameters.{path}"
    if isinstance(spec, list):
        if not spec:
            raise SweepError(f"{key}: empty value list; give at least one value")
        return Parameter(
            path=path, values=tuple(_number(v, f"{key}[{i}]") for i, v in enumerate(spec))
        )
    if not isinstance(spec, dict):
        raise SweepError(
            f"{key}: must be a list of values, a range table or a distribution table, got {shown(spec)}"
        )
    if "distribution" in spec:
        dist = spec["distribution"]
        if not isinstance(dist, str) or dist not in DISTRIBUTIONS:
            raise SweepError(
                f"{key}.distribution: unknown distribution {shown(dist)}; known: {', '.join(DISTRIBUTIONS)}"
            )
        if method not in ("lhs", "random"):
            raise SweepError(
                f"{key}: a distribution needs a sampled design (design.method = 'lhs' or 'random'), "
                f"not '{method}'"
            )
        need = DISTRIBUTIONS[dist]
        for k in spec:
            if k != "distribution" and k not in need:
                raise SweepError(f"{key}.{k}: unknown key for '{dist}'; needs: {', '.join(need)}")
        args = {}
        for k in need:
            if k not in spec:
                raise SweepError(f"{key}.{k}: required for a '{dist}' distribution")
            args[k] = _number(spec[k], f"{key}.{k}")
        _check_distribution(key, dist, args)
        return Parameter(path=path, distribution=dist, arguments=tuple(args.items()))
    if "values" in spec:
        if set(spec) != {"values"}:
            raise SweepError(f"{key}: give values alone, got keys {', '.join(sorted(spec))}")
        return _parse_values(path, spec["values"], method)
    for k in spec:
        if k not in {"start", "stop", "step", "num"}:
            raise SweepError(f"{key}.{k}: unknown key; a range has start, stop and step (or num)")
    for k in ("start", "stop"):
        if k not in spec:
            raise SweepError(f"{key}.{k}: required for a range")
    start, stop = _number(spec["start"], f"{key}.start"), _number(spec["stop"], f"{key}.stop")
    if ("step" in spec) == ("num" in spec):
        raise SweepError(f"{key}: bad range: give exactly one of step or num")
    if "num" in spec:
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise SweepError(f"{key}.num: bad range: must be an integer >= 1, got {shown(num)}")
        if num > MAX_CASES:
            raise SweepError(
                f"{key}.num: bad range: {num:,} values, more than the limit of {MAX_CASES:,} "
                "cases (tailload.sweeps.design.MAX_CASES)"
            )
        values = _decimal_range(spec["start"], spec["stop"], num=num)
    else:
        step = _number(spec["step"], f"{key}.step")
        if step == 0:
            raise SweepError(f"{key}.step: bad range: step must not be 0")
        count = _DECIMAL.divide(_decimal(stop) - _decimal(start), _decimal(step))
        if count < Decimal("-1e-9"):
            raise SweepError(
                f"{key}: bad range: step {step:g} moves away from stop {stop:g} (start {start:g})"
            )
        n = int((count + Decimal("1e-9")).to_integral_value(rounding=ROUND_FLOOR)) + 1
        if n > MAX_CASES:
            raise SweepError(
                f"{key}: bad range: {n:,} values, more than the limit of {MAX_CASES:,} cases "
                "(tailload.sweeps.design.MAX_CASES)"
            )
        values = _decimal_range(spec["start"], spec["stop"], step=spec["step"], n=n)
    return Parameter(path=path, values=tuple(float(v) for v in values))


_DECIMAL = Context(prec=60, Emin=-999_999, Emax=999_999)


def _decimal(value: float | int) -> Decimal:
    """The decimal a user typed: ``repr`` of a float is its shortest round-trip form."""
    return Decimal(repr(value) if isinstance(value, float) else int(value))


def _decimal_range(
    start: float | int,
    stop: float | int,
    *,
    step: float | int | None = None,
    n: int | None = None,
    num: int | None = None,
) -> list[float]:
    """The values of a range computed in decimal arithmetic, then rounded once to float.

    ``start + i step`` (``i < n``), or ``num`` values evenly from ``start`` to ``stop``:
    with ``start = 0.3, stop = 0.7, step = 0.1`` the values are the floats nearest to 0.3,
    0.4, 0.5, 0.6 and 0.7, exactly what a user would type (no ``0.6000000000000001``), so
    that results can be selected by them. A last value within 1e-9 steps of ``stop`` is
    ``stop``.
    """
    d0, d1 = _decimal(start), _decimal(stop)
    if num is not None:
        if num == 1:
            return [float(d0)]
        delta = _DECIMAL.divide(d1 - d0, Decimal(num - 1))
        out = [float(_DECIMAL.add(d0, _DECIMAL.multiply(delta, Decimal(i)))) for i in range(num)]
        out[-1] = float(d1)
        return out
    assert step is not None and n is not None
    ds = _decimal(step)
    out = [float(_DECIMAL.add(d0, _DECIMAL.multiply(ds, Decimal(i)))) for i in range(n)]
    last = _DECIMAL.add(d0, _DECIMAL.multiply(ds, Decimal(n - 1)))
    if abs(last - d1) <= Decimal("1e-9") * abs(ds):
        out[-1] = float(d1)
    return out


def _check_distribution(key: str, dist: str, a: Mapping[str, float]) -> None:
    if dist in ("uniform", "loguniform") and not a["low"] < a["high"]:
        raise SweepError(f"{key}: low must be < high, got {a['low']:g} and {a['high']:g}")
    if dist == "loguniform" and not a["low"] > 0:
        raise SweepError(f"{key}.low: must be > 0 for a loguniform distribution, got {a['low']:g}")
    if dist == "normal" and not a["std"] > 0:
        raise SweepError(f"{key}.std: must be > 0, got {a['std']:g}")
    if dist == "lognormal" and not a["sigma"] > 0:
        raise SweepError(f"{key}.sigma: must be > 0, got {a['sigma']:g}")
    if dist == "triangular" and not (a["low"] <= a["mode"] <= a["high"] and a["low"] < a["high"]):
        raise SweepError(f"{key}: need low <= mode <= high and low < high")


def _order_derived(
    derived: Sequence[Derived], swept: Sequence[str], base: Mapping[str, Any]
) -> list[Derived]:
    """Check every reference and sort derived parameters so dependencies come first."""
    by_path = {d.path: d for d in derived}
    deps: dict[str, set[str]] = {}
    for d in derived:
        where = f"derived.{d.path}"
        _, names = compile_expression(d.expression, where)
        refs = set(names.values())
        for ref in refs:
            if ref in swept or ref in by_path:
                continue
            if is_auxiliary(ref):
                raise SweepError(
                    f"{where}: references unknown parameter '{ref}' (not swept, derived or in the base case)"
                )
            try:
                _, value = _resolve(base, ref, where)
            except SweepError:
                raise SweepError(
                    f"{where}: references unknown parameter '{ref}' (not swept, derived or in the base case)"
                ) from None
            if isinstance(value, list):
                raise SweepError(f"{where}: '{ref}' is an array; reference one entry, e.g. {ref}.0")
        deps[d.path] = {r for r in refs if r in by_path}
    order: list[Derived] = []
    state: dict[str, int] = {}

    def visit(path: str, chain: list[str]) -> None:
        if state.get(path) == 2:
            return
        if state.get(path) == 1:
            raise SweepError(f"derived.{path}: circular definition: {' -> '.join(chain + [path])}")
        state[path] = 1
        for dep in sorted(deps[path]):
            visit(dep, chain + [path])
        state[path] = 2
        order.append(by_path[path])

    for d in derived:
        visit(d.path, [])
    return order


# -- designs ------------------------------------------------------------------------------
def generate_design(sweep: Sweep) -> Design:
    """All cases of a sweep: the swept values combined by ``sweep.method``, then derived.

    Parameters
    ----------
    sweep : Sweep
        A parsed sweep.

    Returns
    -------
    Design
        ``grid``: the Cartesian product in C order, dims = swept paths;
        ``zip``: the i-th value of every list, dim ``case``;
        ``lhs``: a Latin hypercube of ``size`` designs (:func:`latin_hypercube`, seeded);
        ``random``: ``size`` independent draws (numpy default_rng, seeded).
        A list parameter in a sampled design picks its values with equal probability.
    """
    params = sweep.parameters
    paths = tuple(p.path for p in params)
    _check_size(sweep)  # before meshgrid or sampling allocates anything
    if sweep.method == "grid":
        axes = [np.asarray(p.values, dtype=float) for p in params]
        mesh = np.meshgrid(*axes, indexing="ij")
        values = np.stack([m.ravel() for m in mesh], axis=1)
        dims, shape = paths, tuple(len(a) for a in axes)
    elif sweep.method == "zip":
        lengths = {p.path: len(p.values) for p in params}
        if len(set(lengths.values())) != 1:
            listing = ", ".join(f"{k} has {v}" for k, v in lengths.items())
            raise SweepError(f"parameters: a zip design needs lists of equal length; {listing}")
        values = np.stack([np.asarray(p.values, dtype=float) for p in params], axis=1)
        dims, shape = ("case",), (values.shape[0],)
    else:
        assert sweep.size is not None
        n = sweep.size
        if sweep.method == "lhs":
            unit = latin_hypercube(n, len(params), sweep.seed)
        else:
            unit = np.random.default_rng(sweep.seed).random((n, len(params)))
        values = np.stack([_transform(p, unit[:, j]) for j, p in enumerate(params)], axis=1)
        dims, shape = ("case",), (n,)
    names = paths + tuple(d.path for d in sweep.derived)
    if sweep.derived:
        values = _add_derived(sweep, paths, values)
    return Design(sweep=sweep, names=names, values=values, dims=dims, shape=shape)


def latin_hypercube(n: int, d: int, seed: int | None) -> NDArray[np.float64]:
    """``scipy.stats.qmc.LatinHypercube(d=d, seed=numpy.random.default_rng(seed)).random(n)``.

    The same numbers (scrambled, strength 1, no optimisation: SciPy's generator is a child
    spawned from the seeded one; a uniform draw in every cell, then one shuffle of the cell
    indices per dimension), without importing ``scipy.stats`` (about 0.6 s);
    ``tests/test_sweep_kernel.py`` compares the two.

    Parameters
    ----------
    n : int
        Number of designs.
    d : int
        Number of dimensions.
    seed : int or None
        Seed of ``numpy.random.default_rng``.

    Returns
    -------
    ndarray, shape (n, d)
        Points in ``[0, 1)^d``, one in each of the ``n`` strata of every dimension.
    """
    bits = np.random.default_rng(seed).bit_generator
    seeds = bits.seed_seq
    assert isinstance(seeds, np.random.SeedSequence)  # what default_rng makes
    rng = np.random.Generator(type(bits)(seeds.spawn(1)[0]))
    samples = rng.uniform(size=(n, d))
    perms = np.tile(np.arange(1, n + 1), (d, 1))
    for i in range(d):
        rng.shuffle(perms[i, :])
    return np.asarray((perms.T - samples) / n, dtype=np.float64)


def _transform(p: Parameter, u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Map uniforms in [0, 1) to the parameter's distribution (inverse CDF)."""
    if p.distribution is None:
        choices = np.asarray(p.values, dtype=float)
        return choices[np.minimum((u * len(choices)).astype(int), len(choices) - 1)]
    a = dict(p.arguments)
    if p.distribution == "uniform":
        return a["low"] + (a["high"] - a["low"]) * u
    if p.distribution == "loguniform":
        return np.exp(np.log(a["low"]) + (np.log(a["high"]) - np.log(a["low"])) * u)
    from scipy import stats  # only here: importing it takes a fraction of a second

    # keep u strictly inside (0, 1) for the unbounded distributions
    u = np.clip(u, 1e-12, 1.0 - 1e-12)
    if p.distribution == "normal":
        return np.asarray(stats.norm.ppf(u, loc=a["mean"], scale=a["std"]))
    if p.distribution == "lognormal":
        return np.asarray(np.exp(stats.norm.ppf(u, loc=a["mu"], scale=a["sigma"])))
    if p.distribution == "triangular":
        width = a["high"] - a["low"]
        c = (a["mode"] - a["low"]) / width
        return np.asarray(stats.triang.ppf(u, c, loc=a["low"], scale=width))
    raise SweepError(
        f"parameters.{p.path}.distribution: unknown distribution '{p.distribution}'"
    )  # pragma: no cover


def _add_derived(
    sweep: Sweep, paths: tuple[str, ...], values: NDArray[np.float64]
) -> NDArray[np.float64]:
    variables: dict[str, Any] = {path: values[:, j] for j, path in enumerate(paths)}
    columns = [values]
    for d in sweep.derived:
        where = f"derived.{d.path}"
        env = dict(variables)
        _, names = compile_expression(d.expression, where)
        for ref in names.values():
            if ref not in env:
                env[ref] = float(_resolve(sweep.base, ref, where)[1])
        col = np.broadcast_to(
            np.asarray(evaluate_expression(d.expression, env, where=where), dtype=float),
            (values.shape[0],),
        ).copy()
        variables[d.path] = col
        columns.append(col[:, None])
    return np.concatenate(columns, axis=1)


def apply_values(
    base: Mapping[str, Any], paths: Sequence[str], values: Sequence[float]
) -> dict[str, Any]:
    """A copy of the case table ``base`` with ``values`` written at ``paths``.

    Parameters
    ----------
    base : mapping
        A case table.
    paths : sequence of str
        Parameter paths, applied in order (a later path overrides an earlier one);
        auxiliary variables (names without dots) are skipped.
    values : sequence of float
        One value per path. A path naming an array sets every element; a value at
        an integer key (``trajectory.samples``) must be integral.

    Returns
    -------
    dict
        The new table (``base`` is not modified).
    """
    return TablePatcher(base, paths)(values)


class TablePatcher:
    """:func:`apply_values` for many value rows of one base table and one list of paths.

    The first row walks every path in the table as :func:`apply_values` describes and
    records where each value goes and what it replaces (an integer, an array of a given
    length, a number); what an assignment leaves there does not depend on the value, so
    later rows write at the recorded places without walking the paths again.

    Parameters
    ----------
    base : mapping
        A case table (not modified).
    paths : sequence of str
        Parameter paths, as for :func:`apply_values`.
    shared : bool
        Copy only the tables and arrays on the way to the values written; the rest of a
        table returned is the base's own. For tables that are only read (built into
        cases): a change to one would change the base. Default False: a deep copy.
    """

    def __init__(
        self, base: Mapping[str, Any], paths: Sequence[str], *, shared: bool = False
    ) -> None:
        self.base = base
        self.paths = tuple(paths)
        self.shared = shared
        self._plan: list[tuple[str, tuple[str | int, ...], str | int, str, int]] | None = None
        self._n_values = -1

    def __call__(self, values: Sequence[float]) -> dict[str, Any]:
        """A copy of the base table with ``values`` (one per path) written at the paths."""
        if self._plan is None or len(values) != self._n_values:
            return self._walk(values)
        if self.shared:
            table: dict[str, Any] = dict(self.base)
            own = {id(table)}  # the tables and arrays made by this call (alive until it returns)
        else:
            table = _copy(self.base)
        for (path, parents, last, kind, n), value in zip(self._plan, self._values(values)):
            node: Any = table
            if self.shared:
                for k in parents:
                    child = node[k]
                    if id(child) not in own:  # the base's: copied before anything is written
                        child = node[k] = child.copy()
                        own.add(id(child))
                    node = child
            else:
                for k in parents:
                    node = node[k]
            v = float(value)
            if kind == "int":
                if not v.is_integer():
                    raise SweepError(f"parameters.{path}: must be an integer, got {v:g}")
                node[last] = int(v)
            elif kind == "list":
                node[last] = [v] * n
                if self.shared:
                    own.add(id(node[last]))
            else:
                node[last] = v
        return table

    def _values(self, values: Sequence[float]) -> list[float]:
        return [v for path, v in zip(self.paths, values) if not is_auxiliary(path)]

    def _walk(self, values: Sequence[float]) -> dict[str, Any]:
        table = _copy(self.base)
        plan = []
        for path, value in zip(self.paths, values):
            if is_auxiliary(path):
                continue
            keys, old = _resolve(table, path, f"parameters.{path}")
            node: Any = table
            for k in keys[:-1]:
                node = node[k]
            v = float(value)
            if isinstance(old, int):
                if not v.is_integer():
                    raise SweepError(f"parameters.{path}: must be an integer, got {v:g}")
                node[keys[-1]] = int(v)
                plan.append((path, tuple(keys[:-1]), keys[-1], "int", 0))
            elif isinstance(old, list):
                node[keys[-1]] = [v] * len(old)
                plan.append((path, tuple(keys[:-1]), keys[-1], "list", len(old)))
            else:
                node[keys[-1]] = v
                plan.append((path, tuple(keys[:-1]), keys[-1], "float", 0))
        self._plan, self._n_values = plan, len(values)
        return table


def validate_design(design: Design, *, progress: Callable[[int], None] | None = None) -> None:
    """Build every case of the design with :func:`parse_case`; raise on the first bad one.

    Raises
    ------
    SweepError
        ``design 12 (path=value, ...): key: rule`` for the first case that breaks a rule.
    """
    step = 1000 if progress is not None else design.n_cases
    for a in range(0, design.n_cases, max(1, step)):
        b = min(design.n_cases, a + step)
        bad = first_invalid(design.sweep.base, design.names, design.values[a:b], a)
        if bad is not None:
            raise SweepError(bad[1])
        if progress is not None and b % 1000 == 0:
            progress(b)


def first_invalid(
    base: Mapping[str, Any],
    names: Sequence[str],
    values: NDArray[np.float64],
    start: int,
    *,
    parsed: list[Case] | None = None,
) -> tuple[int, str] | None:
    """The first case of ``values`` (cases ``start, start + 1, ...``) that breaks a rule.

    The check of :func:`validate_design` on a block of cases (it may run on a worker).

    Parameters
    ----------
    base : mapping
        The base case table.
    names : sequence of str
        Parameter paths.
    values : ndarray, shape (n, len(names))
        Parameter values (SI) of the cases.
    start : int
        Index of the block's first case.
    parsed : list, optional
        Receives the cases built (named ``design-INDEX``), in order, up to the first bad one.

    Returns
    -------
    tuple of (int, str) or None
        The case index and the message ``validate_design`` raises for it; None if every
        case is valid.
    """
    patch = TablePatcher(base, names, shared=True)  # the tables are only parsed
    for i, row in enumerate(values):
        try:
            table = patch(row)
            table["name"] = f"design-{start + i}"
            case = parse_case(table)
        except CaseError as exc:
            return start + i, f"{describe_case(names, row, start + i)}: {exc}"
        if parsed is not None:
            parsed.append(case)
    return None


def describe_case(names: Sequence[str], row: Sequence[float], index: int) -> str:
    """``design 7 (path=value, ...)`` for messages (see :meth:`Design.describe`)."""
    pairs = ", ".join(f"{n}={v:.6g}" for n, v in zip(names, row))
    return f"design {index} ({pairs})"


def parse_assignment(item: str, option: str = "--at") -> tuple[str, float]:
    """``PATH=VALUE`` of a command-line option (``plot --at``): the path and a finite number.

    Parameters
    ----------
    item : str
        The option's text.
    option : str
        The option, for messages.

    Returns
    -------
    (str, float)
        The path (stripped) and the value.

    Raises
    ------
    SweepError
        ``--at: ...`` when the text is not ``PATH=VALUE``, the value is not a number, not
        finite, or beyond :data:`~tailload.cases.fields.MAX_MAGNITUDE`.
    """
    if "=" not in item:
        raise SweepError(f"{option}: must be PATH=VALUE, got {shown(item)}")
    path, text = item.split("=", 1)
    path = path.strip()
    if not path:
        raise SweepError(f"{option}: must be PATH=VALUE, got {shown(item)}")
    try:
        value = float(text)
    except ValueError:
        raise SweepError(
            f"{option}: {shown_key(path)}: value must be a number, got {shown(text)}"
        ) from None
    if not math.isfinite(value):
        raise SweepError(f"{option}: {shown_key(path)}: value must be finite, got {shown(text)}")
    if abs(value) > MAX_MAGNITUDE:
        raise SweepError(f"{option}: {shown_key(path)}: {magnitude_rule()}, got {shown(text)}")
    return path, value


def parameter_unit(path: str) -> tuple[str, str]:
    """``(units, long_name)`` of a parameter path, from its last named key."""
    if is_auxiliary(path):
        return "1", f"auxiliary sweep variable {path} (not a case key; units as used)"
    keys = [k for k in path.split(".") if not k.isdigit()]
    last = keys[-1] if keys else path
    unit = _UNITS.get(last, "1")
    long = _LONG_NAMES.get(last, last)
    indices = [k for k in path.split(".") if k.isdigit()]
    if path.startswith("tail.segments") and indices:
        long = f"{long} of segment {indices[0]}"
    elif path.startswith("trajectory.segments") and indices:
        long = f"{long}, segment {indices[0]}" + (
            f", boundary {indices[1]}" if len(indices) > 1 else ""
        )
    elif path.startswith("trajectory.durations") and indices:
        long = f"{long} of span {indices[0]}"
    return unit, long
