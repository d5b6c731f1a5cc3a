"""Checks shared by the commands: bounded counts of options, outputs checked before any work,
and the signals that interrupt a command."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from functools import wraps
from typing import TYPE_CHECKING, Any

from tailload.cases.fields import COUNT_LIMITS

if TYPE_CHECKING:
    from pathlib import Path

__all__ = ["OPTION_LIMITS", "check_count_option", "interruptible", "named_by_case"]

#: Bounds ``(low, high)``, inclusive, of the command-line options that set a count: far
#: beyond any useful value, low enough that no option alone exhausts memory or time.
OPTION_LIMITS: dict[str, tuple[int, int]] = {
    option: bounds for option, bounds in COUNT_LIMITS.items() if option.startswith("--")
}


@contextlib.contextmanager
def named_by_case(case: Path) -> Iterator[None]:
    """Prefix the case file's name to a ``ValueError`` raised inside (``case.toml: key: ...``).

    For the computations of a command, whose errors name a key of the case but not the
    file, as the case parser's do.

    Parameters
    ----------
    case : Path
        The case file.
    """
    try:
        yield
    except ValueError as exc:
        raise ValueError(f"{case.name}: {exc}") from None


def check_count_option(value: int | None, option: str) -> int | None:
    """``value`` if it is within :data:`OPTION_LIMITS` of ``option`` (or None, not given).

    Raises
    ------
    ValueError
        ``--option: must be between LOW and HIGH, got VALUE``.
    """
    if value is None:
        return None
    low, high = OPTION_LIMITS[option]
    if not low <= value <= high:
        raise ValueError(f"{option}: must be between {low:,} and {high:,}, got {value:,}")
    return value


def interruptible(main: Callable[[Any], int]) -> Callable[[Any], int]:
    """Run a command's ``main`` with SIGTERM raised as an exception, like Ctrl-C
    (:func:`tailload.results.files.terminate_as_interrupt`): cleanup runs and no
    temporary file is left; the command line exits 143 (130 for Ctrl-C) with one line."""

    @wraps(main)
    def wrapped(args: Any) -> int:
        from tailload.results.files import terminate_as_interrupt

        with terminate_as_interrupt():
            return main(args)

    return wrapped
