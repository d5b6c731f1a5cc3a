"""Shared by the scripts here: what they record of the machine, and the source trees they time."""

from __future__ import annotations

import compileall
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def machine(load_start: tuple[float, float, float]) -> dict[str, object]:
    """Cores, CPU, Python, the load average at the start (given) and now, and the speed gauge."""
    return {
        "cores": os.cpu_count(),
        "cpu": cpu_model(),
        "python": sys.version.split()[0],
        "load_average_start": list(load_start),
        "load_average_end": list(os.getloadavg()),
        "gauge_seconds_end": gauge(),
    }


def cpu_model() -> str:
    """The CPU's model name, family and model as Linux reports them (``unknown`` elsewhere)."""
    fields: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                key, _, value = line.partition(":")
                fields.setdefault(key.strip(), value.strip())
    except OSError:
        return "unknown"
    name = fields.get("model name", "unknown")
    return f"{name} (family {fields.get('cpu family', '?')}, model {fields.get('model', '?')})"


def gauge() -> float:
    """Seconds for an empty Python loop of 3,000,000 iterations, best of 3.

    The virtual machines these scripts run on change speed by up to 3x from one hour to
    the next; this number, recorded beside every result, says how fast the machine was
    (0.05-0.08 s on a 2.45 GHz AMD EPYC of CPU family 25, one loop alone up to 0.25 s).
    """
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        for _ in range(3_000_000):
            pass
        best = min(best, time.perf_counter() - start)
    return best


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
