"""Shared by the scripts here: what they record of the machine, and the source trees they time."""

from __future__ import annotations

import compileall
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def machine(load_start: tuple[float, float, float]) -> dict[str, object]:
    """Cores, Python, and the load average at the start (given) and now."""
    return {
        "cores": os.cpu_count(),
        "python": sys.version.split()[0],
        "load_average_start": list(load_start),
        "load_average_end": list(os.getloadavg()),
    }


def bytecode(src: Path) -> Path:
    """Compile the tree ``src`` to bytecode, as an installed package's first run leaves it.

    Fresh processes timed on a tree otherwise compile its modules from source every
    time when ``PYTHONDONTWRITEBYTECODE`` is set (or the tree is read-only), which is
    not what a user's second command pays.
    """
    compileall.compile_dir(str(src), quiet=1)
    return src


def baseline_tree(commit: str, into: Path) -> Path:
    """The ``src`` tree of ``commit``, extracted with ``git archive`` (the worktree
    untouched) and compiled to bytecode (:func:`bytecode`)."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit, "src"], capture_output=True, check=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive, check=True)
    return bytecode(into / "src")
