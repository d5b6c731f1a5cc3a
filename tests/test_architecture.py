"""House rules of the layout: layers in the order the data flows, no import cycles.

Every module of ``src/tailload`` belongs to one layer (its subpackage). A module may
import from its own layer and the layers below it, never above: the numerical core
(``model``, ``actuated``) reads no files, draws nothing and parses no arguments.
Imports inside functions count as much as those at the top of a file.
"""

from __future__ import annotations

import ast
import doctest
import importlib
import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "tailload"

#: Layers from the bottom up; a module may import its own layer and those before it.
LAYERS = (
    "native",
    "model",
    "actuated",
    "robot",
    "cases",
    "results",
    "plotting",
    "sweeps",
    "optimize",
    "paper",
    "cli",
)
#: What the numerical layers may import besides tailload itself.
#: (``os`` in the rod model and the loading loop reads one environment switch:
#: TAILLOAD_NO_NUMBA.)
NUMERICAL_LAYERS = {
    "model": {"numpy", "scipy", "numba", "llvmlite", "os"},
    "actuated": {"numpy", "scipy", "numba", "os"},
}
PURE_STDLIB = {"__future__", "dataclasses", "typing", "types", "math", "collections", "functools"}
#: Top-level modules of the package outside the layers.
ROOT_MODULES = {"tailload", "tailload._moved"}


def _module_name(path: pathlib.Path) -> str:
    parts = path.relative_to(SRC.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, pathlib.Path]:
    return {_module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def _imports(path: pathlib.Path, name: str) -> set[str]:
    """Every module ``path`` imports (absolute names; relative imports resolved)."""
    found: set[str] = set()
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            found.add(base)
            # "from tailload.paper import figures" imports the module tailload.paper.figures
            found.update(f"{base}.{alias.name}" for alias in node.names)
    return found


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS else None


def _internal_edges() -> dict[str, set[str]]:
    modules = _modules()
    return {
        name: {m for m in _imports(path, name) if m in modules and m != name}
        for name, path in modules.items()
    }


def test_every_module_has_a_layer():
    for name in _modules():
        assert name in ROOT_MODULES or _layer(name) is not None, f"{name} belongs to no layer"


def test_layers_import_only_downwards():
    rank = {layer: i for i, layer in enumerate(LAYERS)}
    for name, targets in _internal_edges().items():
        layer = _layer(name)
        if layer is None:
            continue
        for target in targets:
            other = _layer(target)
            if other is None:  # tailload itself: the public API of the numerical core
                assert target in ROOT_MODULES, target
                continue
            assert rank[other] <= rank[layer], f"{name} ({layer}) imports {target} ({other})"


def test_root_package_imports_only_the_core():
    for target in _internal_edges()["tailload"]:
        assert target == "tailload._moved" or _layer(target) == "model", target


@pytest.mark.parametrize("layer", sorted(NUMERICAL_LAYERS))
def test_numerical_layers_import_only_numerical_libraries(layer):
    allowed = NUMERICAL_LAYERS[layer] | PURE_STDLIB | {"tailload"}
    for name, path in _modules().items():
        if _layer(name) != layer:
            continue
        for target in _imports(path, name):
            top = target.split(".")[0]
            assert top in allowed, f"{name} imports {target}"
            if top == "tailload":
                # beneath them only the native layer: their kernels, compiled ahead of time
                assert target == "tailload" or _layer(target) in {*NUMERICAL_LAYERS, "native"}, (
                    f"{name} imports {target}"
                )


def test_no_import_cycles():
    edges = _internal_edges()
    # the package __init__ files re-export their modules: an edge package -> its own
    # submodule is how a package is built, not a cycle
    for name in list(edges):
        edges[name] = {t for t in edges[name] if not t.startswith(name + ".")}
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges[node]):
            if state.get(nxt) == 1:
                cycle = stack[stack.index(nxt) :] + [nxt]
                raise AssertionError("import cycle: " + " -> ".join(cycle))
            if nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for node in sorted(edges):
        if node not in state:
            visit(node)


def test_the_checks_would_see_a_violation(tmp_path):
    """The import scanner finds a lazy upward import and a relative one."""
    fake = tmp_path / "tailload" / "model" / "bad.py"
    fake.parent.mkdir(parents=True)
    fake.write_text(
        "def f():\n    from tailload.cli import main_cli\n\nfrom . import tail\nimport os\n"
    )
    found = _imports(fake, "tailload.model.bad")
    assert {"tailload.cli", "tailload.model.tail", "os"} <= found


def test_readme_layout_lists_every_module():
    """README's layout section names every module of ``src/tailload``."""
    text = (ROOT / "README.md").read_text()
    section = text.split("## Layout", 1)[1].split("\n## ", 1)[0]
    listed = set(re.findall(r"`(src/tailload/[\w/]+\.py)`", section))
    actual = {str(p.relative_to(ROOT)) for p in SRC.rglob("*.py")}
    assert listed == actual, (sorted(actual - listed), sorted(listed - actual))


OLD_PATHS = [
    ("tailload.case", "load_case"),
    ("tailload.case", "CaseError"),
    ("tailload.actuated_case", "load_actuated_case"),
    ("tailload.actuated_case", "SimulationSettings"),
    ("tailload.material", "Material"),
    ("tailload.actuation", "required_actuation"),
    ("tailload.rod", "RodModel"),
    ("tailload.simulate", "close_loop"),
    ("tailload.simulate", "paper_actuated_case"),
    ("tailload.simulate", "plot_closed_loop"),
    ("tailload.sweep", "load_sweep"),
    ("tailload.sweep", "evaluate_expression"),
    ("tailload.sweep", "SweepError"),
    ("tailload.sweep_exec", "run_design"),
    ("tailload.metrics", "case_metrics"),
    ("tailload.sweep_plot", "pareto_front"),
    ("tailload.studies", "load_study"),
    ("tailload.report", "check_claims"),
    ("tailload.report", "render_markdown"),
    ("tailload.reproduce", "reproduce"),
    ("tailload.animate", "animation_data"),
    ("tailload.io", "netcdf_engine"),
    ("tailload.loading", "MAX_BEND_ANGLE"),
    ("tailload.trajectory", "quintic_blend"),
    ("tailload.kinematics", "compute_kinematics"),
    ("tailload.tail", "Tail"),
    ("tailload.results", "solve"),
    ("tailload.cli", "main_cli"),
]


@pytest.mark.parametrize(("module", "name"), OLD_PATHS)
def test_earlier_module_paths_still_import(module, name):
    """Scripts written against the flat layout of earlier releases keep working."""
    code = f"from {module} import {name}; import {module} as m; assert getattr(m, {name!r})"
    subprocess.run([sys.executable, "-c", code], check=True)


def test_earlier_paths_give_the_same_objects():
    from tailload.actuated.rod import RodModel
    from tailload.cases.tail_case import load_case

    old_case = importlib.import_module("tailload.case")
    old_rod = importlib.import_module("tailload.rod")
    assert old_case.load_case is load_case and old_rod.RodModel is RodModel
    with pytest.raises(AttributeError, match="no attribute"):
        old_case.no_such_name  # noqa: B018


@pytest.mark.parametrize(
    "module",
    [
        "tailload.model.trajectory",
        "tailload.model.tail",
        "tailload.model.kinematics",
        "tailload.model.loading",
    ],
)
def test_docstring_examples(module):
    result = doctest.testmod(
        importlib.import_module(module), optionflags=doctest.NORMALIZE_WHITESPACE
    )
    assert result.attempted > 0 and result.failed == 0


def test_public_functions_have_docstrings():
    import tailload

    for name in tailload.__all__:
        obj = getattr(tailload, name)
        if callable(obj):
            assert obj.__doc__, name
