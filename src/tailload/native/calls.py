"""Call sites of kernels whose argument types the caller fixes: the export looked up once.

A call of a kernel built ahead of time (:class:`tailload.native.ahead.Ahead`) first
describes its arguments (:func:`tailload.native.ahead.describe`), at about 1.5 us per
array on a 2 GHz core: as much as the whole compiled loop of a one-sample
:func:`~tailload.model.loading.base_loading`. Most callers make the arguments
themselves (fresh ``numpy.empty`` arrays, outputs of compiled calls, module constants)
and so know their types; a :class:`CallSite` looks the function up once per key the
caller gives and calls it directly afterwards.

This module imports nothing heavy, so that the modules of the numerical core can make
their call sites when they are imported.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["CallSite"]


class CallSite:
    """One place that calls kernels with arguments of the same types every time, but for
    what the caller's key tells apart.

    The first call with a key (and kernel) looks the function up as
    :func:`tailload.native.ahead.resolve` does, from the arguments themselves: the export
    built for their types, or numba's kernel. Later calls with that key go to it directly.

    The key must determine :func:`~tailload.native.ahead.describe` of the arguments:
    typically ``ndarray.flags.num`` of every array the caller was given, once it has fixed
    its dtype and dimensions (``numpy.ascontiguousarray(t, dtype=float)`` and a check of
    ``ndim``). A key that let arguments of other types through would hand an export
    memory it reads as the types it was built for. The tests call every call site with
    arguments made every way its callers make them and check that the function used is
    the one the arguments themselves resolve to.
    """

    __slots__ = ("_by_key",)

    #: Most keys remembered (beyond, they are forgotten and looked up again).
    MAX_KEYS = 64

    def __init__(self) -> None:
        self._by_key: dict[Any, tuple[Callable[..., Any], Callable[..., Any]]] = {}

    def __call__(self, kernel: Callable[..., Any], key: Any, *args: Any) -> Any:
        """``kernel(*args)``, through the function looked up for ``key``."""
        hit = self._by_key.get(key)
        if hit is None or hit[0] is not kernel:
            hit = self.lookup(kernel, key, args)
        return hit[1](*args)

    def lookup(
        self, kernel: Callable[..., Any], key: Any, args: tuple[Any, ...]
    ) -> tuple[Callable[..., Any], Callable[..., Any]]:
        """Look the function of ``kernel`` for ``args`` up and remember it under ``key``."""
        from tailload.native.ahead import resolve

        if len(self._by_key) >= self.MAX_KEYS:
            self._by_key.clear()
        hit = self._by_key[key] = (kernel, resolve(kernel, args))
        return hit
