"""Wall time of ``tailload reproduce``: the parallel run against the same work in one process.

Each run is a fresh process with a warm numba cache (a first, untimed run fills it), writing
to a new temporary directory:

- **command**: ``tailload reproduce --out DIR`` (the default: PNG figures, the closed loop,
  two processes on a machine with two or more CPUs);
- **one process**: the same reproduction with ``workers=1`` (every study, the closed loop
  and every figure in the main process, one after the other): the peer the parallel run is
  measured against, interleaved with it;
- **all formats**: the command with ``--formats png,pdf,svg``.

Reported: the best and the median of ``--repeat`` runs, the CPU time of the process and
its children, the ratio of the one-process run to the command, and whether the two
wrote the same files (names; the same bytes for the CSVs and for the report, but for
its lines on the run's times and processes).
Writes ``benchmarks/results/reproduce.json`` (not with ``--quick``).

Run: ``python benchmarks/bench_reproduce.py [--repeat 3] [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from machine import bytecode, machine

ROOT = Path(__file__).resolve().parents[1]

#: One reproduction in one process (``workers=1``).
ONE_PROCESS = "from tailload.paper.reproduce import reproduce; reproduce({out!r}, workers=1)"


def _env() -> dict[str, str]:
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")])
    return env


def _timed(argv: list[str]) -> dict[str, float]:
    """Wall and CPU time (this child and its own children) of one fresh process."""
    before = os.times()
    start = time.perf_counter()
    subprocess.run(argv, check=True, env=_env(), capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = os.times()
    cpu = (after.children_user - before.children_user) + (
        after.children_system - before.children_system
    )
    return {"wall": wall, "cpu": cpu}


def _command(out: Path, formats: str | None = None) -> list[str]:
    argv = [sys.executable, "-m", "tailload.cli", "reproduce", "--out", str(out)]
    return argv + (["--formats", formats] if formats else [])


def _one_process(out: Path) -> list[str]:
    return [sys.executable, "-c", ONE_PROCESS.format(out=str(out))]


#: Lines of the report that state how the run went (times, processes), not its results.
RUN_LINES = ("- run time", "- closing the loop", "- figures:")


def _files(out: Path) -> dict[str, bytes | None]:
    """Relative path -> bytes (CSVs; the Markdown report without :data:`RUN_LINES`), or
    None (other files: names only)."""
    found: dict[str, bytes | None] = {}
    for path in sorted(out.rglob("*")):
        if not path.is_file():
            continue
        data: bytes | None = None
        if path.suffix == ".csv":
            data = path.read_bytes()
        elif path.suffix == ".md":
            lines = path.read_text().splitlines()
            data = "\n".join(x for x in lines if not x.startswith(RUN_LINES)).encode()
        found[str(path.relative_to(out))] = data
    return found


def _summary(runs: list[dict[str, float]]) -> dict[str, Any]:
    walls = sorted(r["wall"] for r in runs)
    cpus = sorted(r["cpu"] for r in runs)
    return {
        "best_wall": walls[0],
        "median_wall": walls[len(walls) // 2],
        "best_cpu": cpus[0],
        "runs": runs,
    }


def _report_line(path: Path) -> str:
    """The report's first line: which version of the report the files came from."""
    return path.read_text().splitlines()[0] if path.exists() else ""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="timed runs of each (default 3)")
    parser.add_argument("--quick", action="store_true", help="one run each, writes nothing")
    args = parser.parse_args()
    repeat = 1 if args.quick else max(1, args.repeat)
    load_start = os.getloadavg()
    bytecode(ROOT / "src")
    with tempfile.TemporaryDirectory(prefix="tailload-bench-reproduce-") as tmp:
        base = Path(tmp)
        subprocess.run(_command(base / "warm"), check=True, env=_env(), capture_output=True)
        timings: dict[str, list[dict[str, float]]] = {"command": [], "one_process": []}
        timings["all_formats"] = []
        for k in range(repeat):  # interleaved, so that a change of load hits both
            timings["command"].append(_timed(_command(base / f"cmd{k}")))
            timings["one_process"].append(_timed(_one_process(base / f"one{k}")))
            timings["all_formats"].append(_timed(_command(base / f"all{k}", "png,pdf,svg")))
        a, b = _files(base / "cmd0"), _files(base / "one0")
        same = a.keys() == b.keys() and all(a[k] == b[k] for k in a)
        n_files = len(a)
        headline = _report_line(base / "cmd0" / "report.md")
    record = {
        "benchmark": "benchmarks/bench_reproduce.py",
        "repeat": repeat,
        "machine": machine(load_start),
        "files": n_files,
        "same_files_as_one_process": same,
        "report_title": headline,
        **{name: _summary(runs) for name, runs in timings.items()},
    }
    record["one_process_over_command"] = (
        record["one_process"]["best_wall"] / record["command"]["best_wall"]
    )
    cmd, one, allf = record["command"], record["one_process"], record["all_formats"]
    print("| run | best wall | median wall | CPU (all processes) |")
    print("|---|---:|---:|---:|")
    for label, r in (
        ("`tailload reproduce` (PNG, 2 processes)", cmd),
        ("the same in one process (`workers=1`)", one),
        ("`--formats png,pdf,svg`", allf),
    ):
        print(
            f"| {label} | {r['best_wall']:.2f} s | {r['median_wall']:.2f} s | {r['best_cpu']:.2f} s |"
        )
    print(
        f"\none process / command: {record['one_process_over_command']:.2f}x; {n_files} files, "
        f"{'the same' if same else 'NOT the same'} as the one-process run's (CSV and report bytes); "
        f"load average {load_start[0]:.2f} -> {os.getloadavg()[0]:.2f}"
    )
    if not args.quick:
        path = ROOT / "benchmarks" / "results" / "reproduce.json"
        path.write_text(json.dumps(record, indent=1) + "\n")
        print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
