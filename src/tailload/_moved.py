"""Module paths of earlier releases, kept working.

Before the code was grouped into subpackages, every module sat directly in
``tailload`` (``tailload.case``, ``tailload.rod``, ``tailload.sweep`` ...). Scripts
that import those paths keep working: each old path is a light module that looks
its names up in the modules that hold them now (:data:`MOVED`). New code should
import from the new places (README, "Layout").
"""

from __future__ import annotations

import importlib
import importlib.machinery
import sys
import types
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, cast

if TYPE_CHECKING:
    import importlib.abc

#: Old module path -> the modules that now hold its public names, searched in order.
MOVED: dict[str, tuple[str, ...]] = {
    "tailload._special": ("tailload.model.special_functions",),
    "tailload._validate": ("tailload.model.checks",),
    "tailload.tail": ("tailload.model.tail",),
    "tailload.trajectory": ("tailload.model.trajectory",),
    "tailload.kinematics": ("tailload.model.kinematics",),
    "tailload.loading": ("tailload.model.loading",),
    "tailload.material": ("tailload.actuated.material",),
    "tailload.actuation": ("tailload.actuated.actuation",),
    "tailload.rod": ("tailload.actuated.rod",),
    "tailload._toml": ("tailload.cases.fields",),
    "tailload.case": ("tailload.cases.tail_case", "tailload.cases.fields"),
    "tailload.actuated_case": ("tailload.cases.actuated_case", "tailload.cases.actuated_tables"),
    "tailload.io": ("tailload.results.files",),
    "tailload.simulate": (
        "tailload.results.closed_loop",
        "tailload.paper.closed_loop",
        "tailload.plotting.closed_loop",
    ),
    "tailload.animate": ("tailload.plotting.animation",),
    "tailload.sweep": (
        "tailload.sweeps.design",
        "tailload.sweeps.expressions",
        "tailload.sweeps.errors",
    ),
    "tailload.metrics": ("tailload.sweeps.metrics",),
    "tailload.sweep_exec": ("tailload.sweeps.execution",),
    "tailload.sweep_plot": ("tailload.sweeps.plots",),
    "tailload.sweep_cli": ("tailload.cli.sweep",),
    "tailload.actuation_cli": ("tailload.cli.actuation",),
    "tailload.studies": ("tailload.paper.studies",),
    "tailload.report": ("tailload.paper.report", "tailload.paper.claims"),
    "tailload.reproduce": ("tailload.paper.reproduce",),
}


class _MovedModule(types.ModuleType):
    """An old module path: attribute look-ups go to the modules that hold the names now."""

    def __init__(self, name: str, targets: Sequence[str]) -> None:
        super().__init__(name, f"Moved: see {', '.join(targets)}.")
        self._targets = tuple(targets)

    def _modules(self) -> list[types.ModuleType]:
        found = []
        for target in self._targets:
            try:
                found.append(importlib.import_module(target))
            except ModuleNotFoundError:  # a target that a later release dropped
                continue
        return found

    def __getattr__(self, attr: str) -> Any:
        if attr.startswith("__"):
            raise AttributeError(attr)
        for module in self._modules():
            if hasattr(module, attr):
                return getattr(module, attr)
        raise AttributeError(f"module {self.__name__!r} has no attribute {attr!r}")

    def __dir__(self) -> list[str]:
        names: set[str] = set()
        for module in self._modules():
            names.update(getattr(module, "__all__", dir(module)))
        return sorted(names)


class _Finder:
    """The finder and loader of the old paths (the import protocol's methods; not derived
    from ``importlib.abc``, whose import costs every command about 15 ms)."""

    def find_spec(
        self, fullname: str, path: object = None, target: object = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname in MOVED:
            return importlib.machinery.ModuleSpec(fullname, cast("importlib.abc.Loader", self))
        return None

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        return _MovedModule(spec.name, MOVED[spec.name])

    def exec_module(self, module: types.ModuleType) -> None:
        return None


def install() -> None:
    """Make the old module paths importable (idempotent)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.append(_Finder())
