"""Build the kernels ahead of time: one extension module, numba's ``pycc``, this CPU.

:func:`build` takes numba's kernels after they have run (their compiled signatures are
what gets exported) and writes the module and its manifest into a staging directory
inside :func:`tailload.native.ahead.cache_dir`, where they can be checked before
:func:`publish` renames them into place.
Every export is a small function that calls the kernel: numba compiles the kernel with
its own options (fast-math contractions, error model) and links its machine code in, so
the export computes what the just-in-time kernel computes, bit for bit.

Needs numba with its ``numba.pycc`` module (deprecated upstream; when it is gone,
:class:`BuildError` says so and every kernel keeps running just in time), setuptools
and a C compiler.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tailload.native.ahead import MANIFEST_VERSION, _cpu, fingerprint, module_paths

__all__ = [
    "BuildError",
    "build",
    "check_tools",
    "describe_type",
    "publish",
    "remove_stale",
    "workspace_in",
]


class BuildError(RuntimeError):
    """The module cannot be built here (no ``numba.pycc``, setuptools or C compiler)."""


def describe_type(ty: Any) -> str | None:
    """:func:`tailload.native.ahead.describe` of a numba type (None: not exportable)."""
    import numpy as np
    from numba.core import types

    if isinstance(ty, types.Literal):  # a constant of a call inside compiled code
        return None
    if isinstance(ty, (types.NamedTuple, types.NamedUniTuple, types.Record, types.EnumMember)):
        return None  # described as None by describe() too: such calls run under numba
    if isinstance(ty, types.Array):
        if ty.layout not in ("C", "F", "A") or not isinstance(
            ty.dtype, (types.Boolean, types.Integer, types.Float)
        ):
            return None
        return (
            f"{np.dtype(str(ty.dtype)).str}{ty.ndim}{ty.layout}"
            f"{'' if ty.mutable else 'r'}{'' if ty.aligned else 'u'}"
        )
    if isinstance(ty, types.Boolean):
        return "?"
    if isinstance(ty, (types.Integer, types.Float)):
        try:
            return np.dtype(str(ty)).str
        except TypeError:
            return None
    if isinstance(ty, types.BaseTuple):
        parts = [describe_type(t) for t in ty.types]  # type: ignore[attr-defined]
        if any(p is None for p in parts):
            return None
        return "(" + ",".join(parts) + ")"  # type: ignore[arg-type]
    return None


def _caller(kernel: Any, n_args: int) -> Callable[..., Any]:
    """A function of ``n_args`` arguments returning ``kernel(*args)`` (what gets exported)."""
    names = ", ".join(f"a{i}" for i in range(n_args))
    namespace: dict[str, Any] = {"kernel": kernel, "__name__": "tailload_native_exports"}
    exec(f"def export({names}):\n    return kernel({names})\n", namespace)  # noqa: S102
    export: Callable[..., Any] = namespace["export"]
    return export


def check_tools() -> Any:
    """numba's ``CC`` class, or :class:`BuildError` naming what is missing."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # pycc's pending deprecation
            from numba.pycc import CC
    except ImportError as exc:
        raise BuildError(
            f"numba's ahead-of-time compiler (numba.pycc) is not available ({exc}); "
            "the kernels keep running compiled just in time"
        ) from exc
    try:
        import setuptools  # noqa: F401  (pycc compiles its C glue through it)
    except ImportError as exc:
        raise BuildError("building needs setuptools: pip install setuptools") from exc
    compilers = [os.environ.get("CC", ""), "cc", "gcc", "clang"]
    if not any(c and shutil.which(c.split()[0]) for c in compilers):
        raise BuildError("building needs a C compiler (cc, gcc or clang) on PATH")
    return CC


def workspace_in(directory: Path) -> tempfile.TemporaryDirectory[str]:
    """A temporary directory inside ``directory`` (created), or :class:`BuildError`."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        return tempfile.TemporaryDirectory(dir=directory, prefix=".build-")
    except OSError as exc:
        raise BuildError(
            f"cannot write the cache directory {directory} ({exc.strerror or exc}); "
            "set TAILLOAD_CACHE_DIR to a writable directory"
        ) from exc


def build(
    kernels: dict[str, Any],
    staging: Path,
    *,
    log: Callable[[str], None] | None = None,
) -> dict[str, int]:
    """Compile every signature the kernels have been compiled for into one module.

    The module and its manifest are written into ``staging`` under their final names
    (:func:`tailload.native.ahead.module_paths`), so that a process whose cache directory
    is ``staging`` uses them; :func:`publish` then moves them into the cache directory.

    Parameters
    ----------
    kernels : dict
        Qualified name -> numba dispatcher (run at least once: its compiled signatures
        are exported; those with argument types :func:`describe_type` cannot express are
        left to the just-in-time kernel).
    staging : Path
        An empty directory on the cache directory's file system (:func:`workspace_in`).
    log : callable, optional
        Receives progress lines.

    Returns
    -------
    dict
        Exports per kernel.

    Raises
    ------
    BuildError
        Missing tools, a kernel never compiled, or a failed compilation (message
        included).
    """
    say = log or (lambda _line: None)
    CC = check_tools()
    key = fingerprint()
    name, library, manifest = module_paths(key)
    exports: dict[str, list[dict[str, str]]] = {}
    counts: dict[str, int] = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cc = CC(name)
    work = staging / ".pycc"
    work.mkdir()
    cc.output_dir = str(work)
    cc.target_cpu = "host"
    cc.verbose = False
    index = 0
    for qualname, dispatcher in kernels.items():
        signatures = list(dispatcher.nopython_signatures)
        if not signatures:
            raise BuildError(f"{qualname}: never compiled, nothing to export")
        entries = []
        for sig in signatures:
            parts = [describe_type(a) for a in sig.args]
            if any(p is None for p in parts):
                continue
            args = "(" + ",".join(parts) + ")"  # type: ignore[arg-type]
            symbol = f"k{index}"
            index += 1
            cc.export(symbol, sig.return_type(*sig.args))(_caller(dispatcher, len(sig.args)))
            entries.append({"symbol": symbol, "args": args})
        exports[qualname] = entries
        counts[qualname] = len(entries)
    if index == 0:
        raise BuildError("no kernel was compiled for argument types that can be exported")
    say(f"compiling {index} exports of {len(kernels)} kernels for this CPU")
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cc.compile()
    except Exception as exc:  # noqa: BLE001 - the compiler's own message, whatever it is
        raise BuildError(f"compilation failed: {type(exc).__name__}: {exc}") from exc
    built = work / library.name
    if not built.is_file():
        raise BuildError(f"compilation wrote no {library.name}")
    say(f"compiled in {time.perf_counter() - start:.1f} s")
    os.replace(built, staging / library.name)
    meta = {
        "version": MANIFEST_VERSION,
        "key": key,
        "module": name,
        "library_sha256": hashlib.sha256((staging / library.name).read_bytes()).hexdigest(),
        "package": str(Path(__file__).resolve().parents[1]),
        "python": sys.version.split()[0],
        "numba": _numba_version(),
        "cpu": _cpu(),
        "built": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "exports": exports,
    }
    (staging / manifest.name).write_text(json.dumps(meta, indent=1))
    return counts


def publish(staging: Path) -> Path:
    """Move the module built in ``staging`` into the cache directory; its path there.

    The module first, its manifest last (a manifest names its module's SHA-256, so a
    module without its own manifest is never used).
    """
    _name, library, manifest = module_paths()
    os.replace(staging / library.name, library)
    os.replace(staging / manifest.name, manifest)
    return library


def remove_stale(directory: Path) -> int:
    """Delete the modules in ``directory`` built from this installation for another key.

    Only modules whose manifest names this package directory and another key go (those
    of other installations sharing the cache stay). Returns how many were deleted.
    """
    current = module_paths()[0]
    package = str(Path(__file__).resolve().parents[1])
    removed = 0
    for manifest in directory.glob("tailload_native_*.json"):
        if manifest.stem == current:
            continue
        try:
            meta = json.loads(manifest.read_text())
        except (OSError, ValueError):
            continue
        if not isinstance(meta, dict) or meta.get("package") != package:
            continue
        for path in directory.glob(f"{manifest.stem}.*"):
            path.unlink(missing_ok=True)
        removed += 1
    return removed


def _numba_version() -> str:
    import numba

    return str(numba.__version__)
