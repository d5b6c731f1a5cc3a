"""Strict readers for values of parsed TOML tables; every error names the key.

Shared by :mod:`tailload.cases.tail_case`, :mod:`tailload.cases.actuated_case` and the sweep files
so that every file format of the project reports broken rules the same way.

Besides the typed field rules this module holds the limits every input file obeys
(``docs/guarantees.md``, "Bad input"): the file itself (:data:`MAX_FILE_BYTES`, a regular
file, UTF-8 with or without a byte-order mark, :data:`MAX_NESTING` levels of arrays and
tables), every number (:data:`MAX_MAGNITUDE`), every count (:func:`check_count`), and the
shape of messages built from user text (:func:`shown`, :func:`escape`).
"""

from __future__ import annotations

import difflib
import math
import os
import reprlib
import stat
import tomllib
import unicodedata
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = [
    "CaseError",
    "MAX_FILE_BYTES",
    "MAX_MAGNITUDE",
    "MAX_NESTING",
    "MAX_SHOWN",
    "COUNT_LIMITS",
    "check_count",
    "escape",
    "shown",
    "read_toml",
]

#: Largest input file (case, actuated case, sweep, sweep base) read [bytes]: 10 MB.
MAX_FILE_BYTES = 10_000_000

#: Deepest nesting of arrays and tables in an input file (the formats need 4 levels).
MAX_NESTING = 32

#: Largest magnitude of any number in an input file, and of the load estimate of a case
#: (:mod:`tailload.cases.limits`), in SI units. Far beyond any physical tail; it keeps
#: every product of a few such numbers, squares included, inside float64 (1.8e308).
MAX_MAGNITUDE = 1e100

#: Longest rendering of a user value (or key) inside a message [characters].
MAX_SHOWN = 80

#: Longest message of a :class:`CaseError` [characters]; longer ones are cut in the middle.
MAX_MESSAGE = 2000

#: Bounds ``(low, high)`` of every count of the input files and of the command-line
#: options that set a count; :func:`check_count` applies them.
COUNT_LIMITS: dict[str, tuple[int, int]] = {
    "trajectory.samples": (2, 20_000_000),
    "actuation.segments.count": (3, 360),
    "simulation.nodes": (3, 10_001),
    "--points": (1, 1_000),
    "--s-points": (2, 100_001),
    "--nodes": (3, 10_001),
    "--workers": (1, 1_024),
    "--chunk": (1, 10_000_000),
    "--internal-stride": (1, 20_000_000),
    "--internal-compression": (0, 9),
}


def escape(text: str) -> str:
    """``text`` with control, format (bidirectional overrides...) and other invisible
    characters written as ``\\xNN``/``\\uNNNN`` escapes, so that a message shows what the
    file holds and cannot reorder or erase the terminal's text."""
    out = []
    for ch in text:
        if unicodedata.category(ch)[0] in "CZ" and ch != " ":
            code = ord(ch)
            out.append(
                f"\\x{code:02x}"
                if code < 0x100
                else f"\\u{code:04x}"
                if code < 0x10000
                else f"\\U{code:08x}"
            )
        else:
            out.append(ch)
    return "".join(out)


def shown(value: Any, limit: int = MAX_SHOWN) -> str:
    """A user value for a message: its ``repr`` (a few levels and items of an array or
    table at most), escaped, at most ``limit`` characters (the middle cut out)."""
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        text = _number_text(value)
    else:
        text = _REPR.repr(value)
    return _cut(escape(text), limit)


def _number_text(value: int | float) -> str:
    if isinstance(value, int) and abs(value) >= 10**30:
        digits = int(abs(value).bit_length() * math.log10(2)) + 1
        return f"an integer of about {digits} digits"
    return repr(value)


_REPR = reprlib.Repr()
_REPR.maxlevel = 3
_REPR.maxlist = 6
_REPR.maxdict = 4
_REPR.maxstring = MAX_SHOWN
_REPR.maxother = MAX_SHOWN
_REPR.maxlong = 40


def _cut(text: str, limit: int) -> str:
    if len(text) <= limit:
        return text
    head = (limit - 3) * 2 // 3
    tail = limit - 3 - head
    return text[:head] + "..." + text[len(text) - tail :]


class CaseError(ValueError):
    """A case file or table breaks a rule; the message names the key.

    The message is made safe for a terminal whatever the file holds: control and
    bidirectional-override characters are escaped and a message longer than
    :data:`MAX_MESSAGE` characters is cut in the middle.
    """

    def __init__(self, message: object = "", *args: object) -> None:
        super().__init__(_cut(escape(str(message)), MAX_MESSAGE), *args)


def type_name(value: Any) -> str:
    """The TOML name of a value's type (for messages)."""
    return {bool: "boolean", str: "string", list: "array", dict: "table"}.get(
        type(value), type(value).__name__
    )


def magnitude_rule() -> str:
    """The words of the magnitude rule, for messages."""
    return f"must be between -{MAX_MAGNITUDE:g} and {MAX_MAGNITUDE:g} (docs/guarantees.md)"


def number(value: Any, key: str) -> float:
    """A finite real number (TOML integer or float, not boolean) of magnitude at most
    :data:`MAX_MAGNITUDE`."""
    if type(value) is float and -MAX_MAGNITUDE <= value <= MAX_MAGNITUDE:  # NaN falls through
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise CaseError(f"{key}: must be a number, got {type_name(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise CaseError(f"{key}: must be finite, got {value}")
    if abs(value) > MAX_MAGNITUDE:
        raise CaseError(f"{key}: {magnitude_rule()}, got {shown(value)}")
    return float(value)


def numbers(value: Any, key: str, length: int | None = None) -> list[float]:
    """An array of finite numbers, optionally of a given length."""
    if not isinstance(value, list):
        raise CaseError(f"{key}: must be an array of numbers, got {type_name(value)}")
    if length is not None and len(value) != length:
        raise CaseError(f"{key}: must have {length} values, got {len(value)}")
    if all(type(v) is float and -MAX_MAGNITUDE <= v <= MAX_MAGNITUDE for v in value):
        return list(value)  # what number() returns of each (NaN falls through)
    return [number(v, f"{key}[{i}]") for i, v in enumerate(value)]


def integer(value: Any, key: str, low: int | None = None, high: int | None = None) -> int:
    """A TOML integer (not boolean), optionally within ``[low, high]``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise CaseError(f"{key}: must be an integer, got {type_name(value)}")
    if low is not None and value < low:
        raise CaseError(f"{key}: must be an integer >= {low:,}, got {shown(value)}")
    if high is not None and value > high:
        raise CaseError(f"{key}: must be an integer <= {high:,}, got {shown(value)}")
    return value


def check_count(value: Any, option: str, low: int | None = None, high: int | None = None) -> int:
    """A count (an integer within bounds) of a file key or a command-line option.

    Parameters
    ----------
    value : int
        The count.
    option : str
        Its name in messages (``--points``, ``simulation.nodes``...); when ``low`` and
        ``high`` are not given, the bounds of :data:`COUNT_LIMITS` under this name.
    low, high : int, optional
        The bounds, inclusive.

    Returns
    -------
    int
        ``value``.

    Raises
    ------
    CaseError
        ``option: must be <= high, got value`` and the like.
    """
    if low is None and high is None:
        low, high = COUNT_LIMITS[option]
    return integer(value, option, low, high)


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


def tables(value: Any, key: str, most: int | None = None) -> list[dict[str, Any]]:
    """An array of tables (``[[key]]``), of at most ``most`` entries."""
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise CaseError(f"{key}: must be an array of tables ([[{key}]])")
    if most is not None and len(value) > most:
        raise CaseError(f"{key}: at most {most:,} entries, got {len(value):,}")
    return value


def check_keys(tbl: Mapping[str, Any], key: str, required: set[str], optional: set[str]) -> None:
    """No unknown keys (with a did-you-mean hint) and every required key present."""
    names = tbl.keys()
    allowed = required | optional
    if names <= allowed and required <= names:  # the usual case, without a loop
        return
    where = f"{key}." if key else ""
    for name in tbl:
        if name not in allowed:
            match = difflib.get_close_matches(name[:100], sorted(allowed), n=1, cutoff=0.6)
            hint = f" (did you mean '{match[0]}'?)" if match else ""
            raise CaseError(
                f"{where}{shown_key(name)}: unknown key{hint}; allowed: {', '.join(sorted(allowed))}"
            )
    for name in sorted(required):
        if name not in tbl:
            raise CaseError(f"{where}{name}: required key is missing")


def shown_key(name: str) -> str:
    """A key of the user's file for a message: escaped, at most :data:`MAX_SHOWN` characters."""
    return _cut(escape(str(name)), MAX_SHOWN)


def build(key: str, factory: Any, **kwargs: Any) -> Any:
    """Construct a data type, turning its ValueError into a CaseError under ``key``."""
    try:
        return factory(**kwargs)
    except CaseError:
        raise
    except ValueError as exc:
        raise CaseError(f"{key}.{exc}" if key else str(exc)) from None


# -- reading files -------------------------------------------------------------------------
def read_toml(path: str | Path, what: str = "case file") -> dict[str, Any]:
    """Read a TOML input file into a table, refusing anything but a modest text file.

    The file must be a regular file (not a directory, FIFO, device or socket) of at most
    :data:`MAX_FILE_BYTES` bytes, UTF-8 (a leading byte-order mark is accepted), valid TOML,
    and nest arrays and tables at most :data:`MAX_NESTING` levels deep.

    Parameters
    ----------
    path : str or Path
        The file.
    what : str
        What the file is, for messages (``case file``, ``sweep file``).

    Raises
    ------
    CaseError
        Naming the file and the rule.
    """
    p = Path(path)
    name = shown_key(str(p))
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise CaseError(f"{name}: file not found") from None
    except IsADirectoryError:
        raise CaseError(f"{name}: is a directory, not a {what}") from None
    except OSError as exc:
        raise CaseError(f"{name}: cannot read ({exc.strerror})") from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise CaseError(f"{name}: is a directory, not a {what}")
        if not stat.S_ISREG(info.st_mode):
            raise CaseError(
                f"{name}: not a regular file (a FIFO, device or socket); a {what} must be a "
                "regular file"
            )
        if info.st_size > MAX_FILE_BYTES:
            raise CaseError(
                f"{name}: {info.st_size:,} bytes, more than the {MAX_FILE_BYTES:,} bytes a "
                f"{what} may have"
            )
        with os.fdopen(fd, "rb", closefd=True) as f:
            fd = -1
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise CaseError(f"{name}: cannot read ({exc.strerror or exc})") from None
    finally:
        if fd >= 0:
            os.close(fd)
    if len(data) > MAX_FILE_BYTES:
        raise CaseError(f"{name}: more than the {MAX_FILE_BYTES:,} bytes a {what} may have")
    return parse_toml(data, name, what)


def parse_toml(data: bytes, name: str = "input", what: str = "case file") -> dict[str, Any]:
    """Parse TOML bytes (UTF-8, optional byte-order mark) with the limits of :func:`read_toml`."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError:
        raise CaseError(f"{name}: not a text file (a {what} must be UTF-8 TOML)") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseError(f"{name}: invalid TOML: {exc}") from None
    except RecursionError:
        raise CaseError(
            f"{name}: arrays or tables nested too deeply (at most {MAX_NESTING} levels)"
        ) from None
    check_nesting(raw, name)
    return raw


def check_nesting(value: Any, name: str, most: int = MAX_NESTING) -> None:
    """Refuse arrays and tables nested more than ``most`` levels (checked without recursion)."""
    stack: list[tuple[Any, int]] = [(value, 0)]
    while stack:
        item, depth = stack.pop()
        children: list[Any]
        if isinstance(item, dict):
            children = list(item.values())
        elif isinstance(item, list):
            children = item
        else:
            continue
        if depth >= most:
            raise CaseError(f"{name}: arrays or tables nested too deeply (at most {most} levels)")
        stack.extend((child, depth + 1) for child in children)


#: Longest name of a case or sweep [characters].
MAX_NAME = 200


def check_name(value: Any, key: str) -> str:
    """A name (of a case, a sweep): a non-empty string of printable characters, at most
    :data:`MAX_NAME` long (names are printed and written to file names and attributes)."""
    if not isinstance(value, str) or not value.strip():
        raise CaseError(f"{key}: must be a non-empty string, got {type_name(value)}")
    if len(value) > MAX_NAME:
        raise CaseError(f"{key}: at most {MAX_NAME} characters, got {len(value):,}")
    if escape(value) != value:
        raise CaseError(
            f"{key}: must be printable text (no control, format or bidirectional characters), "
            f"got {shown(value)}"
        )
    return value
