"""Kernels compiled ahead of time: found, checked and called without importing numba.

numba compiles the kernels on first use and keeps their machine code on disk; every
later process still pays for numba itself (its import, its type system, its check for a
BLAS: about a second on a 2 GHz core) before the first kernel runs. ``tailload compile``
builds the same kernels into one extension module in the cache directory
(:func:`cache_dir`), for this machine's CPU; :func:`function` hands the callers that
module's functions instead, and numba is not imported at all.

The module is used only when it is current: built from the kernel sources of this
installation (:data:`KERNEL_SOURCES`, by SHA-256), for this CPU (its model and feature
flags), this Python, this platform, this numpy and numba (:func:`fingerprint`), and the
module file must be the one its manifest describes (SHA-256). A call goes to it only when
its arguments have exactly the types an export was built for (:func:`describe`: dtype,
dimensions, memory layout, writability and alignment of every array, through nested
tuples); any other call goes to numba's just-in-time kernel, as without the module. This
check is the only one: an export itself reads whatever it is given as the types it was
built for.
An export only calls numba's compiled kernel (with that kernel's own compiler options),
so its results are bit for bit those of the just-in-time kernel.

Switches: ``TAILLOAD_NO_AOT=1`` ignores the module; ``TAILLOAD_NO_NUMBA=1`` runs every
kernel as plain Python (and so ignores it too); ``TAILLOAD_CACHE_DIR`` moves the cache.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.machinery
import importlib.util
import json
import os
import platform
import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "KERNEL_SOURCES",
    "Ahead",
    "cache_dir",
    "describe",
    "enabled",
    "fingerprint",
    "function",
    "loaded",
    "module_paths",
    "resolve",
]

#: The files (under the ``tailload`` package) whose functions numba compiles: the key of
#: a built module hashes them, so an edit of any makes the module stale.
KERNEL_SOURCES = (
    "model/loading_kernel.py",
    "model/loading_tiles.py",
    "actuated/rod_kernels.py",
    "actuated/rod_stepping.py",
    "sweeps/metrics.py",
)

#: Version of the manifest written beside a built module.
MANIFEST_VERSION = 2

#: numba's settings that change the machine code it generates (part of the key).
CODEGEN_VARIABLES = (
    "NUMBA_OPT",
    "NUMBA_CPU_NAME",
    "NUMBA_CPU_FEATURES",
    "NUMBA_BOUNDSCHECK",
    "NUMBA_LOOP_VECTORIZE",
    "NUMBA_SLP_VECTORIZE",
    "NUMBA_ENABLE_AVX",
    "NUMBA_FASTMATH",
)

_PACKAGE = Path(__file__).resolve().parents[1]


def enabled() -> bool:
    """Whether a built module may be used (neither ``TAILLOAD_NO_AOT`` nor ``TAILLOAD_NO_NUMBA``)."""
    return not (os.environ.get("TAILLOAD_NO_AOT") or os.environ.get("TAILLOAD_NO_NUMBA"))


def cache_dir() -> Path:
    """Where built modules are kept: ``TAILLOAD_CACHE_DIR``, else ``$XDG_CACHE_HOME/tailload``
    (``~/.cache/tailload``)."""
    explicit = os.environ.get("TAILLOAD_CACHE_DIR")
    if explicit:
        return Path(explicit).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base).expanduser() / "tailload"


def _cpu() -> str:
    """This CPU's model and feature flags (``/proc/cpuinfo``), or what ``platform`` knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            text = f.read()
    except OSError:
        return f"{platform.machine()} {platform.processor()}"
    first = text.split("\n\n", 1)[0]
    keep = ("model name", "flags", "vendor_id", "cpu family", "model", "Features", "CPU part")
    lines = [ln for ln in first.splitlines() if ln.split(":", 1)[0].strip() in keep]
    return "\n".join(sorted(lines)) or f"{platform.machine()} {platform.processor()}"


@functools.cache
def fingerprint() -> str:
    """SHA-256 of the kernel sources, the CPU, the Python, the platform, numpy, numba and
    llvmlite, and numba's code-generation settings (hex)."""
    h = hashlib.sha256()
    for rel in KERNEL_SOURCES:
        h.update(rel.encode())
        h.update((_PACKAGE / rel).read_bytes())
    h.update(_cpu().encode())
    h.update(sys.implementation.cache_tag.encode())
    h.update(importlib.machinery.EXTENSION_SUFFIXES[0].encode())
    h.update(platform.machine().encode())
    h.update(platform.system().encode())
    h.update(np.__version__.encode())  # the module is built against this numpy's C interface
    h.update((_PACKAGE / "native" / "build.py").read_bytes())  # how the exports are made
    for dist in ("numba", "llvmlite"):  # the compiler that made the machine code
        h.update(f"{dist} {_version(dist)}".encode())
    for var in CODEGEN_VARIABLES:
        h.update(f"{var}={os.environ.get(var, '')}".encode())
    return h.hexdigest()


def _version(dist: str) -> str:
    """The installed version of the package ``dist`` (a top-level import name that is also
    its distribution's), or ``"absent"``.

    Read from the ``NAME-VERSION.dist-info`` directory beside the package, found without
    importing it; ``importlib.metadata`` only where there is not exactly one (its import,
    with the e-mail parser it reads metadata with, costs every command about 40 ms).
    """
    try:
        spec = importlib.util.find_spec(dist)
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.submodule_search_locations:
        for where in spec.submodule_search_locations:
            found = list(Path(where).parent.glob(f"{dist}-*.dist-info"))
            if len(found) == 1:
                return found[0].name[len(dist) + 1 : -len(".dist-info")]
    from importlib import metadata

    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "absent"


def module_paths(key: str | None = None) -> tuple[str, Path, Path]:
    """Module name, extension file and manifest of the module built for ``key``."""
    key = key or fingerprint()
    name = f"tailload_native_{key[:20]}"
    directory = cache_dir()
    return (
        name,
        directory / f"{name}{importlib.machinery.EXTENSION_SUFFIXES[0]}",
        directory / f"{name}.json",
    )


#: Bits of ``ndarray.flags.num``: C-contiguous, Fortran-contiguous, aligned, writeable.
_C, _F, _ALIGNED, _WRITEABLE = 0x1, 0x2, 0x100, 0x400
_INTP = np.dtype(np.intp).str
_INTP_RANGE = (int(np.iinfo(np.intp).min), int(np.iinfo(np.intp).max))
_FLOAT = np.dtype(np.float64).str
#: numpy scalar types described by their dtype (any other scalar goes to numba).
_NUMPY_SCALARS = frozenset(
    (
        np.float64,
        np.float32,
        np.int64,
        np.int32,
        np.int16,
        np.int8,
        np.uint64,
        np.uint32,
        np.uint16,
        np.uint8,
    )
)


_FLAG_BITS = _C | _F | _ALIGNED | _WRITEABLE
#: :func:`describe` of arrays by (dtype's id, dimensions, flag bits), with the dtype itself
#: (so that its id cannot be reused while the entry exists): each string is built once.
_ARRAYS: dict[tuple[int, int, int], tuple[np.dtype[Any], str | None]] = {}


def _array_code(dtype: np.dtype[Any], ndim: int, bits: int) -> str | None:
    if dtype.fields is not None or dtype.subdtype is not None or dtype.hasobject:
        return None
    layout = "C" if bits & _C else "F" if bits & _F else "A"
    return f"{dtype.str}{ndim}{layout}{'' if bits & _WRITEABLE else 'r'}{'' if bits & _ALIGNED else 'u'}"


def describe(value: Any) -> str | None:
    """The type of an argument as numba would type it, as a string; None if not supported.

    Arrays: dtype, dimensions, layout (``C``, ``F``, ``A``, as numba picks it), then
    ``r`` if read-only and ``u`` if unaligned (numba types an unaligned array as an aligned
    one; no export is built for it, so such a call always runs under numba); booleans
    ``?``; numbers by dtype (a Python ``int`` is numba's ``intp``, a ``float``
    ``float64``); tuples element by element. Only exact types are described: subclasses
    (masked arrays, named tuples, integer enums), structured and object dtypes and any
    other value give None, so that such a call runs under numba.
    """
    kind = type(value)
    if kind is np.ndarray:
        dtype = value.dtype
        key = (id(dtype), value.ndim, value.flags.num & _FLAG_BITS)
        entry = _ARRAYS.get(key)
        if entry is None or entry[0] is not dtype:  # (the entry keeps its dtype alive)
            if len(_ARRAYS) >= 4096:  # dtypes made afresh again and again: start over
                _ARRAYS.clear()
            entry = _ARRAYS[key] = (dtype, _array_code(dtype, key[1], key[2]))
        return entry[1]
    if kind is tuple:
        parts = []
        for v in value:
            part = describe(v)
            if part is None:
                return None
            parts.append(part)
        return "(" + ",".join(parts) + ")"
    if kind is bool or kind is np.bool_:
        return "?"
    if kind is int:
        return _INTP if _INTP_RANGE[0] <= value <= _INTP_RANGE[1] else None
    if kind is float:
        return _FLOAT
    if kind in _NUMPY_SCALARS:
        return str(value.dtype.str)
    return None


def describe_arguments(args: tuple[Any, ...]) -> str | None:
    """:func:`describe` of a call's arguments (a tuple)."""
    return describe(tuple(args))


class Ahead:
    """A kernel with exports built ahead of time, and numba's kernel for other calls.

    Parameters
    ----------
    name : str
        The kernel's qualified name (module and function).
    exports : list of (str, callable)
        The argument types (:func:`describe_arguments`) of every export, and the export.
    jitted : callable
        Returns numba's kernel (imported, and the kernel compiled, on first need).
    """

    def __init__(
        self,
        name: str,
        exports: list[tuple[str, Callable[..., Any]]],
        jitted: Callable[[], Callable[..., Any]],
    ) -> None:
        self.name = name
        self.exports = dict(exports)
        self._jitted = jitted
        self._fallback: Callable[..., Any] | None = None
        self.calls_ahead = 0
        self.calls_jit = 0

    def __call__(self, *args: Any) -> Any:
        export = self.exports.get(describe_arguments(args))  # type: ignore[arg-type]
        if export is not None:
            self.calls_ahead += 1
            return export(*args)
        if self._fallback is None:
            self._fallback = self._jitted()
        self.calls_jit += 1
        return self._fallback(*args)

    def resolve(self, args: tuple[Any, ...]) -> Callable[..., Any]:
        """The function a call with ``args`` goes to: the export for their types, or numba's.

        For a caller that repeats calls with arguments of the same types by construction
        (fresh arrays made the same way, the same other objects), to skip :func:`describe`
        on every call.
        """
        export = self.exports.get(describe_arguments(args))  # type: ignore[arg-type]
        if export is not None:
            return export
        if self._fallback is None:
            self._fallback = self._jitted()
        return self._fallback

    def __repr__(self) -> str:
        return f"Ahead({self.name!r}, {len(self.exports)} exports)"


def resolve(kernel: Callable[..., Any], args: tuple[Any, ...]) -> Callable[..., Any]:
    """:meth:`Ahead.resolve` of ``kernel`` if it is an :class:`Ahead`, else ``kernel``."""
    return kernel.resolve(args) if isinstance(kernel, Ahead) else kernel


@functools.cache
def _load() -> dict[str, list[tuple[str, Callable[..., Any]]]]:
    """Exports of the current built module by kernel name; empty without one."""
    if not enabled():
        return {}
    try:
        name, library, manifest = module_paths()
    except OSError:  # a kernel source unreadable: no module can be current
        return {}
    if not (library.is_file() and manifest.is_file()):
        return {}
    try:
        meta = json.loads(manifest.read_text())
        if meta.get("version") != MANIFEST_VERSION or meta.get("key") != fingerprint():
            return {}
        if hashlib.sha256(library.read_bytes()).hexdigest() != meta.get("library_sha256"):
            raise ValueError("the module is not the one its manifest describes")
        spec = importlib.util.spec_from_file_location(name, library)
        if spec is None or spec.loader is None:
            return {}
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        table: dict[str, list[tuple[str, Callable[..., Any]]]] = {}
        for kernel, exports in meta["exports"].items():
            table[kernel] = [(e["args"], getattr(module, e["symbol"])) for e in exports]
    except (OSError, ImportError, ValueError, KeyError, AttributeError, TypeError) as exc:
        warnings.warn(
            f"tailload: the kernels compiled ahead of time in {library} could not be loaded "
            f"({exc}); using numba's just-in-time kernels (rebuild with `tailload compile`)",
            RuntimeWarning,
            stacklevel=3,
        )
        return {}
    return table


def loaded() -> bool:
    """Whether a current built module is in use in this process."""
    return bool(_load())


def function(name: str, jitted: Callable[[], Callable[..., Any]]) -> Callable[..., Any]:
    """The kernel ``name`` from the built module if it has it, else ``jitted()``.

    Parameters
    ----------
    name : str
        Qualified name, e.g. ``"tailload.actuated.rod_stepping.advance"``.
    jitted : callable
        Returns numba's kernel (called now without a built module, else only for a call
        whose argument types no export has).
    """
    exports = _load().get(name)
    if not exports:
        return jitted()
    return Ahead(name, exports, jitted)
