"""Optimisation files: a base case, variables by their case path, objectives and constraints.

An optimisation file (TOML, see ``docs/optimize.md``) is read as strictly as a sweep file,
and with the sweep file's machinery: the base case (inline ``[base]`` or
``base = "case.toml"`` relative to the file; a tail case, an actuated case or a robot
case), variables addressed by the same paths (``tail.segments.0.length``,
``trajectory.durations``, auxiliary names such as ``theta``) each with ``low`` and
``high`` bounds, derived parameters under ``[derived]`` computed by the same safe
evaluator, the objective(s) under ``[objective]``, constraints under ``[[constraints]]``
and the solver under ``[solver]``.

Every key is checked here, before any computation, with an :class:`OptimizeError` that
names the key and the rule; the cases at the corners and the centre of the box of
bounds are built too, so that a box that reaches outside the rules of a case is refused
before any work.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from tailload.cases.fields import CaseError, check_name, shown, shown_key
from tailload.cases.tail_case import case_table, parse_case, read_case_table
from tailload.sweeps.design import (
    Derived,
    Parameter,
    Sweep,
    TablePatcher,
    _add_derived,
    _check_target,
    _complete_table,
    _flatten_specs,
    _number,
    _order_derived,
    _resolve,
    describe_case,
    is_auxiliary,
)
from tailload.sweeps.errors import SweepError
from tailload.sweeps.expressions import compile_expression

__all__ = [
    "OptimizeError",
    "Variable",
    "Objective",
    "Constraint",
    "Target",
    "SolverSettings",
    "Problem",
    "METHODS",
    "GRADIENT_METHODS",
    "GLOBAL_METHODS",
    "CASE_KINDS",
    "load_problem",
    "parse_problem",
    "build_case",
    "case_kind",
    "choose_method",
]

#: Solver methods: gradient-based (SciPy) and global/multi-objective (Optuna), and ``auto``.
GRADIENT_METHODS = ("slsqp", "trust-constr")
GLOBAL_METHODS = ("tpe", "nsga2")
METHODS = ("auto", *GRADIENT_METHODS, *GLOBAL_METHODS)

#: Kinds of base case: a tail case, an actuated case ([material], [actuation] ...), a robot
#: case ([robot]).
CASE_KINDS = ("tail", "actuated", "robot")

#: Most variables of a problem (every gradient costs two evaluations per variable).
MAX_VARIABLES = 100
#: Most objectives and constraints.
MAX_OBJECTIVES = 10
MAX_CONSTRAINTS = 100
#: Most evaluations a problem may ask for, and most Latin-hypercube starts.
MAX_EVALUATIONS = 1_000_000
MAX_STARTS = 1_000
#: Box corners built before any work (all of them up to this many variables).
CORNER_VARIABLES = 10

_TOP_KEYS = {"name", "base", "variables", "derived", "objective", "constraints", "solver"}
_SOLVER_KEYS = {
    "method",
    "starts",
    "evaluations",
    "seed",
    "smooth",
    "smooth_tolerance",
    "tolerance",
    "storage",
    "study",
    "workers",
}
#: ``rms_error(series, 'file.csv')`` inside an expression (file in single or double quotes).
_RMS_RE = re.compile(r"""rms_error\s*\(\s*([A-Za-z_]\w*)\s*,\s*(?:'([^']*)'|"([^"]*)")\s*\)""")
#: Name an ``rms_error`` term takes inside the compiled expression.
RMS_NAME = "rms_error_{}"


class OptimizeError(SweepError):
    """An optimisation file breaks a rule; the message names the key and the rule."""


# -- data types ----------------------------------------------------------------------------
@dataclass(frozen=True, slots=True, kw_only=True)
class Variable:
    """One design variable.

    Parameters
    ----------
    path : str
        Its path in the case table (or an auxiliary name without dots).
    low, high : float
        Bounds, in the SI unit of the path, ``low < high``.
    """

    path: str
    low: float
    high: float

    def __post_init__(self) -> None:
        if not self.low < self.high:
            raise OptimizeError(
                f"variables.{self.path}: low must be < high, got {self.low:g} and {self.high:g}"
            )


@dataclass(frozen=True, slots=True, kw_only=True)
class Target:
    """A target series read from a CSV file (as ``tailload run`` writes it).

    Parameters
    ----------
    series : str
        The column tracked (``fx`` ... ``mz_inr``).
    file : str
        The file as written in the optimisation file.
    time : ndarray, shape (n,)
        Sample times [s], strictly increasing.
    values : ndarray, shape (n,)
        The target [N] or [N m].
    """

    series: str
    file: str
    time: NDArray[np.float64]
    values: NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class Expression:
    """A quantity of a case: a metric, or safe arithmetic of metrics, variables and targets.

    Parameters
    ----------
    text : str
        As written.
    compiled : str
        The text with each ``rms_error(series, 'file')`` replaced by ``rms_error_K``.
    names : tuple of str
        The metrics, parameter paths and ``rms_error_K`` names it reads.
    targets : tuple of Target
        ``rms_error_K`` is the K-th.
    where : str
        Its key, for messages.
    """

    text: str
    compiled: str
    names: tuple[str, ...]
    targets: tuple[Target, ...] = ()
    where: str = "objective"


@dataclass(frozen=True, slots=True, kw_only=True)
class Objective:
    """One objective: a quantity to ``minimize`` or ``maximize``."""

    expression: Expression
    sense: str

    @property
    def label(self) -> str:
        """``maximize mz_inr_peak``."""
        return f"{self.sense} {self.expression.text}"


@dataclass(frozen=True, slots=True, kw_only=True)
class Constraint:
    """``min <= quantity <= max`` (either bound may be absent, not both)."""

    expression: Expression
    low: float | None = None
    high: float | None = None

    @property
    def label(self) -> str:
        """``servo_torque_peak <= 2``."""
        parts = [f"{self.low:g} <=" if self.low is not None else "", self.expression.text]
        if self.high is not None:
            parts.append(f"<= {self.high:g}")
        return " ".join(p for p in parts if p)


@dataclass(frozen=True, slots=True, kw_only=True)
class SolverSettings:
    """The ``[solver]`` table.

    Parameters
    ----------
    method : str
        One of :data:`METHODS`.
    starts : int
        Latin-hypercube starts of a gradient method.
    evaluations : int
        Most case evaluations (gradient methods: the finite differences count), or the
        trials of an Optuna study.
    seed : int
        Seed of the starts and of the samplers.
    smooth : str
        ``auto`` (smooth peaks for gradient methods), ``on`` or ``off``.
    smooth_tolerance : float
        Largest error of a smoothed peak, as a fraction of the series' peak at the centre
        of the box.
    tolerance : float
        Convergence tolerance of a gradient method (on the scaled objective).
    storage : str or None
        Optuna RDB storage URL (``sqlite:///study.db``); default a SQLite file kept beside
        the result until it is complete.
    study : str or None
        Optuna study name; default the problem's name.
    workers : int or None
        Worker processes of the finite differences; default chosen from the cost.
    """

    method: str = "auto"
    starts: int = 4
    evaluations: int = 2000
    seed: int = 0
    smooth: str = "auto"
    smooth_tolerance: float = 1e-3
    tolerance: float = 1e-13
    storage: str | None = None
    study: str | None = None
    workers: int | None = None


@dataclass(frozen=True, slots=True, kw_only=True)
class Problem:
    """A parsed, validated optimisation file.

    Parameters
    ----------
    name : str
        Label (default the file's stem).
    base : dict
        The complete base case table (tail tables normalised, other tables as written).
    kind : str
        One of :data:`CASE_KINDS`.
    n_segments : int
        Segments of the base tail.
    variables : tuple of Variable
    derived : tuple of Derived
        In evaluation order.
    objectives : tuple of Objective
    constraints : tuple of Constraint
    solver : SolverSettings
    """

    name: str
    base: dict[str, Any]
    kind: str
    n_segments: int
    variables: tuple[Variable, ...]
    derived: tuple[Derived, ...] = ()
    objectives: tuple[Objective, ...] = ()
    constraints: tuple[Constraint, ...] = ()
    solver: SolverSettings = field(default_factory=SolverSettings)

    @property
    def paths(self) -> tuple[str, ...]:
        """Paths of the variables."""
        return tuple(v.path for v in self.variables)

    @property
    def names(self) -> tuple[str, ...]:
        """Paths of the variables, then of the derived parameters."""
        return self.paths + tuple(d.path for d in self.derived)

    @property
    def low(self) -> NDArray[np.float64]:
        """Lower bounds, shape (n_variables,)."""
        return np.array([v.low for v in self.variables])

    @property
    def high(self) -> NDArray[np.float64]:
        """Upper bounds, shape (n_variables,)."""
        return np.array([v.high for v in self.variables])

    def sweep(self) -> Sweep:
        """The problem as a Latin-hypercube sweep of its box (for starts and derived values)."""
        return Sweep(
            base=self.base,
            parameters=tuple(
                Parameter(
                    path=v.path,
                    distribution="uniform",
                    arguments=(("low", v.low), ("high", v.high)),
                )
                for v in self.variables
            ),
            derived=self.derived,
            method="lhs",
            size=1,
            seed=self.solver.seed,
            name=self.name,
        )

    def full_values(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Variables and derived parameters of points ``x`` (n, n_variables) -> (n, n_names)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        if not self.derived:
            return x.copy()
        return _add_derived(self.sweep(), self.paths, x)

    def table(self, x: NDArray[np.float64]) -> dict[str, Any]:
        """The case table at the point ``x`` (n_variables,)."""
        row = self.full_values(x)[0]
        return TablePatcher(self.base, self.names)(row)

    @property
    def quantities(self) -> tuple[Expression, ...]:
        """Every expression: the objectives, then the constraints."""
        return tuple(o.expression for o in self.objectives) + tuple(
            c.expression for c in self.constraints
        )


# -- base case ---------------------------------------------------------------------------
def case_kind(table: Mapping[str, Any]) -> str:
    """``robot`` for a table with ``[robot]``, ``actuated`` with ``[material]`` or
    ``[actuation]``, else ``tail``."""
    if "robot" in table:
        return "robot"
    if "material" in table or "actuation" in table:
        return "actuated"
    return "tail"


def build_case(table: Mapping[str, Any], kind: str) -> tuple[Any, Any]:
    """Parse a case table of a kind: ``(tail Case, the full case object)``.

    The full object is the :class:`~tailload.cases.tail_case.Case` itself, an
    :class:`~tailload.cases.actuated_case.ActuatedCase` or a robot case.

    Raises
    ------
    CaseError
        Naming the key and the rule.
    """
    if kind == "actuated":
        from tailload.cases.actuated_case import parse_actuated_case

        actuated = parse_actuated_case(table)
        return actuated.case, actuated
    if kind == "robot":
        from tailload.cases.robot_case import parse_robot_case

        robot = parse_robot_case(table)
        return robot.case, robot
    case = parse_case(table)
    return case, case


def _read_base(value: Any, base_dir: Path) -> tuple[dict[str, Any], str, int]:
    """The base table (tail part normalised as a sweep's base is), its kind and segments."""
    if value is None:
        raise OptimizeError('base: required: an inline [base] case table or base = "case.toml"')
    if isinstance(value, str):
        try:
            raw = read_case_table(base_dir / value)
        except CaseError as exc:
            raise OptimizeError(f"base: {exc}") from None
    elif isinstance(value, dict):
        raw = value
    else:
        raise OptimizeError("base: must be a case table or the path of a case file")
    kind = case_kind(raw)
    try:
        raw = dict(raw)
        raw.setdefault("name", "base")
        if kind == "robot":
            from tailload.cases.robot_case import parse_robot_case

            folder = base_dir / Path(value).parent if isinstance(value, str) else base_dir
            case = parse_robot_case(raw, base_dir=folder).case
        else:
            case, _ = build_case(raw, kind)
    except CaseError as exc:
        raise OptimizeError(f"base.{exc}") from None
    tail_part: dict[str, Any] = {k: raw[k] for k in ("name", "tail", "trajectory") if k in raw}
    table = _complete_table(tail_part, case_table(case))
    for key, val in raw.items():  # actuated and robot tables, as written
        if key not in ("name", "tail", "trajectory", "robot"):
            table[key] = val
    if kind == "robot":  # its file paths made absolute (the cases are built elsewhere)
        from tailload.sweeps.robot_metrics import keep_robot_table

        folder = base_dir / Path(value).parent if isinstance(value, str) else base_dir
        try:
            table = keep_robot_table(raw, table, folder)
        except CaseError as exc:
            raise OptimizeError(f"base.{exc}") from None
    return table, kind, len(case.tail.segments)


# -- reading -------------------------------------------------------------------------------
def load_problem(path: str | Path) -> Problem:
    """Read and validate an optimisation file.

    Parameters
    ----------
    path : str or Path
        The TOML file; ``base = "..."`` and target files are relative to it.

    Returns
    -------
    Problem

    Raises
    ------
    OptimizeError
        ``FILE: key: rule``.
    """
    p = Path(path)
    try:
        raw = read_case_table(p, "optimisation file")
    except CaseError as exc:
        raise OptimizeError(str(exc)) from None
    try:
        return parse_problem(raw, base_dir=p.parent, default_name=p.stem)
    except CaseError as exc:
        raise OptimizeError(f"{shown_key(p.name)}: {exc}") from None


def parse_problem(
    raw: Mapping[str, Any], *, base_dir: str | Path = ".", default_name: str = "optimum"
) -> Problem:
    """Build a :class:`Problem` from a parsed TOML table (see :func:`load_problem`)."""
    for key in raw:
        if key not in _TOP_KEYS:
            raise OptimizeError(
                f"{shown_key(key)}: unknown key; allowed: {', '.join(sorted(_TOP_KEYS))}"
            )
    base_dir = Path(base_dir)
    try:
        name = check_name(raw.get("name", default_name), "name")
    except CaseError as exc:
        raise OptimizeError(str(exc)) from None
    base, kind, n_segments = _read_base(raw.get("base"), base_dir)
    variables = _parse_variables(raw.get("variables"), base)
    derived = _parse_derived(raw.get("derived", {}), base, variables)
    solver = _parse_solver(raw.get("solver", {}))
    from tailload.optimize.providers import known_metrics

    metrics = known_metrics(kind, n_segments)
    context = _Context(
        metrics=metrics,
        paths=set(v.path for v in variables) | set(d.path for d in derived),
        base_dir=base_dir,
    )
    objectives = _parse_objectives(raw.get("objective"), context)
    constraints = _parse_constraints(raw.get("constraints", []), context)
    problem = Problem(
        name=name,
        base=base,
        kind=kind,
        n_segments=n_segments,
        variables=variables,
        derived=derived,
        objectives=objectives,
        constraints=constraints,
        solver=solver,
    )
    solver_raw = raw.get("solver", {})
    _check_method(problem, set(solver_raw) if isinstance(solver_raw, dict) else set())
    check_box(problem)
    return problem


def _parse_variables(value: Any, base: Mapping[str, Any]) -> tuple[Variable, ...]:
    if value is None:
        raise OptimizeError("variables: required table is missing (give at least one variable)")
    if not isinstance(value, dict):
        raise OptimizeError("variables: must be a table of path = { low, high }")
    specs = _flatten_specs(
        value,
        "",
        leaf=lambda v: not isinstance(v, dict) or "low" in v or "high" in v,
        section="variables",
    )
    if not specs:
        raise OptimizeError("variables: give at least one variable")
    if len(specs) > MAX_VARIABLES:
        raise OptimizeError(f"variables: at most {MAX_VARIABLES} variables, got {len(specs)}")
    out = []
    for path, spec in specs:
        key = f"variables.{path}"
        try:
            _check_target(base, path, key)
        except SweepError as exc:
            raise OptimizeError(str(exc).replace("parameters.", "variables.", 1)) from None
        if not is_auxiliary(path):
            _, old = _resolve(base, path, key)
            if isinstance(old, int) or (isinstance(old, list) and isinstance(old[0], int)):
                raise OptimizeError(
                    f"{key}: an integer key cannot be a continuous variable; fix it in the base case"
                )
        if not isinstance(spec, dict):
            raise OptimizeError(
                f"{key}: must be a table {{ low = ..., high = ... }}, got {shown(spec)}"
            )
        for k in spec:
            if k not in ("low", "high"):
                raise OptimizeError(f"{key}.{shown_key(k)}: unknown key; allowed: high, low")
        for k in ("low", "high"):
            if k not in spec:
                raise OptimizeError(f"{key}.{k}: required (a variable has low and high bounds)")
        out.append(
            Variable(
                path=path,
                low=_number(spec["low"], f"{key}.low"),
                high=_number(spec["high"], f"{key}.high"),
            )
        )
    return tuple(out)


def _parse_derived(
    value: Any, base: Mapping[str, Any], variables: tuple[Variable, ...]
) -> tuple[Derived, ...]:
    if not isinstance(value, dict):
        raise OptimizeError('derived: must be a table of path = "expression"')
    paths = [v.path for v in variables]
    derived = []
    for path, expr in _flatten_specs(
        value, "", leaf=lambda v: not isinstance(v, dict), section="derived"
    ):
        if not isinstance(expr, str):
            raise OptimizeError(
                f"derived.{path}: must be an expression in a string, got {shown(expr)}"
            )
        _check_target(base, path, f"derived.{path}")
        if path in paths:
            raise OptimizeError(f"derived.{path}: is also a variable; give it in one place only")
        derived.append(Derived(path=path, expression=expr))
    try:
        return tuple(_order_derived(derived, paths, base))
    except SweepError as exc:
        raise OptimizeError(str(exc).replace("(not swept,", "(not a variable,")) from None


def _integer(value: Any, key: str, low: int, high: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise OptimizeError(
            f"{key}: must be an integer between {low:,} and {high:,}, got {shown(value)}"
        )
    return int(value)


def _fraction(value: Any, key: str, low: float, high: float) -> float:
    v = _number(value, key)
    if not low < v <= high:
        raise OptimizeError(f"{key}: must be > {low:g} and <= {high:g}, got {shown(value)}")
    return v


def _parse_solver(value: Any) -> SolverSettings:
    if not isinstance(value, dict):
        raise OptimizeError("solver: must be a table")
    for key in value:
        if key not in _SOLVER_KEYS:
            raise OptimizeError(
                f"solver.{shown_key(key)}: unknown key; allowed: {', '.join(sorted(_SOLVER_KEYS))}"
            )
    kw: dict[str, Any] = {}
    method = value.get("method", "auto")
    if method not in METHODS:
        raise OptimizeError(
            f"solver.method: must be one of {', '.join(METHODS)}, got {shown(method)}"
        )
    kw["method"] = method
    if "starts" in value:
        kw["starts"] = _integer(value["starts"], "solver.starts", 1, MAX_STARTS)
    if "evaluations" in value:
        kw["evaluations"] = _integer(value["evaluations"], "solver.evaluations", 1, MAX_EVALUATIONS)
    if "seed" in value:
        kw["seed"] = _integer(value["seed"], "solver.seed", 0, 2**32 - 1)
    if "workers" in value:
        kw["workers"] = _integer(value["workers"], "solver.workers", 1, 1024)
    if "smooth" in value:
        s = value["smooth"]
        if s == "auto":
            kw["smooth"] = "auto"
        elif isinstance(s, bool):
            kw["smooth"] = "on" if s else "off"
        else:
            raise OptimizeError(f"solver.smooth: must be true, false or 'auto', got {shown(s)}")
    if "smooth_tolerance" in value:
        kw["smooth_tolerance"] = _fraction(
            value["smooth_tolerance"], "solver.smooth_tolerance", 0.0, 0.1
        )
    if "tolerance" in value:
        kw["tolerance"] = _fraction(value["tolerance"], "solver.tolerance", 0.0, 0.1)
    for key in ("storage", "study"):
        if key in value:
            v = value[key]
            if not isinstance(v, str) or not v.strip():
                raise OptimizeError(f"solver.{key}: must be a non-empty string, got {shown(v)}")
            kw[key] = v
    if "storage" in kw and not re.match(r"^[a-z][a-z0-9+]*://", kw["storage"]):
        raise OptimizeError(
            f"solver.storage: must be a database URL such as sqlite:///study.db, got {shown(kw['storage'])}"
        )
    if "study" in kw:
        try:
            check_name(kw["study"], "solver.study")
        except CaseError as exc:
            raise OptimizeError(str(exc)) from None
    return SolverSettings(**kw)


# -- objectives and constraints -------------------------------------------------------------
@dataclass(frozen=True, slots=True)
class _Context:
    metrics: Mapping[str, tuple[str, str, str]]
    paths: set[str]
    base_dir: Path


def parse_expression(text: Any, where: str, context: _Context) -> Expression:
    """Check a quantity: a metric, ``rms_error(series, 'file.csv')``, or safe arithmetic of them
    and of the variables and derived parameters."""
    if not isinstance(text, str) or not text.strip():
        raise OptimizeError(
            f"{where}: must be a metric name or an expression in a string, got {shown(text)}"
        )
    targets: list[Target] = []

    def sub(m: re.Match[str]) -> str:
        series, file = m.group(1), m.group(2) if m.group(2) is not None else m.group(3)
        targets.append(_read_target(series, file, f"{where}: rms_error", context.base_dir))
        return RMS_NAME.format(len(targets) - 1)

    if "rms_error_" in text:
        raise OptimizeError(f"{where}: the names rms_error_0, rms_error_1 ... are reserved")
    compiled = _RMS_RE.sub(sub, text)
    if re.search(r"\brms_error\b(?!_\d)", compiled):
        raise OptimizeError(
            f"{where}: rms_error takes a series and a file in quotes: rms_error(my, 'target.csv')"
        )
    _, names = compile_expression(compiled, where)
    refs = tuple(dict.fromkeys(names.values()))
    for ref in refs:
        if ref in context.metrics or ref in context.paths or ref.startswith("rms_error_"):
            continue
        import difflib

        close = difflib.get_close_matches(ref, list(context.metrics) + sorted(context.paths), n=3)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise OptimizeError(
            f"{where}: unknown metric or variable {shown(ref)} (metrics of this case are listed "
            f"in docs/optimize.md; variables and derived parameters by path){hint}"
        )
    return Expression(text=text, compiled=compiled, names=refs, targets=tuple(targets), where=where)


def _read_target(series: str, file: str, where: str, base_dir: Path) -> Target:
    from tailload.sweeps.metrics import SERIES

    if series not in SERIES:
        raise OptimizeError(f"{where}: unknown series {shown(series)}; known: {', '.join(SERIES)}")
    path = base_dir / file
    try:
        with open(path, encoding="utf-8") as fh:
            header = fh.readline().strip().split(",")
            data = np.loadtxt(fh, delimiter=",", ndmin=2)
    except OSError as exc:
        raise OptimizeError(f"{where}: cannot read {shown(file)} ({exc.strerror or exc})") from None
    except ValueError as exc:
        raise OptimizeError(f"{where}: {shown(file)} is not a numeric CSV table ({exc})") from None
    for col in ("t", series):
        if col not in header:
            raise OptimizeError(
                f"{where}: {shown(file)} has no column {shown(col)} (as tailload run writes)"
            )
    if data.shape[1] != len(header) or data.shape[0] < 2:
        raise OptimizeError(f"{where}: {shown(file)} needs >= 2 rows of {len(header)} numbers")
    t, v = data[:, header.index("t")], data[:, header.index(series)]
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
        raise OptimizeError(f"{where}: {shown(file)} holds values that are not finite")
    if not np.all(np.diff(t) > 0):
        raise OptimizeError(f"{where}: {shown(file)}: column t must be strictly increasing")
    return Target(series=series, file=file, time=t, values=v)


def _parse_objectives(value: Any, context: _Context) -> tuple[Objective, ...]:
    if value is None:
        raise OptimizeError(
            "objective: required table is missing (maximize = ... or minimize = ...)"
        )
    if not isinstance(value, dict):
        raise OptimizeError('objective: must be a table, e.g. maximize = "mz_inr_peak"')
    out = []
    for key, item in value.items():
        if key not in ("maximize", "minimize"):
            raise OptimizeError(
                f"objective.{shown_key(key)}: unknown key; allowed: maximize, minimize"
            )
        items = item if isinstance(item, list) else [item]
        if not items:
            raise OptimizeError(f"objective.{key}: empty list; give at least one quantity")
        for i, text in enumerate(items):
            where = f"objective.{key}" + (f"[{i}]" if isinstance(item, list) else "")
            out.append(Objective(expression=parse_expression(text, where, context), sense=key))
    if not out:
        raise OptimizeError("objective: give maximize = ... or minimize = ...")
    if len(out) > MAX_OBJECTIVES:
        raise OptimizeError(f"objective: at most {MAX_OBJECTIVES} objectives, got {len(out)}")
    return tuple(out)


def _parse_constraints(value: Any, context: _Context) -> tuple[Constraint, ...]:
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise OptimizeError("constraints: must be an array of tables ([[constraints]])")
    if len(value) > MAX_CONSTRAINTS:
        raise OptimizeError(f"constraints: at most {MAX_CONSTRAINTS}, got {len(value)}")
    out = []
    for i, item in enumerate(value):
        where = f"constraints[{i}]"
        for k in item:
            if k not in ("metric", "min", "max"):
                raise OptimizeError(
                    f"{where}.{shown_key(k)}: unknown key; allowed: max, metric, min"
                )
        if "metric" not in item:
            raise OptimizeError(f"{where}.metric: required (the constrained quantity)")
        if "min" not in item and "max" not in item:
            raise OptimizeError(f"{where}: give min, max or both")
        low = _number(item["min"], f"{where}.min") if "min" in item else None
        high = _number(item["max"], f"{where}.max") if "max" in item else None
        if low is not None and high is not None and not low <= high:
            raise OptimizeError(f"{where}: min must be <= max, got {low:g} and {high:g}")
        expr = parse_expression(item["metric"], f"{where}.metric", context)
        out.append(Constraint(expression=expr, low=low, high=high))
    return tuple(out)


def choose_method(problem: Problem) -> tuple[str, str]:
    """The method ``auto`` runs, and the rule that chose it."""
    if problem.solver.method != "auto":
        return problem.solver.method, "given"
    if len(problem.objectives) > 1:
        return "nsga2", "auto: several objectives -> NSGA-II (Optuna) for the Pareto front"
    from tailload.optimize.providers import discontinuous, known_metrics

    metrics = known_metrics(problem.kind, problem.n_segments)
    jumps = sorted(
        {
            n
            for e in problem.quantities
            for n in e.names
            if n in metrics and discontinuous(n, metrics[n][1])
        }
    )
    if jumps:
        return "tpe", (
            f"auto: {', '.join(jumps)} jump(s) with the variables (no gradient) -> TPE (Optuna)"
        )
    return "slsqp", "auto: one objective of smooth quantities -> SLSQP from Latin-hypercube starts"


#: ``[solver]`` keys that only a gradient method uses, and those only an Optuna method uses.
GRADIENT_KEYS = ("starts", "smooth", "smooth_tolerance", "tolerance", "workers")
OPTUNA_KEYS = ("storage", "study")


def _check_method(problem: Problem, given: set[str]) -> None:
    s = problem.solver
    if len(problem.objectives) > 1 and s.method in (*GRADIENT_METHODS, "tpe"):
        raise OptimizeError(
            f"solver.method: '{s.method}' optimises one objective; several objectives need "
            "'nsga2' (or 'auto')"
        )
    method, _ = choose_method(problem)
    gradient = method in GRADIENT_METHODS
    for key in sorted(given):
        if (key in GRADIENT_KEYS and not gradient) or (key in OPTUNA_KEYS and gradient):
            kind = "a gradient method" if key in GRADIENT_KEYS else "an Optuna method"
            raise OptimizeError(
                f"solver.{key}: only for {kind}; this problem runs '{method}'"
                + (" (solver.method = 'auto')" if s.method == "auto" else "")
            )


# -- the box --------------------------------------------------------------------------------
def box_points(problem: Problem) -> NDArray[np.float64]:
    """The centre and the corners of the box (a Latin hypercube of 1024 points beyond
    :data:`CORNER_VARIABLES` variables), shape (n, n_variables)."""
    low, high = problem.low, problem.high
    n = low.shape[0]
    centre = 0.5 * (low + high)
    if n <= CORNER_VARIABLES:
        idx = (np.arange(2**n)[:, None] >> np.arange(n)[None, :]) & 1
        corners = np.where(idx == 1, high, low)
    else:
        from scipy.stats import qmc

        unit = qmc.LatinHypercube(d=n, seed=np.random.default_rng(problem.solver.seed)).random(1024)
        corners = low + (high - low) * unit
    return np.vstack([centre[None, :], corners])


def check_box(problem: Problem) -> None:
    """Build the cases at the centre and the corners of the box; raise on the first bad one.

    Raises
    ------
    OptimizeError
        ``variables: the case at (path=value, ...) breaks a rule: key: rule; narrow the
        bounds``.
    """
    points = box_points(problem)
    try:
        values = problem.full_values(points)
    except SweepError as exc:
        raise OptimizeError(f"{exc} (at a corner of the box of variables)") from None
    patch = TablePatcher(problem.base, problem.names)
    for row in values:
        try:
            table = patch(row)
            table["name"] = problem.name
            build_case(table, problem.kind)
        except CaseError as exc:
            where = describe_case(problem.names, row, 0).split(" ", 2)[2]
            raise OptimizeError(
                f"variables: the case at {where} breaks a rule: {exc}; narrow the bounds"
            ) from None


def finite(value: float) -> bool:
    """``math.isfinite`` for any number-like value."""
    return math.isfinite(float(value))
