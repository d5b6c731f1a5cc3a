"""Real-time factor of the forward Cosserat model, now and in a previous implementation.

The paper's two-segment tail (Table 1: L = 0.5 m, 2.25 kg, r = 0.01 m), actuated as in
``examples/actuated_m1.toml``: a spring-steel core of 2 mm radius (E = 200 GPa), three
rods on segment 1 and three cables on segment 2 at 8 mm, driven (position control) by
the required actuation of mode M1 (2.5 s out, 2.5 s back), 51 nodes, time step 5 ms,
alpha = -0.2. Real-time factor = simulated seconds per second.

Timed, each in a fresh process, for the current source tree and for a previous commit
(``--baseline``, default :data:`BASELINE`: the step solver with the quadratic predictor and
the statics by scipy's ``root``), extracted with ``git archive`` into a temporary directory
(no stash, no checkout):

- in-process: ``close_loop`` of the case (required actuation + forward simulation +
  prescribed loads) and ``RodModel.simulate`` alone, wall-clock and CPU time, best of
  ``--repeat``, after a warm-up run (numba compilation or cache load);
- CLI: ``tailload simulate examples/actuated_m1.toml --out x.nc`` (and ``--out x.csv``),
  wall time with a warm numba cache, best of ``--repeat`` (includes Python start-up,
  imports, cache load, required actuation, writing);
- the shots per step, the time per shot and the differences of the tip path, base wrench
  and tensions between the two.

- CLI breakdown (fresh process, warm cache, this tree and ``--cli-baseline``, default the
  baseline): interpreter and ``numpy``, the
  command's modules and parser, reading the case, the model's modules (numba), the first
  ``close_loop`` (numba's start-up and cache load, then the computation) against a second
  one (the computation alone), the NetCDF file (with h5netcdf directly, or the dataset
  with xarray and its bytes in a tree before that), all as the command does them; and the
  command's own wall time, best of ``--repeat``.

The current tree runs twice: with numba's just-in-time kernels (an empty cache directory,
``TAILLOAD_NO_AOT=1``) and with the kernels compiled ahead of time (``tailload compile``
into a temporary cache directory first): in-process, the command and its phases, and the
differences of the outputs between the two (zero: the exports call numba's code).

``--pyelastica`` adds the side-by-side cantilever of ``tests/test_pyelastica.py``
(0.45 s after gravity comes on; tailload 51 nodes, dt 2 ms; PyElastica 50 elements,
dt 2 us). Writes ``benchmarks/results/forward.json`` (not with ``--quick``).

Run: ``python benchmarks/bench_forward.py [--repeat 3] [--baseline COMMIT] [--pyelastica]``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from machine import baseline_tree, bytecode, machine

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "examples" / "actuated_m1.toml"

#: The previous implementation: quadratic predictor, Jacobian refreshed on any decrease
#: slower than 3x, the initial statics by scipy's ``root`` (four numba entry points).
BASELINE = "7f26c1b"

#: Run in a fresh process with the source tree to time on ``PYTHONPATH``.
IN_PROCESS = r"""
import json, sys, time
import numpy as np
from tailload.cases.actuated_case import load_actuated_case
from tailload.results.closed_loop import close_loop
from tailload.actuated.rod import RodModel
case, repeat = sys.argv[1], int(sys.argv[2])
a = load_actuated_case(case)
t0 = time.perf_counter()
close_loop(a)
warm = time.perf_counter() - t0
best = {"close_loop_wall": 1e9, "close_loop_cpu": 1e9, "simulate_wall": 1e9, "simulate_cpu": 1e9}
orig = RodModel.simulate
spent = {}
def timed(self, **kw):
    w, c = time.perf_counter(), time.process_time()
    out = orig(self, **kw)
    spent["wall"], spent["cpu"] = time.perf_counter() - w, time.process_time() - c
    return out
RodModel.simulate = timed
for _ in range(repeat):
    w, c = time.perf_counter(), time.process_time()
    result = close_loop(a)
    best["close_loop_wall"] = min(best["close_loop_wall"], time.perf_counter() - w)
    best["close_loop_cpu"] = min(best["close_loop_cpu"], time.process_time() - c)
    best["simulate_wall"] = min(best["simulate_wall"], spent["wall"])
    best["simulate_cpu"] = min(best["simulate_cpu"], spent["cpu"])
fw = result.forward
best.update(
    warm_up=warm,
    simulated=float(fw.time[-1]),
    steps=int(fw.time.size - 1),
    shots_per_step=float(fw.iterations[1:].mean()),
    nodes=int(fw.s.size),
)
np.savez(sys.argv[3], tip=fw.tip_position, force=fw.base_force, moment=fw.base_moment,
         tension=fw.actuator_force)
print(json.dumps(best))
"""


#: The command's phases, timed in a fresh process (``sys.argv``: case, out, flag whether
#: the command keeps dask out, as the current tree does in a process of its own).
CLI_PHASES = r"""
import time
t0 = time.perf_counter()
import json, sys, contextlib
marks = {}
def mark(name, since=[t0]):
    now = time.perf_counter(); marks[name] = now - since[0]; since[0] = now
import numpy
mark("numpy")
case, out, quiet = sys.argv[1], sys.argv[2], sys.argv[3] == "1"
block = contextlib.nullcontext()
if quiet:
    from tailload.results.files import without_dask
    block = without_dask()
with block:
    from tailload.cli import build_parser
    try:
        build_parser("simulate")
    except TypeError:  # before the parser took the command
        build_parser()
    mark("command modules and parser")
    from tailload.cases.actuated_case import load_actuated_case
    a = load_actuated_case(case)
    mark("read the case")
    from tailload.results.closed_loop import close_loop, closed_loop_dataset
    mark("model modules (numba)")
    first = time.perf_counter(); result = close_loop(a); first = time.perf_counter() - first
    second = time.perf_counter(); result = close_loop(a); second = time.perf_counter() - second
    marks["close_loop: computation"] = second
    marks["close_loop: numba start-up and cache load"] = first - second
    mark("second close_loop (not in the command)")
    from tailload.results.files import dataset_bytes, write_bytes
    try:  # as the command writes it: h5netcdf directly, or xarray before
        from tailload.results.closed_loop import closed_loop_netcdf
    except ImportError:
        ds = closed_loop_dataset(result)
        mark("NetCDF: dataset (xarray)")
        write_bytes(out, dataset_bytes(ds))
        mark("NetCDF: bytes and file")
    else:
        write_bytes(out, closed_loop_netcdf(result))
        mark("NetCDF: file (h5py, no xarray)")
marks.pop("second close_loop (not in the command)")
print(json.dumps(marks))
"""


def cli_phases(src: Path, tmp: Path, quiet: bool, aot: Path | None = None) -> dict[str, float]:
    """Wall time of each phase of ``tailload simulate`` (warm cache), in a fresh process."""
    out = tmp / "phases.nc"
    start = time.perf_counter()
    run = subprocess.run(
        [sys.executable, "-c", CLI_PHASES, str(CASE), str(out), "1" if quiet else "0"],
        capture_output=True,
        text=True,
        env=environment(src, aot),
        check=True,
    )
    total = time.perf_counter() - start
    marks = json.loads(run.stdout.strip().splitlines()[-1])
    marks["interpreter start and exit"] = (
        total - sum(marks.values()) - marks["close_loop: computation"]
    )  # the second close_loop ran too: take it out once
    out.unlink()
    return marks


def environment(src: Path, aot: Path | None = None) -> dict[str, str]:
    """The tree ``src`` on the path; kernels just in time, or from the module built in ``aot``."""
    env = dict(os.environ, PYTHONPATH=str(src), MPLBACKEND="Agg")
    env.pop("TAILLOAD_NO_NUMBA", None)
    if aot is None:
        env["TAILLOAD_NO_AOT"] = "1"
    else:
        env.pop("TAILLOAD_NO_AOT", None)
        env["TAILLOAD_CACHE_DIR"] = str(aot)
    return env


def build_module(src: Path, aot: Path) -> float:
    """``tailload compile`` of the tree ``src`` into the cache ``aot``; its wall time [s]."""
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "tailload.cli", "compile"],
        env=environment(src, aot),
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - start


def in_process(
    src: Path, repeat: int, tmp: Path, aot: Path | None = None
) -> tuple[dict[str, float], dict[str, Any]]:
    tip_file = tmp / f"outputs_{abs(hash(str(src)))}_{aot is not None}.npz"
    out = subprocess.run(
        [sys.executable, "-c", IN_PROCESS, str(CASE), str(repeat), str(tip_file)],
        capture_output=True,
        text=True,
        env=environment(src, aot),
        check=True,
    )
    return json.loads(out.stdout.strip().splitlines()[-1]), dict(np.load(tip_file))


def cli(src: Path, repeat: int, tmp: Path, aot: Path | None = None) -> dict[str, Any]:
    """Wall time of ``tailload simulate`` (warm numba cache): best and all runs."""
    exe = shutil.which("tailload")
    command = (
        [exe] if exe else [sys.executable, "-c", "from tailload.cli import main_cli; main_cli()"]
    )
    times: dict[str, Any] = {}
    for suffix in (".nc", ".csv"):
        out = tmp / f"x{suffix}"
        runs = []
        for k in range(repeat + 1):  # the first run warms the cache
            start = time.perf_counter()
            subprocess.run(
                [*command, "simulate", str(CASE), "--out", str(out)],
                env=environment(src, aot),
                check=True,
                capture_output=True,
            )
            if k:
                runs.append(time.perf_counter() - start)
            out.unlink()
        key = "cli" if suffix == ".nc" else "cli_csv"
        times.update({f"{key}_wall": min(runs), f"{key}_runs": runs})
    return times


def pyelastica_side_by_side() -> dict[str, float]:
    sys.path.insert(0, str(ROOT / "tests"))
    import test_pyelastica as peer  # the same case as the side-by-side test
    from tailload import Segment, Tail
    from tailload.actuated.rod import RodModel

    pe = peer.run_pyelastica(50)
    tail = Tail(segments=(Segment(length=0.5, mass=2.25),), radius=0.0025)
    straight = Tail(segments=tail.segments, radius=0.0025, gravity=0.0)
    rod = RodModel(tail=tail, material=peer.MAT, nodes=51)
    initial = RodModel(tail=straight, material=peer.MAT, nodes=51).statics()
    rod.simulate(duration=0.01, time_step=0.002, alpha=-0.3, initial=initial)  # warm
    start = time.perf_counter()
    rod.simulate(duration=peer.DURATION, time_step=0.002, alpha=-0.3, initial=initial)
    ours = time.perf_counter() - start
    return {
        "duration": peer.DURATION,
        "tailload_wall": ours,
        "tailload_rtf": peer.DURATION / ours,
        "pyelastica_wall": pe["wall"],
        "pyelastica_rtf": peer.DURATION / pe["wall"],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--baseline", default=None, help="commit to compare with")
    parser.add_argument("--pyelastica", action="store_true")
    parser.add_argument(
        "--cli-baseline", default=None, help="commit for the CLI phases (default: --baseline)"
    )
    parser.add_argument("--quick", action="store_true", help="one repeat, writes nothing")
    args = parser.parse_args()
    repeat = 1 if args.quick else args.repeat
    commit = args.baseline or BASELINE
    cli_commit = args.cli_baseline or commit
    load_start = os.getloadavg()
    bytecode(ROOT / "src")
    rows: dict[str, dict[str, float]] = {}
    tips = {}
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        trees = {"previous": baseline_tree(commit, tmp), "current": ROOT / "src"}
        for label, src in trees.items():
            rows[label], tips[label] = in_process(src, repeat, tmp)
            rows[label].update(cli(src, repeat, tmp))
        if cli_commit == commit:
            before, cli_before = trees["previous"], rows["previous"]
        else:
            before_dir = tmp / "before"
            before_dir.mkdir()
            before = baseline_tree(cli_commit, before_dir)
            cli_before = cli(before, repeat, tmp)
        aot = tmp / "cache"
        build_seconds = build_module(ROOT / "src", aot)
        rows["compiled"], tips["compiled"] = in_process(ROOT / "src", repeat, tmp, aot)
        rows["compiled"].update(cli(ROOT / "src", repeat, tmp, aot))
        phases = {
            "before": cli_phases(before, tmp, quiet=False),
            "current": cli_phases(ROOT / "src", tmp, quiet=True),
            "compiled": cli_phases(ROOT / "src", tmp, quiet=True, aot=aot),
        }
    for r in rows.values():
        sim = r["simulated"]
        for key in (
            "close_loop_wall",
            "close_loop_cpu",
            "simulate_wall",
            "simulate_cpu",
            "cli_wall",
            "cli_csv_wall",
        ):
            r[key.replace("_wall", "_rtf").replace("_cpu", "_rtf_cpu")] = sim / r[key]
        r["us_per_shot_cpu"] = 1e6 * r["simulate_cpu"] / (r["shots_per_step"] * r["steps"])
    prev, cur = rows["previous"], rows["current"]
    print(f"Case {CASE.relative_to(ROOT)}: {cur['simulated']:g} s simulated, {cur['steps']} steps")
    print(f"previous = commit {commit[:10]}; load average at start {load_start[0]:.2f}\n")
    print("| measure | previous | current | ratio |")
    print("|---|---:|---:|---:|")
    for key, label in (
        ("simulate_rtf", "real-time factor, RodModel.simulate (wall)"),
        ("simulate_rtf_cpu", "real-time factor, RodModel.simulate (CPU)"),
        ("close_loop_rtf", "real-time factor, close_loop in-process (wall)"),
        ("close_loop_rtf_cpu", "real-time factor, close_loop in-process (CPU)"),
        ("cli_rtf", "real-time factor, tailload simulate CLI, NetCDF (wall)"),
        ("cli_csv_rtf", "real-time factor, tailload simulate CLI, CSV (wall)"),
        ("shots_per_step", "shots per step"),
        ("us_per_shot_cpu", "us per shot (CPU, simulate / shots)"),
        ("warm_up", "first run in the process [s]"),
    ):
        print(f"| {label} | {prev[key]:.3g} | {cur[key]:.3g} | {cur[key] / prev[key]:.2f} |")
    changes = {
        key: float(np.abs(tips["current"][key] - tips["previous"][key]).max())
        for key in ("tip", "force", "moment", "tension")
    }
    tip_change = changes["tip"]
    print(
        f"\ncurrent - previous (max): tip path {tip_change:.3g} m, base force "
        f"{changes['force']:.3g} N, base moment {changes['moment']:.3g} N m, tensions "
        f"{changes['tension']:.3g} N (of {np.abs(tips['previous']['tension']).max():.4g} N)"
    )
    print(
        f"\nCLI wall time (NetCDF), best of {repeat}: current {cur['cli_wall']:.2f} s, "
        f"{cli_commit} {cli_before['cli_wall']:.2f} s "
        f"({cli_before['cli_wall'] / cur['cli_wall']:.2f}x); CSV: current "
        f"{cur['cli_csv_wall']:.2f} s, {cli_commit} {cli_before['cli_csv_wall']:.2f} s; the "
        f"0.5 s of 10x real time is {cur['cli_csv_wall'] / 0.5:.1f}x away (CSV)\n"
    )
    comp = rows["compiled"]
    compiled_changes = {
        key: float(np.abs(tips["compiled"][key] - tips["current"][key]).max())
        for key in ("tip", "force", "moment", "tension")
    }
    print(
        f"kernels compiled ahead of time (`tailload compile`, {build_seconds:.0f} s) against "
        "numba's just-in-time kernels, same tree:\n"
    )
    print("| measure | just in time | compiled ahead | ratio |")
    print("|---|---:|---:|---:|")
    for key, label in (
        ("cli_wall", "tailload simulate, NetCDF [s]"),
        ("cli_csv_wall", "tailload simulate, CSV [s]"),
        ("cli_rtf", "real-time factor, command, NetCDF"),
        ("cli_csv_rtf", "real-time factor, command, CSV"),
        ("close_loop_rtf", "real-time factor, close_loop in-process"),
        ("warm_up", "first run in the process [s]"),
    ):
        print(f"| {label} | {cur[key]:.3g} | {comp[key]:.3g} | {comp[key] / cur[key]:.2f} |")
    print(
        f"\ncompiled - just in time (max): tip {compiled_changes['tip']:.3g} m, force "
        f"{compiled_changes['force']:.3g} N, moment {compiled_changes['moment']:.3g} N m, "
        f"tensions {compiled_changes['tension']:.3g} N\n"
    )
    print(
        f"| phase of tailload simulate (fresh process) | before ({cli_commit}) | current | "
        "compiled ahead |"
    )
    print("|---|---:|---:|---:|")
    names = list(dict.fromkeys([*phases["before"], *phases["current"], *phases["compiled"]]))
    for name in names:
        b, c, a = (phases[k].get(name, float("nan")) for k in ("before", "current", "compiled"))
        print(f"| {name} | {b:.3f} s | {c:.3f} s | {a:.3f} s |")
    print(
        f"| sum | {sum(phases['before'].values()):.3f} s | {sum(phases['current'].values()):.3f} s "
        f"| {sum(phases['compiled'].values()):.3f} s |"
    )
    result = {
        "benchmark": "benchmarks/bench_forward.py",
        "case": str(CASE.relative_to(ROOT)),
        "baseline_commit": commit,
        "repeat": repeat,
        "machine": machine(load_start),
        "previous": prev,
        "current": cur,
        "ratio": {k: cur[k] / prev[k] for k in cur if isinstance(cur[k], float)},
        "tip_change_m": tip_change,
        "changes_max": changes,
        "cli_before": dict(cli_before, commit=cli_commit),
        "cli_speedup_vs_before": cli_before["cli_wall"] / cur["cli_wall"],
        "cli_phases_seconds": phases,
        "compiled": comp,
        "compiled_vs_current": {k: comp[k] / cur[k] for k in comp if isinstance(comp[k], float)},
        "compiled_changes_max": compiled_changes,
        "build_seconds": build_seconds,
    }
    if args.pyelastica:
        pe = pyelastica_side_by_side()
        result["pyelastica"] = pe
        print(
            f"\ngravity-step cantilever, {pe['duration']} s: tailload (51 nodes, dt 2 ms) "
            f"{pe['tailload_wall']:.2f} s (real-time factor {pe['tailload_rtf']:.2f}); "
            f"PyElastica (50 elements, dt 2 us) {pe['pyelastica_wall']:.2f} s (real-time "
            f"factor {pe['pyelastica_rtf']:.3f}); tailload is {pe['pyelastica_wall'] / pe['tailload_wall']:.0f}x faster"
        )
    if not args.quick:
        out = ROOT / "benchmarks" / "results" / "forward.json"
        out.write_text(json.dumps(result, indent=1) + "\n")
        print(f"\nwrote {out.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
