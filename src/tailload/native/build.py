"""Build the kernels ahead of time: one extension module, numba's ``pycc``, this CPU.

:func:`build` takes numba's kernels after they have run (their compiled signatures are
what gets exported) and writes the module and its manifest into
:func:`tailload.native.ahead.cache_dir`, both at once (written beside, then renamed).
Every export is a small function that calls the kernel: numba compiles the kernel with
its own options (fast-math contractions, error model) and links its machine code in, so
the export computes what the just-in-time kernel computes, bit for bit.

Needs numba with its ``numba.pycc`` module (deprecated upstream; when it is gone,
:class:`BuildError` says so and every kernel keeps running just in time), setuptools
and a C compiler.
"""

from __future__ import annotations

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

__all__ = ["BuildError", "build", "check_tools", "describe_type", "workspace_in"]


class BuildError(RuntimeError):
    """The module cannot be built here (no ``numba.pycc``, setuptools or C compiler)."""


def describe_type(ty: Any) -> str | None:
    """:func:`tailload.native.ahead.describe` of a numba type (None: not exportable)."""
    import numpy as np
    from numba.core import types

    if isinstance(ty, types.Literal):  # a constant of a call inside compiled code
        return None
    if isinstance(ty, types.Array):
        if ty.layout not in ("C", "F", "A"):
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
    *,
    log: Callable[[str], None] | None = None,
) -> tuple[Path, dict[str, int]]:
    """Compile every signature the kernels have been compiled for into one module.

    Parameters
    ----------
    kernels : dict
        Qualified name -> numba dispatcher (run at least once: its compiled signatures
        are exported; those with argument types :func:`describe_type` cannot express are
        left to the just-in-time kernel).
    log : callable, optional
        Receives progress lines.

    Returns
    -------
    path : Path
        The extension module written.
    counts : dict
        Exports per kernel.

    Raises
    ------
    BuildError
        Missing tools, a kernel never compiled, or a failed compilation (message
        included); nothing is left in the cache directory then.
    """
    say = log or (lambda _line: None)
    CC = check_tools()
    key = fingerprint()
    name, library, manifest = module_paths(key)
    workspace = workspace_in(library.parent)
    exports: dict[str, list[dict[str, str]]] = {}
    counts: dict[str, int] = {}
    with workspace as tmp:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cc = CC(name)
        cc.output_dir = tmp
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
        built = Path(tmp) / library.name
        if not built.is_file():
            raise BuildError(f"compilation wrote no {library.name}")
        say(f"compiled in {time.perf_counter() - start:.1f} s")
        meta = {
            "version": MANIFEST_VERSION,
            "key": key,
            "module": name,
            "python": sys.version.split()[0],
            "numba": _numba_version(),
            "cpu": _cpu(),
            "built": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "exports": exports,
        }
        staged = Path(tmp) / manifest.name
        staged.write_text(json.dumps(meta, indent=1))
        os.replace(built, library)  # the module first, its manifest last: used only whole
        os.replace(staged, manifest)
    return library, counts


def _numba_version() -> str:
    import numba

    return str(numba.__version__)
