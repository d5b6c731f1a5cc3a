"""Every documented command and snippet works as written.

README.md and docs/*.md are walked through in document order, each in its own empty
directory holding a copy of the repository's ``examples/`` (and ``tests/`` for the
snippets that import the peer methods): every ```python block runs as a script, and
every ``$ tailload ...`` (or ``$ head ...``) line of a ```console block runs as a
command, its exit status compared with the one the output shows (0 unless it shows
``tailload: error``), and every output line the page shows must be printed (timings
and worker counts aside). Steps that take long (the Latin-hypercube sweep, the forward
simulations, the paper's reproduction) and the steps that need their results run
under the ``slow`` marker only; the fast walk-through skips them.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

#: Steps that take long, or need the results of one that does: (page, text in the step).
SLOW = {
    "README.md": ("design-lhs", "lhs.nc", "tailload simulate", "tailload compile"),
    "docs/actuation.md": ("tailload simulate", "rod.simulate", "m1.nc"),
    "docs/reproduce.md": ("tailload reproduce", "tailload-results", "run_closed_loops", "m4.gif"),
    "docs/sweeps.md": ("lhs.nc", "bp.nc", "run_design"),
}

#: Steps shown as illustrations of output that no run of the examples reproduces.
ILLUSTRATIONS = {
    ("docs/sweeps.md", "--resume"): "the closing line of a sweep resumed after an interruption",
}

#: Input files a page's commands name but does not ship: (source, text, replacement).
FIXTURES = {
    # "time_step = 3.0 on a 5 s trajectory"
    "bad.toml": ("examples/actuated_m1.toml", "time_step = 0.005", "time_step = 3.0"),
    # "a core of youngs_modulus = 1e6 (it cannot hold the tail's weight)"
    "soft.toml": ("examples/actuated_m1.toml", "youngs_modulus = 200e9", "youngs_modulus = 1e6"),
    # "the paper's tail given a spring steel's yield stress"
    "steel.toml": (
        "examples/actuated_m1.toml",
        "core_radius = 0.002      # m",
        "core_radius = 0.002      # m\nyield_stress = 1.6e9",
    ),
    # "tailload robot bad-friction.toml": a stance with friction = 0
    "bad-friction.toml": ("examples/robot_stance.toml", "friction = 0.6", "friction = 0.0"),
    # "tailload reproduce --out notes.txt": a file where a directory is wanted
    "notes.txt": None,
}


@dataclass(frozen=True)
class Step:
    page: str
    line: int
    kind: str  # "python" or "console"
    text: str
    expected: tuple[str, ...] = ()

    def __str__(self) -> str:
        return f"{self.page}:{self.line}"


def steps(path: Path) -> list[Step]:
    """The python blocks and console commands of a page, in document order."""
    page = str(path.relative_to(ROOT))
    out: list[Step] = []
    lines = path.read_text(encoding="utf-8").splitlines()
    i = 0
    while i < len(lines):
        fence = re.match(r"^```(\w*)\s*$", lines[i])
        if not fence:
            i += 1
            continue
        lang, start = fence.group(1), i + 1
        end = start
        while not lines[end].startswith("```"):
            end += 1
        body = lines[start:end]
        if lang == "python":
            out.append(Step(page, start + 1, "python", "\n".join(body) + "\n"))
        elif lang == "console":
            for j, text in enumerate(body):
                if text.startswith("$ "):
                    shown = []
                    for following in body[j + 1 :]:
                        if following.startswith("$ "):
                            break
                        shown.append(following)
                    out.append(Step(page, start + j + 1, "console", text[2:], tuple(shown)))
        i = end + 1
    return out


def is_slow(step: Step) -> bool:
    return any(key in step.text for key in SLOW.get(step.page, ()))


def illustration(step: Step) -> str | None:
    for (page, key), reason in ILLUSTRATIONS.items():
        if step.page == page and key in step.text:
            return reason
    return None


def normalise(line: str) -> str:
    """An output line with its timings and worker counts replaced."""
    line = re.sub(r"in \d+(\.\d+)? s \(\d+(\.\d+)? cases/s\)", "in T s (R cases/s)", line)
    line = re.sub(r"\(\d+(\.\d+)? s\);", "(T s);", line)
    return re.sub(r"on \d+ local worker", "on N local worker", line.rstrip())


def documented(line: str, printed: set[str]) -> bool:
    """Whether a documented line was printed; ``...`` in it stands for any text."""
    if "..." not in line:
        return line in printed
    pattern = re.compile(".*".join(re.escape(part) for part in line.split("...")))
    return any(pattern.fullmatch(p) for p in printed)


def workdir(tmp: Path) -> Path:
    shutil.copytree(ROOT / "examples", tmp / "examples")
    (tmp / "tests").symlink_to(ROOT / "tests", target_is_directory=True)
    for name, recipe in FIXTURES.items():
        if recipe is None:
            (tmp / name).write_text("")
            continue
        source, old, new = recipe
        text = (ROOT / source).read_text()
        assert old in text, f"{source} no longer has {old!r}"
        (tmp / name).write_text(text.replace(old, new))
    return tmp


#: The documented commands keep compiled kernels here, not in the user's cache.
DOCS_CACHE = Path(tempfile.gettempdir()) / f"tailload-docs-cache-{os.getpid()}"


def environment() -> dict[str, str]:
    env = dict(os.environ, MPLBACKEND="Agg", TAILLOAD_CACHE_DIR=str(DOCS_CACHE))
    src = str(ROOT / "src")
    env["PYTHONPATH"] = os.pathsep.join(p for p in (src, env.get("PYTHONPATH")) if p)
    return env


_SHAPE = r"\(\d+(?:, \d+)*\)"
_SHAPE_LINE = re.compile(
    rf"^(?P<expr>[\w.]+\.shape(?:, [\w.]+\.shape)*)\s+# (?P<shapes>{_SHAPE}(?:, {_SHAPE})*)"
)


def checked(code: str) -> str:
    """The snippet with every ``x.shape  # (n, m)`` line turned into an assertion."""
    lines = []
    for line in code.splitlines():
        shown = _SHAPE_LINE.match(line)
        if shown:
            expr, shapes = shown["expr"], shown["shapes"]
            line = f"assert ({expr}) == ({shapes}), ({expr}, {line!r})"
        lines.append(line)
    return "\n".join(lines) + "\n"


def run_step(step: Step, cwd: Path) -> None:
    if step.kind == "python":
        proc = subprocess.run(
            [sys.executable, "-c", checked(step.text)],
            cwd=cwd,
            env=environment(),
            capture_output=True,
            text=True,
            timeout=900,
        )
        assert proc.returncode == 0, f"{step}: the snippet fails:\n{proc.stderr[-3000:]}"
        return
    argv = shlex.split(step.text, comments=True)
    assert argv[0] in ("tailload", "head"), f"{step}: unexpected command {argv[0]}"
    if argv[0] == "tailload":
        argv = [sys.executable, "-m", "tailload.cli", *argv[1:]]
    proc = subprocess.run(
        argv, cwd=cwd, env=environment(), capture_output=True, text=True, timeout=900
    )
    printed = {normalise(line) for line in (proc.stdout + proc.stderr).splitlines()}
    fails = any(line.startswith("tailload: error") for line in step.expected)
    assert (proc.returncode != 0) == fails, (
        f"{step}: `{step.text}` exit status {proc.returncode}:\n{proc.stderr[-3000:]}"
    )
    if fails:
        assert proc.returncode == 2 or "did not converge" in proc.stderr, proc.stderr
        assert "Traceback" not in proc.stderr
    for line in step.expected:
        assert documented(normalise(line), printed), (
            f"{step}: `{step.text}` does not print the documented line\n  {line}\n"
            f"it prints:\n{proc.stdout}{proc.stderr}"
        )


def walk(page: Path, tmp: Path, *, slow: bool) -> list[str]:
    cwd = workdir(tmp)
    done = []
    for step in steps(page):
        if illustration(step) or (is_slow(step) and not slow):
            continue
        run_step(step, cwd)
        done.append(str(step))
    return done


PAGES = [pytest.param(p, id=str(p.relative_to(ROOT))) for p in DOCS]


@pytest.mark.parametrize("page", PAGES)
def test_documented_steps_run(page, tmp_path):
    """The fast steps of every page, in order."""
    walk(page, tmp_path, slow=False)


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES)
def test_documented_steps_run_all(page, tmp_path):
    """Every step of every page, the long ones included."""
    assert walk(page, tmp_path, slow=True) or not steps(page)


def test_every_page_has_been_parsed():
    """The walk-through sees the snippets and commands it is meant to check."""
    found = {str(p.relative_to(ROOT)): steps(p) for p in DOCS}
    readme = found["README.md"]
    commands = [s.text for s in readme if s.kind == "console"]
    assert any(c.startswith("tailload run examples/m4.toml") for c in commands)
    assert any(c.startswith("tailload plot length.nc") for c in commands)
    assert any(s.kind == "python" for s in readme)
    head = next(s for s in readme if s.text.startswith("head -2"))
    assert len(head.expected) == 2 and head.expected[0].startswith("t,fx,fy,fz")
    # every slow or illustration key still names a step (a renamed step must not hide)
    for page, keys in SLOW.items():
        for key in keys:
            assert any(key in s.text for s in found[page]), (page, key)
    for page, key in ILLUSTRATIONS:
        assert any(key in s.text for s in found[page]), (page, key)


def test_readme_case_is_the_example_file():
    """The case file printed in the README is examples/m4.toml (comments aside)."""
    text = (ROOT / "README.md").read_text()
    block = re.search(r"```toml\n(.*?)```", text, re.S)
    assert block is not None
    assert tomllib.loads(block.group(1)) == tomllib.loads((ROOT / "examples/m4.toml").read_text())


def test_normalise_keeps_what_is_not_a_timing():
    assert normalise("tail-length: 5 cases in 1.9 s (2.6 cases/s) -> length.nc") == normalise(
        "tail-length: 5 cases in 3.4 s (1.5 cases/s) -> length.nc"
    )
    assert normalise("x (5 s) must be a whole number") == "x (5 s) must be a whole number"
    assert normalise("tip 10.27 mm RMS") != normalise("tip 10.28 mm RMS")


def test_case_format_lists_every_example():
    """docs/case-format.md links every file in examples/, each on its own line."""
    text = (ROOT / "docs" / "case-format.md").read_text()
    files = sorted(p.relative_to(ROOT) for p in (ROOT / "examples").rglob("*") if p.is_file())
    assert files
    for path in files:
        lines = [line for line in text.splitlines() if f"(../{path})" in line]
        assert len(lines) == 1, path


def test_documented_shapes_are_asserted():
    code = checked(
        "a.b.shape   # (501, 3)  N m\nx.shape, y.shape  # (4, 3), (4, 3)\nz = 1  # (2)\n"
    )
    lines = code.splitlines()
    assert lines[0].startswith("assert (a.b.shape) == ((501, 3))")
    assert lines[1].startswith("assert (x.shape, y.shape) == ((4, 3), (4, 3))")
    assert lines[2] == "z = 1  # (2)"
    readme = [s for s in steps(ROOT / "README.md") if s.kind == "python"]
    assert checked(readme[0].text).count("assert (") >= 2


def test_named_modules_and_objects_exist():
    """Every `tailload.x.y` the pages name imports (a module) or is an attribute of one."""
    import importlib

    names = set()
    for page in DOCS:
        for code in re.findall(r"`([^`\n]+)`", page.read_text()):
            names.update(re.findall(r"(?<![\w/.])tailload(?:\.\w+)+", code))
    assert "tailload.sweeps.metrics.case_metrics" in names
    for name in sorted(names):
        parts = name.split(".")
        for cut in range(len(parts), 0, -1):
            try:
                obj = importlib.import_module(".".join(parts[:cut]))
            except ModuleNotFoundError:
                continue
            for attr in parts[cut:]:
                assert hasattr(obj, attr), f"{name}: no {attr!r} in {obj!r}"
                obj = getattr(obj, attr)
            break


def test_nothing_points_outside_the_repository():
    """No file names a specification, a directory or a tracker outside the repository."""
    outside = re.compile(
        "|".join(
            (
                re.escape("MODEL" + ".md"),
                re.escape("../" + "shared"),
                r"\b" + "issue" + r"s? #?\d",
                "the " + "tracker",
            )
        ),
        re.IGNORECASE,
    )
    where = [ROOT / "README.md"]
    for folder in ("src", "docs", "tests", "benchmarks", "examples"):
        where += [p for p in (ROOT / folder).rglob("*") if p.suffix in (".py", ".md", ".toml")]
    assert len(where) > 50
    found = [
        f"{path.relative_to(ROOT)}:{n}: {line.strip()}"
        for path in where
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if outside.search(line)
    ]
    assert not found, "\n".join(found)
