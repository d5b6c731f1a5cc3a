"""House rules that keep the numerical core light (STYLE.md)."""

import ast
import doctest
import importlib
import pathlib

import pytest

SRC = pathlib.Path(__file__).resolve().parents[1] / "src" / "tailload"
NUMERICAL = [
    "_special",
    "_validate",
    "tail",
    "trajectory",
    "kinematics",
    "loading",
    "material",
    "actuation",
]
ALLOWED = {
    "numpy",
    "scipy",
    "tailload",
    "__future__",
    "dataclasses",
    "typing",
    "math",
    "collections",
    "functools",
}


@pytest.mark.parametrize("module", NUMERICAL)
def test_numerical_modules_import_only_numpy_and_scipy(module):
    tree = ast.parse((SRC / f"{module}.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            names = [node.module or ""]
        else:
            continue
        for name in names:
            assert name.split(".")[0] in ALLOWED, f"{module} imports {name}"


@pytest.mark.parametrize(
    "module", ["tailload.trajectory", "tailload.tail", "tailload.kinematics", "tailload.loading"]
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
