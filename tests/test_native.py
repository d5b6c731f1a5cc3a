"""Kernels compiled ahead of time: argument types, staleness, fallback, and a real build.

The export of a kernel is called only when a call's argument types are exactly those it
was built for; :func:`tailload.native.ahead.describe` (no numba) must therefore name a
value's type exactly as numba types it, which is checked here against ``numba.typeof``
through :func:`tailload.native.build.describe_type`. The build test compiles the module
(about a minute) into a temporary cache and compares commands' outputs with and without
it, byte for byte.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tailload.native import ahead
from tailload.native.build import BuildError, check_tools, describe_type

ROOT = Path(__file__).resolve().parents[1]
numba = pytest.importorskip("numba")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """An empty cache directory, and the module table reloaded from it."""
    monkeypatch.setenv("TAILLOAD_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("TAILLOAD_NO_AOT", raising=False)
    monkeypatch.delenv("TAILLOAD_NO_NUMBA", raising=False)
    ahead._load.cache_clear()
    yield tmp_path / "cache"
    ahead._load.cache_clear()


def _values():
    base = np.arange(24.0).reshape(4, 6)
    readonly = np.ones(3)
    readonly.flags.writeable = False
    raw = np.zeros(8 * 5 + 1, dtype=np.uint8)
    unaligned = np.frombuffer(raw.data, dtype=np.float64, count=5, offset=1)
    return {
        "C 2-d": base,
        "F 2-d": np.asfortranarray(base),
        "strided": base[:, ::2],
        "column": base[:, 1],
        "row": base[1],
        "0-d": np.array(2.0),
        "empty 4-d": np.zeros((3, 0, 1, 2)),
        "one element": np.ones((1, 1)),
        "bool": np.array([True, False]),
        "int32": np.arange(3, dtype=np.int32),
        "int64 3-d": np.zeros((2, 2, 2), dtype=np.int64),
        "read-only": readonly,
        "unaligned": unaligned,
        "True": True,
        "np.bool_": np.bool_(False),
        "int": 7,
        "negative int": -3,
        "float": 2.5,
        "np.float64": np.float64(1.0),
        "np.int32": np.int32(4),
        "np.float32": np.float32(1.5),
        "tuple": (1, 2.0, base),
        "nested": ((base, np.ones(2, dtype=bool)), 3, (np.float64(2.0),)),
    }


@pytest.mark.parametrize("label", sorted(_values()))
def test_describe_names_types_as_numba_does(label):
    value = _values()[label]
    assert ahead.describe(value) is not None
    expected = describe_type(numba.typeof(value))
    if label == "unaligned":  # numba types it as aligned; we keep it apart (numba runs it)
        expected += "u"
    assert ahead.describe(value) == expected, label


def test_describe_tells_apart_what_numba_tells_apart():
    values = [v for v in _values().values()]
    described = [ahead.describe(v) for v in values]
    typed = [str(numba.typeof(v)) for v in values]
    for i in range(len(values)):
        for j in range(len(values)):
            if typed[i] != typed[j]:
                assert described[i] != described[j], (typed[i], typed[j])


def test_unsupported_values_have_no_description():
    import collections
    import enum

    class Level(enum.IntEnum):
        LOW = 1

    pair = collections.namedtuple("pair", "a b")
    assert ahead.describe(np.ma.masked_array(np.ones(3), mask=[0, 1, 0])) is None
    assert ahead.describe(np.zeros(2, dtype=[("a", "f8"), ("b", "i8")])) is None
    assert ahead.describe(np.array([1, "x"], dtype=object)) is None
    assert ahead.describe(Level.LOW) is None
    assert ahead.describe(pair(1.0, 2.0)) is None
    assert ahead.describe(np.float16(1.0)) is None
    assert describe_type(numba.typeof(pair(1.0, 2.0))) is None
    assert describe_type(numba.typeof(np.zeros(2, dtype=[("a", "f8")]))) is None
    assert ahead.describe(None) is None
    assert ahead.describe("text") is None
    assert ahead.describe((1, None)) is None
    assert ahead.describe(2**70) is None
    assert describe_type(numba.typeof(None)) is None


def test_a_call_uses_an_export_only_for_its_exact_types():
    x = np.zeros((2, 3))
    calls = []
    export = ahead.Ahead(
        "k",
        [(ahead.describe_arguments((x, 1.0)), lambda *a: calls.append("ahead") or "A")],
        lambda: lambda *a: calls.append("jit") or "J",
    )
    assert export(np.ones((4, 5)), 2.0) == "A"  # shape and values do not matter
    assert export(np.ones((4, 5)).T, 2.0) == "J"  # F layout
    assert export(np.ones((4, 5))[:, ::2], 2.0) == "J"  # strided
    assert export(np.ones((4, 5), dtype=np.int64), 2.0) == "J"  # same item size, other dtype
    assert export(np.ones(5), 2.0) == "J"  # dimensions
    assert export(np.ones((4, 5)), 2) == "J"  # an int for a float
    assert export(np.ones((4, 5)), 2.0, 3) == "J"  # arity
    assert calls == ["ahead"] + ["jit"] * 6
    assert (export.calls_ahead, export.calls_jit) == (1, 6)
    assert export.resolve((np.ones((4, 5)), 2.0))() == "A"
    assert export.resolve((np.ones((4, 5)).T, 2.0))() == "J"
    plain = object()
    assert ahead.resolve(plain, (1,)) is plain  # type: ignore[arg-type]


def test_without_a_module_the_kernels_are_numbas(cache):
    assert not ahead.loaded()
    sentinel = object()
    assert ahead.function("tailload.model.loading_kernel._run", lambda: sentinel) is sentinel


def _fake_module(cache: Path, key: str) -> None:
    name, library, manifest = ahead.module_paths(key)
    cache.mkdir(parents=True, exist_ok=True)
    library.write_bytes(b"not a shared object")
    exports = {"tailload.model.loading_kernel._run": [{"symbol": "k0", "args": "()"}]}
    meta = {"version": ahead.MANIFEST_VERSION, "key": key, "exports": exports}
    manifest.write_text(json.dumps(meta))


def test_a_module_of_other_sources_or_cpu_is_not_used(cache):
    _fake_module(cache, "0" * 64)  # another key: stale
    assert ahead.module_paths()[1] != ahead.module_paths("0" * 64)[1]
    assert not ahead.loaded()


def test_a_broken_module_warns_and_falls_back(cache):
    _fake_module(cache, ahead.fingerprint())
    with pytest.warns(RuntimeWarning, match="could not be loaded"):
        assert not ahead.loaded()
    sentinel = object()
    assert ahead.function("tailload.model.loading_kernel._run", lambda: sentinel) is sentinel


def test_status_says_a_broken_module_is_not_current(cache, capsys):
    from tailload.cli import main_cli

    assert main_cli(["compile", "--status"]) == 1
    assert "none built" in capsys.readouterr().out
    _fake_module(cache, ahead.fingerprint())
    ahead._load.cache_clear()
    with pytest.warns(RuntimeWarning):
        assert main_cli(["compile", "--status"]) == 1
    assert "not current or not loadable" in capsys.readouterr().out
    _, _, manifest = ahead.module_paths()
    manifest.write_text("{ not json")
    ahead._load.cache_clear()
    with pytest.warns(RuntimeWarning):
        assert main_cli(["compile", "--status"]) == 1


def test_switches_turn_the_module_off(monkeypatch):
    for var in ("TAILLOAD_NO_AOT", "TAILLOAD_NO_NUMBA"):
        monkeypatch.setenv(var, "1")
        assert not ahead.enabled()
        monkeypatch.delenv(var)
    assert ahead.enabled()


def test_the_key_covers_every_kernel_source():
    for rel in ahead.KERNEL_SOURCES:
        assert (ROOT / "src" / "tailload" / rel).is_file(), rel
    # every module that compiles with numba is listed
    compiling = {
        str(p.relative_to(ROOT / "src" / "tailload"))
        for p in (ROOT / "src" / "tailload").rglob("*.py")
        if "njit(" in p.read_text() and p.parent.name != "native"
    }
    assert compiling <= set(ahead.KERNEL_SOURCES), compiling - set(ahead.KERNEL_SOURCES)
    from tailload.actuated import rod_kernels, rod_stepping  # noqa: F401  (registers them)

    marked = {
        str(Path(f.__code__.co_filename).resolve().relative_to(ROOT / "src" / "tailload"))
        for f, _inline in rod_kernels._KERNELS
    }
    assert marked <= set(ahead.KERNEL_SOURCES), marked - set(ahead.KERNEL_SOURCES)


def test_build_needs_a_compiler(monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(shutil, "which", lambda _name: None)
    with pytest.raises(BuildError, match="C compiler"):
        check_tools()


def _tailload(*args, env, check=True):
    return subprocess.run(
        [sys.executable, "-m", "tailload.cli", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
        check=check,
    )


def test_compile_refuses_an_unwritable_cache(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    env = dict(os.environ, TAILLOAD_CACHE_DIR=str(blocker / "cache"))
    env.pop("TAILLOAD_NO_NUMBA", None)
    run = _tailload("compile", env=env, check=False)
    assert run.returncode == 1
    assert "cannot write the cache directory" in run.stderr
    assert "Traceback" not in run.stderr
    status = _tailload("compile", "--status", env=env, check=False)
    assert status.returncode == 1 and "no current compiled kernels" in status.stdout


#: A command in-process, then whether numba was imported.
_IN_PROCESS = r"""
import sys
from tailload.cli import main_cli
status = main_cli(sys.argv[1:])
print("NUMBA", "numba" in sys.modules)
"""


@pytest.mark.skipif(
    not any(shutil.which(c) for c in ("cc", "gcc", "clang")), reason="needs a C compiler"
)
def test_built_kernels_give_the_same_files_without_numba(tmp_path):
    env = dict(os.environ, TAILLOAD_CACHE_DIR=str(tmp_path / "cache"))
    for var in ("TAILLOAD_NO_AOT", "TAILLOAD_NO_NUMBA"):
        env.pop(var, None)
    built = _tailload("compile", env=env)
    assert "bit for bit" in built.stdout and "0 left to numba" in built.stdout, built.stdout
    status = _tailload("compile", "--status", env=env)
    assert "current" in status.stdout
    commands = [
        ("simulate", ROOT / "examples" / "actuated_m1.toml", "--time-step", "0.01", "--out"),
        ("run", ROOT / "examples" / "m4.toml", "--out"),
        ("robot", ROOT / "examples" / "robot_flight.toml", "--out"),
    ]
    for command in commands:
        outputs = []
        for switch in ("", "1"):
            out = tmp_path / f"{command[0]}{switch}.csv"
            run = subprocess.run(
                [sys.executable, "-c", _IN_PROCESS, *map(str, command), str(out)],
                capture_output=True,
                text=True,
                env=dict(env, TAILLOAD_NO_AOT=switch),
                check=True,
            )
            imported = run.stdout.strip().splitlines()[-1]
            assert imported == ("NUMBA False" if not switch else "NUMBA True"), (
                command,
                run.stdout,
            )
            outputs.append(out.read_bytes())
        assert outputs[0] == outputs[1], command
    # a module that is not the one its manifest describes is not used
    library, _manifest = _paths(env)
    library.write_bytes(library.read_bytes() + b"\0")
    status = _tailload("compile", "--status", env=env, check=False)
    assert status.returncode == 1 and "not current or not loadable" in status.stdout
    out = tmp_path / "fallback.csv"
    run = subprocess.run(
        [sys.executable, "-c", _IN_PROCESS, "run", ROOT / "examples" / "m4.toml", "--out", out],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    assert run.stdout.strip().splitlines()[-1] == "NUMBA True"
    assert "could not be loaded" in run.stderr
    assert out.read_bytes() == (tmp_path / "run1.csv").read_bytes()


def _paths(env):
    """The extension file and manifest of the module built under ``env``'s cache."""
    found = subprocess.run(
        [
            sys.executable,
            "-c",
            "from tailload.native import ahead; p = ahead.module_paths(); print(p[1]); print(p[2])",
        ],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    ).stdout.split()
    return Path(found[0]), Path(found[1])


def test_versions_are_those_importlib_metadata_gives(monkeypatch):
    from importlib import metadata

    for dist in ("numba", "llvmlite", "numpy"):
        assert ahead._version(dist) == metadata.version(dist)
    assert ahead._version("tailload_no_such_package") == "absent"
    # no single NAME-VERSION.dist-info beside the package: importlib.metadata answers
    monkeypatch.setattr(Path, "glob", lambda self, pattern: iter(()))
    assert ahead._version("numba") == metadata.version("numba")


_START = """
import sys
before = {name: name in sys.modules for name in ("importlib.metadata", "numpy.ma")}
from tailload import Tail
from tailload.actuated.rod_grid import node_positions
from tailload.native import ahead
ahead.fingerprint()
node_positions(Tail.uniform(length=0.5, mass=1.0, segments=2), 11)
print(all(before[name] or name not in sys.modules for name in before))
"""


def test_the_key_and_the_grid_import_nothing_heavy():
    """The module key and the forward model's grid do not import importlib.metadata (with
    its e-mail parser) or numpy.ma: tens of milliseconds of every command's start."""
    out = subprocess.run(
        [sys.executable, "-c", _START], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip() == "True"
