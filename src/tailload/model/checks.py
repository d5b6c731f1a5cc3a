"""Small validators shared by the data types; every error names the field and the rule."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def _is_real(value: Any) -> bool:
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def check_finite(name: str, value: Any) -> None:
    """Raise ValueError unless ``value`` (a number or an array) is real and finite."""
    if type(value) is float and math.isfinite(value):
        return
    if _is_real(value):
        if not math.isfinite(float(value)):
            raise ValueError(f"{name}: must be a finite number, got {value}")
        return
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"{name}: must be real numbers, got {arr.dtype}")
    if arr.size <= _FEW:  # as Python numbers: a third of numpy's time for small arrays
        finite = all(map(math.isfinite, arr.ravel().tolist()))
    else:
        finite = bool(np.isfinite(arr).all())
    if not finite:
        raise ValueError(f"{name}: must be finite (no NaN or infinity)")


#: Arrays up to this size are checked by :func:`check_finite` as Python numbers.
_FEW = 64


def check_real(name: str, value: Any) -> None:
    """Raise ValueError unless ``value`` is a real, finite number."""
    if type(value) is float and math.isfinite(value):
        return
    if not _is_real(value):
        raise ValueError(f"{name}: must be a number, got {type(value).__name__}")
    check_finite(name, value)


def check_positive(name: str, value: Any) -> None:
    """Raise ValueError unless ``value`` is a finite number > 0."""
    check_real(name, value)
    if not float(value) > 0.0:
        raise ValueError(f"{name}: must be > 0, got {value}")


def check_nonnegative(name: str, value: Any) -> None:
    """Raise ValueError unless ``value`` is a finite number >= 0."""
    check_real(name, value)
    if not float(value) >= 0.0:
        raise ValueError(f"{name}: must be >= 0, got {value}")
