"""Strict readers for values of parsed TOML tables; every error names the key.

Shared by :mod:`tailload.cases.tail_case`, :mod:`tailload.cases.actuated_case` and the sweep files
so that every file format of the project reports broken rules the same way.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping
from typing import Any


class CaseError(ValueError):
    """A case file or table breaks a rule; the message names the key."""


def type_name(value: Any) -> str:
    """The TOML name of a value's type (for messages)."""
    return {bool: "boolean", str: "string", list: "array", dict: "table"}.get(
        type(value), type(value).__name__
    )


def number(value: Any, key: str) -> float:
    """A finite real number (TOML integer or float, not boolean)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CaseError(f"{key}: must be a number, got {type_name(value)}")
    out = float(value)
    if not math.isfinite(out):
        raise CaseError(f"{key}: must be finite, got {value}")
    return out


def numbers(value: Any, key: str, length: int | None = None) -> list[float]:
    """An array of finite numbers, optionally of a given length."""
    if not isinstance(value, list):
        raise CaseError(f"{key}: must be an array of numbers, got {type_name(value)}")
    if length is not None and len(value) != length:
        raise CaseError(f"{key}: must have {length} values, got {len(value)}")
    return [number(v, f"{key}[{i}]") for i, v in enumerate(value)]


def integer(value: Any, key: str) -> int:
    """A TOML integer (not boolean)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise CaseError(f"{key}: must be an integer, got {type_name(value)}")
    return value


def string(value: Any, key: str) -> str:
    """A TOML string."""
    if not isinstance(value, str):
        raise CaseError(f"{key}: must be a string, got {type_name(value)}")
    return value


def table(value: Any, key: str) -> dict[str, Any]:
    """A TOML table."""
    if not isinstance(value, dict):
        raise CaseError(f"{key}: must be a table, got {type_name(value)}")
    return value


def tables(value: Any, key: str) -> list[dict[str, Any]]:
    """An array of tables (``[[key]]``)."""
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise CaseError(f"{key}: must be an array of tables ([[{key}]])")
    return value


def check_keys(tbl: Mapping[str, Any], key: str, required: set[str], optional: set[str]) -> None:
    """No unknown keys (with a did-you-mean hint) and every required key present."""
    allowed = required | optional
    where = f"{key}." if key else ""
    for name in tbl:
        if name not in allowed:
            match = difflib.get_close_matches(name, sorted(allowed), n=1, cutoff=0.6)
            hint = f" (did you mean '{match[0]}'?)" if match else ""
            raise CaseError(
                f"{where}{name}: unknown key{hint}; allowed: {', '.join(sorted(allowed))}"
            )
    for name in sorted(required):
        if name not in tbl:
            raise CaseError(f"{where}{name}: required key is missing")


def build(key: str, factory: Any, **kwargs: Any) -> Any:
    """Construct a data type, turning its ValueError into a CaseError under ``key``."""
    try:
        return factory(**kwargs)
    except CaseError:
        raise
    except ValueError as exc:
        raise CaseError(f"{key}.{exc}" if key else str(exc)) from None
