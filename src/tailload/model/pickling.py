"""Pickling of the frozen, slotted dataclasses of the model: their values in field order.

The state is the one :mod:`dataclasses` gives such a class (Python 3.11: a list of the
field values), so pickles made either way load either way; only the fields are not looked
up again for every object. Sweeps pickle every case to hand it to their workers. A class
takes both functions in its body (``__getstate__ = getstate``, ``__setstate__ =
setstate``); it must not have slotted subclasses (their own ``__slots__`` would hide the
fields of the class).
"""

from __future__ import annotations

from typing import Any

__all__ = ["getstate", "setstate"]


def getstate(obj: Any) -> list[Any]:
    """The values of ``obj``'s fields, in the order of its ``__slots__`` (the fields')."""
    return [getattr(obj, name) for name in obj.__slots__]


def setstate(obj: Any, state: list[Any]) -> None:
    """Set the fields of ``obj`` (frozen) from the values :func:`getstate` gave."""
    for name, value in zip(obj.__slots__, state):
        object.__setattr__(obj, name, value)
