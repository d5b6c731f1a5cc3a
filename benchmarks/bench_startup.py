"""Commands with the kernels compiled ahead of time against numba's just-in-time kernels.

``tailload compile`` builds the kernels into a temporary cache directory first (its time is
recorded); then every command below runs in fresh processes, alternately with that module
and with ``TAILLOAD_NO_AOT=1`` (numba's kernels, warm cache), best of ``--repeat`` each. The
output files of the two must be identical (reported per command: CSV byte for byte, NetCDF
as datasets, values and attributes). For scale,
the floor of any command: a fresh interpreter importing numpy.

Commands (the repository's examples): ``tailload run examples/m4.toml`` to CSV,
``tailload simulate examples/actuated_m1.toml`` (5 s of motion) to CSV and to NetCDF,
``tailload actuation examples/actuated_m1.toml``, ``tailload robot examples/robot_stance.toml``.

Writes ``benchmarks/results/startup.json`` (not with ``--quick``).

Run: ``python benchmarks/bench_startup.py [--repeat 5]``.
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

from machine import bytecode, machine

ROOT = Path(__file__).resolve().parents[1]
EX = ROOT / "examples"

#: (label, arguments before the output path, output suffix)
COMMANDS = (
    ("run m4 -> CSV", ["run", str(EX / "m4.toml"), "--out"], ".csv"),
    ("simulate actuated_m1 -> CSV", ["simulate", str(EX / "actuated_m1.toml"), "--out"], ".csv"),
    ("simulate actuated_m1 -> NetCDF", ["simulate", str(EX / "actuated_m1.toml"), "--out"], ".nc"),
    ("actuation actuated_m1 -> CSV", ["actuation", str(EX / "actuated_m1.toml"), "--out"], ".csv"),
    ("robot robot_stance -> CSV", ["robot", str(EX / "robot_stance.toml"), "--out"], ".csv"),
)


def environment(cache: Path, compiled: bool) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), MPLBACKEND="Agg")
    env["TAILLOAD_CACHE_DIR"] = str(cache)
    env.pop("TAILLOAD_NO_NUMBA", None)
    if compiled:
        env.pop("TAILLOAD_NO_AOT", None)
    else:
        env["TAILLOAD_NO_AOT"] = "1"
    return env


def timed(argv: list[str], env: dict[str, str]) -> float:
    start = time.perf_counter()
    subprocess.run(argv, env=env, check=True, capture_output=True)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="one repeat, writes nothing")
    args = parser.parse_args()
    repeat = 1 if args.quick else args.repeat
    load_start = os.getloadavg()
    bytecode(ROOT / "src")
    tailload = [sys.executable, "-m", "tailload.cli"]
    rows = []
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        cache = tmp / "cache"
        build = timed([*tailload, "compile"], environment(cache, True))
        floor = min(
            timed([sys.executable, "-c", "import numpy"], environment(cache, True))
            for _ in range(repeat)
        )
        for label, argv, suffix in COMMANDS:
            best = {True: float("inf"), False: float("inf")}
            files = {}
            for k in range(repeat + 1):  # the first round warms both
                for compiled in (True, False):
                    out = tmp / f"out{int(compiled)}{suffix}"
                    seconds = timed([*tailload, *argv, str(out)], environment(cache, compiled))
                    if k:
                        best[compiled] = min(best[compiled], seconds)
                    files[compiled] = out.read_bytes()
                    if suffix == ".nc":
                        out.rename(out.with_suffix(f".{k}.nc"))
            if suffix == ".nc":  # HDF5 may stamp times: compare the datasets, values and attributes
                import xarray as xr

                pair = [tmp / f"out{i}.{repeat}.nc" for i in (1, 0)]
                with xr.open_dataset(pair[0]) as a, xr.open_dataset(pair[1]) as b:
                    same = bool(a.identical(b))
            else:
                same = files[True] == files[False]
            rows.append(
                {
                    "command": label,
                    "jit_s": best[False],
                    "compiled_s": best[True],
                    "speedup": best[False] / best[True],
                    "identical_output": same,
                }
            )
    print(f"kernels built ahead of time in {build:.1f} s; fresh python + numpy {floor:.3f} s")
    print(f"load average at start {load_start[0]:.2f}; best of {repeat}\n")
    print(
        "| command (fresh process, warm caches) | numba just in time | compiled ahead | ratio | same file |"
    )
    print("|---|---:|---:|---:|---|")
    for r in rows:
        print(
            f"| {r['command']} | {r['jit_s']:.2f} s | {r['compiled_s']:.2f} s | "
            f"{r['speedup']:.2f}x | {'yes' if r['identical_output'] else 'NO'} |"
        )
    result = {
        "benchmark": "benchmarks/bench_startup.py",
        "repeat": repeat,
        "machine": machine(load_start),
        "build_seconds": build,
        "python_numpy_floor_seconds": floor,
        "commands": rows,
    }
    if not args.quick:
        out = ROOT / "benchmarks" / "results" / "startup.json"
        out.write_text(json.dumps(result, indent=1) + "\n")
        print(f"\nwrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
