"""The safe arithmetic evaluator of a sweep's derived parameters (never ``eval``).

An expression is parsed with :mod:`ast` and walked node by node: numbers, the
constants ``pi``, ``e``, ``tau``, dotted parameter paths, ``+ - * / ** % //``, unary
signs and the functions of :data:`_FUNCTIONS`. Nothing else is accepted.

Every function takes exactly its documented number of arguments (:data:`ARITY`; ``min``
and ``max`` two or more), checked when the expression is compiled, and none can write
into its arguments: the values of other parameters are passed as read-only copies and
no output array is ever given. An expression is at most :data:`MAX_LENGTH` characters,
nests at most :data:`MAX_DEPTH` levels, and its literals are at most
:data:`~tailload.cases.fields.MAX_MAGNITUDE` in magnitude.
"""

from __future__ import annotations

import ast
import math
import re
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from tailload.cases.fields import MAX_MAGNITUDE, shown
from tailload.sweeps.errors import SweepError

__all__ = [
    "ARITY",
    "MAX_DEPTH",
    "MAX_LENGTH",
    "evaluate_expression",
    "compile_expression",
]

#: Longest expression [characters].
MAX_LENGTH = 1000

#: Deepest nesting of an expression (operators, signs, calls, parentheses).
MAX_DEPTH = 50


def _unary(f: Callable[..., Any]) -> Callable[[Any], Any]:
    return lambda x: f(x)


def _binary(f: Callable[..., Any]) -> Callable[[Any, Any], Any]:
    return lambda x, y: f(x, y)


def _fold(f: Callable[..., Any]) -> Callable[..., Any]:
    def folded(*args: Any) -> Any:
        out = f(args[0], args[1])
        for arg in args[2:]:
            out = f(out, arg)
        return out

    return folded


# each wrapper passes exactly its arguments: a ufunc's extra positional argument would be
# its output array (written in place), so no ufunc is ever called with user arguments
_FUNCTIONS: dict[str, Callable[..., Any]] = {
    "sqrt": _unary(np.sqrt),
    "exp": _unary(np.exp),
    "log": _unary(np.log),
    "log10": _unary(np.log10),
    "sin": _unary(np.sin),
    "cos": _unary(np.cos),
    "tan": _unary(np.tan),
    "asin": _unary(np.arcsin),
    "acos": _unary(np.arccos),
    "atan": _unary(np.arctan),
    "atan2": _binary(np.arctan2),
    "hypot": _binary(np.hypot),
    "abs": _unary(np.abs),
    "min": _fold(np.minimum),
    "max": _fold(np.maximum),
}

#: Arguments of each function: ``(fewest, most)``; ``None``: no upper limit.
ARITY: dict[str, tuple[int, int | None]] = {
    **{name: (1, 1) for name in _FUNCTIONS},
    "atan2": (2, 2),
    "hypot": (2, 2),
    "min": (2, None),
    "max": (2, None),
}


def _arity_text(name: str) -> str:
    low, high = ARITY[name]
    if high is None:
        return f"{low} or more arguments"
    return f"{low} argument" + ("s" if low != 1 else "") if low == high else f"{low}..{high}"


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


def compile_expression(expression: str, where: str) -> tuple[ast.Expression, dict[str, str]]:
    """Parse and check an expression; dotted paths become placeholders ``__p0``, ``__p1``...

    Parameters
    ----------
    expression : str
        The expression (the safe arithmetic of :func:`evaluate_expression`).
    where : str
        The key it comes from, named in every error.

    Returns
    -------
    tree : ast.Expression
        The checked syntax tree.
    names : dict
        Placeholder -> the dotted path it stands for (the parameters it reads).

    Raises
    ------
    SweepError
        If it is too long or too deep, or uses anything but the allowed operators,
        functions and constants.
    """
    names: dict[str, str] = {}

    def sub(m: re.Match[str]) -> str:
        path = m.group(0)
        for k, v in names.items():
            if v == path:
                return k
        k = f"__p{len(names)}"
        names[k] = path
        return k

    if len(expression) > MAX_LENGTH:
        raise SweepError(
            f"{where}: an expression has at most {MAX_LENGTH:,} characters, got {len(expression):,}"
        )
    text = _PATH_RE.sub(sub, expression)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError):
        raise SweepError(f"{where}: not a valid expression: {shown(expression)}") from None
    except (RecursionError, MemoryError):
        raise SweepError(
            f"{where}: expression nested too deeply (at most {MAX_DEPTH} levels)"
        ) from None
    _check_depth(tree, where)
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
            raise SweepError(
                f"{where}: only numbers are allowed as constants, got {shown(node.value)}"
            )
        if isinstance(node, ast.Constant) and not abs(node.value) <= MAX_MAGNITUDE:  # type: ignore[arg-type]  # a number (checked above)
            raise SweepError(
                f"{where}: the number {shown(node.value)} is out of range; numbers must be "
                f"between -{MAX_MAGNITUDE:g} and {MAX_MAGNITUDE:g}"
            )
        if isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS:
                fname = node.func.id if isinstance(node.func, ast.Name) else "?"
                raise SweepError(
                    f"{where}: unknown function '{fname}'; allowed: {', '.join(sorted(_FUNCTIONS))}"
                )
            if node.keywords:
                raise SweepError(f"{where}: keyword arguments are not allowed")
            low, high = ARITY[node.func.id]
            n = len(node.args)
            if (
                any(isinstance(a, ast.Starred) for a in node.args)
                or n < low
                or (high is not None and n > high)
            ):
                raise SweepError(
                    f"{where}: {node.func.id}() takes {_arity_text(node.func.id)}, got {n}"
                )
        if isinstance(node, ast.Name) and not (
            node.id in names or node.id in _CONSTANTS or node.id in _FUNCTIONS
        ):
            if node.id.startswith("__"):
                raise SweepError(f"{where}: references unknown parameter '{node.id}'")
            names[node.id] = node.id  # an auxiliary variable
    return tree, names


def _check_depth(tree: ast.AST, where: str) -> None:
    """Refuse an expression nested more than :data:`MAX_DEPTH` levels (no recursion)."""
    stack = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_DEPTH:
            raise SweepError(f"{where}: expression nested too deeply (at most {MAX_DEPTH} levels)")
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))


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
    tree, names = compile_expression(expression, where)
    for path in names.values():
        if path not in variables:
            raise SweepError(f"{where}: references unknown parameter {shown(path)}")
    # read-only copies: nothing an expression does can change another parameter
    values = {path: _frozen(variables[path]) for path in names.values()}

    def ev(node: ast.AST) -> Any:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant):
            return float(node.value)  # type: ignore[arg-type]  # numbers only (checked in compile_expression)
        if isinstance(node, ast.Name):
            if node.id in names:
                return values[names[node.id]]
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
    except (FloatingPointError, OverflowError, ZeroDivisionError) as exc:
        raise SweepError(f"{where}: arithmetic error in {shown(expression)} ({exc})") from None
    except (TypeError, ValueError) as exc:
        raise SweepError(f"{where}: wrong arguments in {shown(expression)} ({exc})") from None
    if not np.all(np.isfinite(value)):
        raise SweepError(f"{where}: {shown(expression)} is not finite")
    return value


def _frozen(value: Any) -> Any:
    """A read-only copy of an array (numbers are passed as they are)."""
    if isinstance(value, np.ndarray):
        out = np.array(value, dtype=float, copy=True)
        out.flags.writeable = False
        return out
    return value
