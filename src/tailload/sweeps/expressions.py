"""The safe arithmetic evaluator of a sweep's derived parameters (never ``eval``).

An expression is parsed with :mod:`ast` and walked node by node: numbers, the
constants ``pi``, ``e``, ``tau``, dotted parameter paths, ``+ - * / ** % //``, unary
signs and the functions of :data:`FUNCTIONS`. Nothing else is accepted.
"""

from __future__ import annotations

import ast
import math
import re
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from tailload.sweeps.errors import SweepError

__all__ = [
    "evaluate_expression",
]

_FUNCTIONS: dict[str, Callable[..., Any]] = {
    "sqrt": np.sqrt,
    "exp": np.exp,
    "log": np.log,
    "log10": np.log10,
    "sin": np.sin,
    "cos": np.cos,
    "tan": np.tan,
    "asin": np.arcsin,
    "acos": np.arccos,
    "atan": np.arctan,
    "atan2": np.arctan2,
    "hypot": np.hypot,
    "abs": np.abs,
    "min": np.minimum,
    "max": np.maximum,
}


_BINOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: np.add,
    ast.Sub: np.subtract,
    ast.Mult: np.multiply,
    ast.Div: np.divide,
    ast.Pow: np.power,
    ast.Mod: np.mod,
    ast.FloorDiv: np.floor_divide,
}


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


# -- derived parameters: a small safe evaluator --------------------------------------------
_PATH_RE = re.compile(r"(?<![\w.])[A-Za-z_]\w*(?:\.\w+)+")


_CONSTANTS = {"pi": math.pi, "e": math.e, "tau": math.tau}


def _compile(expression: str, where: str) -> tuple[ast.Expression, dict[str, str]]:
    """Parse an expression; dotted paths become placeholders ``_p0``, ``_p1``..."""
    names: dict[str, str] = {}

    def sub(m: re.Match[str]) -> str:
        path = m.group(0)
        for k, v in names.items():
            if v == path:
                return k
        k = f"__p{len(names)}"
        names[k] = path
        return k

    text = _PATH_RE.sub(sub, expression)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise SweepError(f"{where}: not a valid expression: {expression!r}") from None
    for node in ast.walk(tree):
        ok = isinstance(
            node,
            (
                ast.Expression,
                ast.BinOp,
                ast.UnaryOp,
                ast.Constant,
                ast.Name,
                ast.Call,
                ast.Load,
                ast.operator,
                ast.unaryop,
            ),
        )
        if not ok:
            raise SweepError(f"{where}: '{type(node).__name__}' is not allowed in an expression")
        if isinstance(node, ast.BinOp) and type(node.op) not in _BINOPS:
            raise SweepError(f"{where}: operator '{type(node.op).__name__}' is not allowed")
        if isinstance(node, ast.UnaryOp) and not isinstance(node.op, (ast.UAdd, ast.USub)):
            raise SweepError(f"{where}: operator '{type(node.op).__name__}' is not allowed")
        if isinstance(node, ast.Constant) and not _is_number(node.value):
            raise SweepError(f"{where}: only numbers are allowed as constants, got {node.value!r}")
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS:
                fname = node.func.id if isinstance(node.func, ast.Name) else "?"
                raise SweepError(
                    f"{where}: unknown function '{fname}'; allowed: {', '.join(sorted(_FUNCTIONS))}"
                )
            if node.keywords:
                raise SweepError(f"{where}: keyword arguments are not allowed")
        if isinstance(node, ast.Name) and not (
            node.id in names or node.id in _CONSTANTS or node.id in _FUNCTIONS
        ):
            if node.id.startswith("__"):
                raise SweepError(f"{where}: references unknown parameter '{node.id}'")
            names[node.id] = node.id  # an auxiliary variable
    return tree, names


def evaluate_expression(
    expression: str, variables: Mapping[str, Any], *, where: str = "expression"
) -> Any:
    """Evaluate safe arithmetic of numbers and named values (no ``eval``).

    Parameters
    ----------
    expression : str
        ``+ - * / ** % //``, unary ``-``, parentheses, numbers, the constants ``pi``,
        ``e``, ``tau``, the functions ``sqrt exp log log10 sin cos tan asin acos atan
        atan2 hypot abs min max`` (element-wise), and dotted paths of ``variables``.
    variables : mapping
        Path -> number or array (arrays broadcast: one value per case).
    where : str
        Key named in error messages.

    Returns
    -------
    float or ndarray
        The value.

    Raises
    ------
    SweepError
        Unknown names or functions, disallowed syntax, or a non-finite result.
    """
    tree, names = _compile(expression, where)
    for path in names.values():
        if path not in variables:
            raise SweepError(f"{where}: references unknown parameter '{path}'")

    def ev(node: ast.AST) -> Any:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant):
            return float(node.value)  # type: ignore[arg-type]  # numbers only (checked in _compile)
        if isinstance(node, ast.Name):
            if node.id in names:
                return variables[names[node.id]]
            if node.id in _CONSTANTS:
                return _CONSTANTS[node.id]
            raise SweepError(f"{where}: '{node.id}' is a function, call it with arguments")
        if isinstance(node, ast.UnaryOp):
            v = ev(node.operand)
            return -v if isinstance(node.op, ast.USub) else +v
        if isinstance(node, ast.BinOp):
            return _BINOPS[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.Call):
            assert isinstance(node.func, ast.Name)
            return _FUNCTIONS[node.func.id](*[ev(a) for a in node.args])
        raise SweepError(f"{where}: '{type(node).__name__}' is not allowed")  # pragma: no cover

    try:
        with np.errstate(all="raise"):
            value = ev(tree)
    except FloatingPointError as exc:
        raise SweepError(f"{where}: arithmetic error in {expression!r} ({exc})") from None
    except TypeError as exc:
        raise SweepError(f"{where}: wrong arguments in {expression!r} ({exc})") from None
    if not np.all(np.isfinite(value)):
        raise SweepError(f"{where}: {expression!r} is not finite")
    return value
