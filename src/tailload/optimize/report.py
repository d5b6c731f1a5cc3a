"""The result of an optimisation as files: the optimum case, its loading, the history,
figures and a short report.

:func:`write_result` writes, into a new directory, all at once (built in a hidden
temporary directory beside it and renamed into place, so that an interruption leaves no
partial result):

- ``optimum.toml``: the optimum as a ready case file (the base case with the variables
  and derived parameters written in, the actuated and robot tables kept);
- ``loading.csv`` and ``loading.nc``: its loading, as ``tailload run`` writes them;
- ``history.nc``: every evaluation (:mod:`tailload.optimize.history`);
- ``convergence.png``: the best feasible objective and the constraint violation against
  the evaluations;
- with several objectives, ``pareto.png``, ``pareto.csv`` and ``pareto/front-K.toml``
  (every point of the front as a case file); the optimum is then the front point nearest
  the utopia point;
- ``report.md``: the method and why, the evaluations, the optimum, which constraints bind
  and which variables sit on a bound, the gradient runs and the step check.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from tailload.cases.tail_case import dump_toml
from tailload.optimize.evaluation import FEASIBILITY
from tailload.optimize.problem import Problem, build_case
from tailload.optimize.providers import known_metrics
from tailload.optimize.solvers import Outcome

__all__ = [
    "BINDING",
    "RESULT_FILES",
    "check_result_dir",
    "optimum_table",
    "binding_constraints",
    "render_report",
    "convergence_figure",
    "pareto_figure",
    "write_result",
]

#: A constraint binds when its value is within this fraction of its bound (|bound| >= 1e-12).
BINDING = 1e-5

#: Longest quantity written on an axis [characters].
LABEL_CHARACTERS = 28

#: Files of every result directory.
RESULT_FILES = (
    "optimum.toml",
    "loading.csv",
    "loading.nc",
    "history.nc",
    "convergence.png",
    "report.md",
)


def check_result_dir(path: Path, option: str = "--out") -> None:
    """Refuse, before any work, a result directory that exists and is not empty, or whose
    parent is missing or not writable."""
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option}: {path} exists and is not a directory")
    if path.is_dir() and any(path.iterdir()):
        raise ValueError(f"{option}: directory {path} exists and is not empty; choose a new one")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ValueError(f"{option}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise ValueError(f"{option}: cannot write in directory {parent}")


def optimum_table(problem: Problem, x: np.ndarray, name: str | None = None) -> dict[str, Any]:
    """The case table at ``x``, named ``name`` (default ``<problem>-optimum``)."""
    table = problem.table(x)
    out = {"name": name or f"{problem.name}-optimum"}
    out.update({k: v for k, v in table.items() if k != "name"})
    return out


def binding_constraints(problem: Problem, values: np.ndarray) -> list[dict[str, Any]]:
    """Per constraint: its value, each bound, the slack and whether it binds or is violated."""
    n_obj = len(problem.objectives)
    out = []
    for i, c in enumerate(problem.constraints):
        v = float(values[n_obj + i])
        for side, bound in (("min", c.low), ("max", c.high)):
            if bound is None:
                continue
            slack = v - bound if side == "min" else bound - v
            scale = max(abs(bound), 1e-12)
            state = (
                "violated"
                if slack < -FEASIBILITY * scale
                else "binds"
                if abs(slack) <= BINDING * scale
                else "inactive"
            )
            out.append(
                {
                    "quantity": c.expression.text,
                    "side": side,
                    "bound": bound,
                    "value": v,
                    "slack": slack,
                    "state": state,
                }
            )
    return out


def _unit(problem: Problem, text: str) -> str:
    """`` N m`` after a value of a metric or a variable (nothing for other expressions)."""
    unit = _unit_of(problem, text)
    return f" {unit}" if unit and unit != "1" else ""


def _unit_of(problem: Problem, text: str) -> str:
    from tailload.sweeps.design import is_auxiliary, parameter_unit

    name = text.strip()
    metrics = known_metrics(problem.kind, problem.n_segments)
    if name in metrics:
        return metrics[name][0]
    if name in problem.names and not is_auxiliary(name):
        return parameter_unit(name)[0].replace("m s-2", "m/s^2")
    return ""


def _axis_label(problem: Problem, text: str, prefix: str = "") -> str:
    """An axis label: the quantity and its unit in brackets; ``objective`` for a quantity
    longer than :data:`LABEL_CHARACTERS` (it would not fit beside the axis)."""
    name = text.strip()
    if len(name) > LABEL_CHARACTERS:
        name = "objective"
    unit = _unit_of(problem, text)
    return f"{prefix}{name}" + (f" [{unit}]" if unit else "")


def render_report(problem: Problem, outcome: Outcome, evaluations: int) -> str:
    """The markdown report (see the module notes)."""
    low, high = problem.low, problem.high
    lines = [f"# Optimisation {problem.name}", ""]
    lines.append(f"- method: **{outcome.method}** ({outcome.rule})")
    budget = problem.solver.evaluations
    lines.append(f"- evaluations: {evaluations} cases (budget {budget})")
    if outcome.study is not None:
        url, study = outcome.study
        kept = (
            " (the result's parts directory, removed once the result is written)"
            if url.endswith(".parts/study.db")
            else ""
        )
        lines.append(f"- study: `{study}` in `{url}`{kept}")
    lines.append(
        f"- feasible: {'yes' if outcome.feasible else 'no'} (largest relative "
        f"violation {outcome.violation:.3g})"
    )
    for note in outcome.notes:
        lines.append(f"- note: {note}")
    lines += [
        "",
        "## Optimum",
        "",
        "| variable | value | low | high | on a bound |",
        "|---|---|---|---|---|",
    ]
    for v, xv, lo, hi in zip(problem.variables, outcome.x, low, high):
        tol = 1e-6 * (hi - lo)
        at = "low" if xv - lo <= tol else "high" if hi - xv <= tol else ""
        lines.append(f"| `{v.path}` | {xv:.10g} | {lo:g} | {hi:g} | {at} |")
    if problem.derived:
        full = problem.full_values(outcome.x)[0]
        lines += ["", "| derived | value |", "|---|---|"]
        for d, val in zip(problem.derived, full[len(problem.variables) :]):
            lines.append(f"| `{d.path}` = `{d.expression}` | {val:.10g} |")
    lines += [
        "",
        "## Objectives (true metrics at the optimum)",
        "",
        "| objective | value |",
        "|---|---|",
    ]
    for o, val in zip(problem.objectives, outcome.values):
        lines.append(
            f"| {o.sense} `{o.expression.text}` | {val:.10g}{_unit(problem, o.expression.text)} |"
        )
    if problem.constraints:
        lines += [
            "",
            "## Constraints",
            "",
            "| quantity | bound | value | slack | state |",
            "|---|---|---|---|---|",
        ]
        for b in binding_constraints(problem, outcome.values):
            lines.append(
                f"| `{b['quantity']}` | {b['side']} {b['bound']:g} | {b['value']:.10g} | "
                f"{b['slack']:.3g} | {b['state']} |"
            )
        binds = [
            f"`{b['quantity']}` ({b['side']})"
            for b in binding_constraints(problem, outcome.values)
            if b["state"] == "binds"
        ]
        lines += ["", f"Binding: {', '.join(binds) if binds else 'none'}."]
    if outcome.front:
        lines += [
            "",
            "## Pareto front",
            "",
            f"{len(outcome.front)} non-dominated feasible points of {len(outcome.records)} "
            "trials (`pareto.csv`, `pareto/front-K.toml`); the optimum above is the one "
            "nearest the utopia point.",
        ]
    if outcome.runs:
        lines += [
            "",
            "## Gradient runs",
            "",
            "| run | objective | violation | iterations | message |",
            "|---|---|---|---|---|",
        ]
        for r in outcome.runs:
            lines.append(
                f"| {r.stage} | {r.values[0]:.10g} | {r.violation:.3g} | {r.iterations} | {r.message} |"
            )
    if outcome.step_check is not None:
        c = outcome.step_check
        tried = ", ".join(f"{f:g} x -> {e:.1e}" for f, e in c.trials)
        lines += [
            "",
            "## Finite differences",
            "",
            f"Central differences with h_j = {c.factor:g} x eps^(1/3) max(|x_j|, high_j - low_j); "
            f"estimated relative error at the centre {c.error:.1e} "
            f"({'verified' if c.passed else 'NOT verified'}; tried {tried}).",
        ]
    if outcome.smoothing is not None and outcome.smoothing.sharpness:
        lines += [
            "",
            "## Smooth peaks",
            "",
            "| metric | sharpness k | error bound |",
            "|---|---|---|",
        ]
        for name, k in outcome.smoothing.sharpness.items():
            lines.append(
                f"| `{name}` | {k:.4g} | {outcome.smoothing.bounds[name]:.3g}{_unit(problem, name)} |"
            )
        lines += [
            "",
            "The solver saw the smooth forms; the optimum was polished on the true metrics.",
        ]
    return "\n".join(lines) + "\n"


def convergence_figure(problem: Problem, outcome: Outcome) -> Any:
    """Best feasible first objective (and the violation) against the evaluations."""
    from tailload.optimize.history import running_best
    from tailload.plotting.style import COLUMN, matplotlib_agg

    _, plt = matplotlib_agg()
    recs = outcome.records
    n = np.arange(1, len(recs) + 1)
    best = running_best(problem, recs)
    vals = np.array([r.values[0] for r in recs])
    points = np.array([r.kind == "point" for r in recs])
    rows = 2 if problem.constraints else 1
    fig, axes = plt.subplots(rows, 1, figsize=(COLUMN, 2.2 * rows), sharex=True, squeeze=False)
    ax = axes[0, 0]
    first = problem.objectives[0]
    ax.plot(n[points], vals[points], ".", color="0.6", label="solver's point")
    ax.plot(n, best, "-", color="C0", label="best feasible")
    ax.set_ylabel(_axis_label(problem, first.expression.text))
    title = f"{first.sense} {first.expression.text}"
    ax.set_title(title if len(title) <= 45 else title[:42] + "...")
    ax.legend(loc="best")
    if rows == 2:
        viol = np.array([r.violation for r in recs])
        bad = viol > 0
        ax2 = axes[1, 0]
        ax2.semilogy(n[bad], viol[bad], ".", color="C3", label="violating point")
        ax2.axhline(FEASIBILITY, color="0.4", lw=0.8, ls="--", label="feasible below")
        ax2.set_ylabel("violation [-]")
        ax2.legend(loc="best")
    axes[-1, 0].set_xlabel("evaluation")
    return fig


def pareto_figure(problem: Problem, outcome: Outcome) -> Any:
    """Every trial and the front, in the first two objectives."""
    from tailload.plotting.style import COLUMN, matplotlib_agg

    _, plt = matplotlib_agg()
    f = np.array([r.values[:2] for r in outcome.records])
    feas = np.array([r.violation <= FEASIBILITY for r in outcome.records])
    front = f[list(outcome.front)]
    fig, ax = plt.subplots(figsize=(COLUMN, 2.8))
    if np.any(~feas):
        ax.plot(f[~feas, 0], f[~feas, 1], "x", color="0.7", label="infeasible")
    ax.plot(f[feas, 0], f[feas, 1], ".", color="0.55", label="feasible")
    ax.plot(front[:, 0], front[:, 1], "o-", color="C0", label="Pareto front")
    ax.plot([outcome.values[0]], [outcome.values[1]], "*", color="C3", ms=9, label="optimum")
    o = problem.objectives
    ax.set_xlabel(_axis_label(problem, o[0].expression.text, f"{o[0].sense} "))
    ax.set_ylabel(_axis_label(problem, o[1].expression.text, f"{o[1].sense} "))
    ax.legend(loc="best")
    return fig


def write_result(problem: Problem, outcome: Outcome, out: Path, *, evaluations: int) -> list[Path]:
    """Write every file of the result into the new directory ``out`` (see the module notes)."""
    from tailload.optimize.history import history_dataset
    from tailload.plotting.style import save_figure, style
    from tailload.results.files import (
        deferred_signals,
        write_dataset,
        write_solution,
        write_table_csv,
    )
    from tailload.results.solution import default_arc_lengths, solve

    out = Path(out)
    parent = out.parent if str(out.parent) else Path(".")
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".tmp", dir=parent))
    try:
        table = optimum_table(problem, outcome.x)
        (tmp / "optimum.toml").write_text(dump_toml(table), encoding="utf-8")
        case, _ = build_case(table, problem.kind)
        solution = solve(case, arc_lengths=default_arc_lengths(case))
        write_solution(solution, tmp / "loading.csv")
        write_solution(solution, tmp / "loading.nc")
        attrs = {"method": outcome.method, "rule": outcome.rule, "evaluations": str(evaluations)}
        write_dataset(history_dataset(problem, outcome.records, attrs), tmp / "history.nc")
        with style():
            save_figure(convergence_figure(problem, outcome), tmp / "convergence")
            if outcome.front and len(problem.objectives) >= 2:
                save_figure(pareto_figure(problem, outcome), tmp / "pareto")
        if outcome.front:
            (tmp / "pareto").mkdir()
            cols = list(problem.paths) + [o.expression.text for o in problem.objectives]
            rows = []
            for k, i in enumerate(outcome.front):
                r = outcome.records[i]
                t = optimum_table(problem, r.x, f"{problem.name}-front-{k}")
                (tmp / "pareto" / f"front-{k}.toml").write_text(dump_toml(t), encoding="utf-8")
                rows.append(np.concatenate([r.x, r.values[: len(problem.objectives)]]))
            write_table_csv(tmp / "pareto.csv", cols, np.array(rows))
        (tmp / "report.md").write_text(
            render_report(problem, outcome, evaluations), encoding="utf-8"
        )
        mask = os.umask(0)
        os.umask(mask)
        for p in [tmp, *tmp.rglob("*")]:
            os.chmod(p, (0o777 if p.is_dir() else 0o666) & ~mask)
        with deferred_signals():
            if out.is_dir():
                out.rmdir()  # empty (checked before the run)
            os.rename(tmp, out)
    except BaseException:
        with deferred_signals():
            shutil.rmtree(tmp, ignore_errors=True)
        raise
    return sorted(p for p in out.rglob("*") if p.is_file())


def finite_or_nan(v: float) -> float:
    """``v``, or NaN when it is not finite."""
    return v if math.isfinite(v) else math.nan
